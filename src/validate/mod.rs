//! Validations behind `isph validate NAME`: each runs a case against its reference and returns
//! metrics with pass limits; full runs also write CSV data and PNG plots. `fast` is the coarse
//! version that `cargo test` runs.

pub mod analytic;
mod bingham;
mod channel;
mod dam_break;
mod hydrostatic;
mod moving_walls;
mod non_newtonian;
mod operators;
mod taylor_green;
mod turbulent_channel;
mod two_phase;

use crate::case::{self, Case};
use crate::simulation::Simulation;
use anyhow::{Context, Result};
use std::path::Path;

pub const NAMES: [&str; 13] = [
    "operators",
    "hydrostatic",
    "poiseuille",
    "couette",
    "taylor_green",
    "dam_break",
    "non_newtonian_channel",
    "two_phase",
    "bingham",
    "piston",
    "free_slip_slope",
    "turbulent_channel",
    "laminar_limit",
];

/// One checked quantity.
#[derive(Clone, Debug, serde::Serialize)]
pub struct Metric {
    pub name: String,
    pub value: f64,
    /// Human-readable criterion, e.g. "< 0.02".
    pub criterion: String,
    pub passed: bool,
}

#[derive(Clone, Debug, serde::Serialize)]
pub struct Report {
    pub name: String,
    pub fast: bool,
    pub metrics: Vec<Metric>,
    /// Files written (plots, data), relative to the output folder.
    pub files: Vec<String>,
    /// Facts the run reports beyond the metrics (timings, step counts).
    pub notes: Vec<String>,
}

impl Report {
    fn new(name: &str, fast: bool) -> Self {
        Self {
            name: name.into(),
            fast,
            metrics: Vec::new(),
            files: Vec::new(),
            notes: Vec::new(),
        }
    }
    fn below(&mut self, name: impl Into<String>, value: f64, limit: f64) {
        self.metrics.push(Metric {
            name: name.into(),
            value,
            criterion: format!("< {limit}"),
            passed: value < limit,
        });
    }
    fn above(&mut self, name: impl Into<String>, value: f64, limit: f64) {
        self.metrics.push(Metric {
            name: name.into(),
            value,
            criterion: format!("> {limit}"),
            passed: value > limit,
        });
    }
    fn holds(&mut self, name: impl Into<String>, ok: bool, what: &str) {
        self.metrics.push(Metric {
            name: name.into(),
            value: if ok { 1.0 } else { 0.0 },
            criterion: what.into(),
            passed: ok,
        });
    }
    pub fn passed(&self) -> bool {
        self.metrics.iter().all(|m| m.passed)
    }
    pub fn metric(&self, name: &str) -> Option<&Metric> {
        self.metrics.iter().find(|m| m.name == name)
    }
    /// A Markdown table of the metrics.
    pub fn render(&self) -> String {
        let mut s = format!(
            "## {} ({}) — {}\n\n| metric | value | criterion | result |\n|---|---|---|---|\n",
            self.name,
            if self.fast { "fast" } else { "full" },
            if self.passed() { "PASS" } else { "FAIL" }
        );
        for m in &self.metrics {
            s += &format!(
                "| {} | {:.4e} | {} | {} |\n",
                m.name,
                m.value,
                m.criterion,
                if m.passed { "pass" } else { "FAIL" }
            );
        }
        for n in &self.notes {
            s += &format!("\n- {n}");
        }
        if !self.notes.is_empty() {
            s += "\n";
        }
        s
    }
}

/// Runs one validation, writing its data and plots into `out`. `sets` (case overrides) are
/// taken by `non_newtonian_channel` only, which then runs its case with them.
pub fn run(name: &str, out: &Path, fast: bool, sets: &[String]) -> Result<Report> {
    if !sets.is_empty() && name != "non_newtonian_channel" {
        anyhow::bail!(
            "--set: the {name} validation takes no case overrides; only non_newtonian_channel does (it runs its case with them against the solution computed from them)"
        );
    }
    std::fs::create_dir_all(out).with_context(|| format!("creating {}", out.display()))?;
    let report = match name {
        "operators" => operators::run(fast),
        "hydrostatic" => hydrostatic::run(out, fast),
        "poiseuille" => channel::run(channel::Flow::Poiseuille, out, fast),
        "couette" => channel::run(channel::Flow::Couette, out, fast),
        "taylor_green" => taylor_green::run(out, fast),
        "dam_break" => dam_break::run(out, fast),
        "non_newtonian_channel" => non_newtonian::run(out, fast, sets),
        "two_phase" => two_phase::run(out, fast),
        "bingham" => bingham::run(out, fast),
        "piston" => moving_walls::piston(out, fast),
        "free_slip_slope" => moving_walls::free_slip_slope(out, fast),
        "turbulent_channel" => turbulent_channel::run(out, fast),
        "laminar_limit" => turbulent_channel::laminar_limit(out, fast),
        other => anyhow::bail!("unknown validation '{other}' (known: {})", NAMES.join(", ")),
    }?;
    let json = serde_json::to_string_pretty(&report)?;
    crate::output::write_atomic(&out.join("report.json"), json.as_bytes())?;
    crate::output::write_atomic(&out.join("report.md"), report.render().as_bytes())?;
    Ok(report)
}

/// Loads a case from `cases/` (the repository's, found from the crate root) with overrides.
fn load_case(file: &str, sets: &[String]) -> Result<Case> {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("cases")
        .join(file);
    Ok(case::load(&path, sets)?)
}

/// Mean kernel volume fraction of the interior fluid (the volume check of several validations).
fn volume_fraction(sim: &Simulation<2>) -> f64 {
    crate::physics::pressure::mean_interior_volume_fraction(&sim.state, &sim.ws.neighbours.pairs)
}

/// A built case ready to step.
fn prepare(case: &Case) -> Result<Simulation<2>> {
    Simulation::from_case(case).map_err(anyhow::Error::msg)
}
