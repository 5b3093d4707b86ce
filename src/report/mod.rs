//! `isph report DIR`: a landslide-tsunami run's measurements turned into `DIR/report.md`,
//! `DIR/report.json` and PNG figures: the impact, the run-up, the wave at the gauge, the
//! slide-entry profile and the maximum amplitude, against the reference values that exist
//! (../shared/docs/lituya-case-notes.md §2), plus snapshots at the paper's times.
//!
//! The probes are found by the names the Lituya cases give them (`impact`, `runup`,
//! `gauge_x885`, `entry_x-67`, `max_amplitude`); a run without an `impact` probe has no report.

pub mod timeline;

use crate::case::Case;
use crate::output::pvd::read_pvd;
use crate::output::vtu_read::read_snapshot;
use crate::output::write_atomic;
use crate::physics::energy::EnergyTotals;
use crate::plot::{Figure, Style, save_png};
use anyhow::{Context, Result};
use serde::Serialize;
use std::fmt::Write as _;
use std::path::Path;
use timeline::{AFTER_IMPACT, Impact, Table, find_impact, retime};

/// Measured run-up of 1958 (trimline), m; Fritz et al. 2001 reproduced it at 1:675.
pub const RUNUP_REFERENCE_M: f64 = 524.0;
/// Mean slide impact velocity of the experiment, m/s (Fritz et al. 2001).
pub const IMPACT_REFERENCE_M_S: f64 = 110.0;

/// Snapshot times after impact, s (prototype): paper figure 10 (slide entry, from 0.76 s) and
/// figure 9 (run-up, from 23.28 s), both at 1.73 s intervals.
pub const ENTRY_TIMES: [f64; 4] = [0.76, 2.49, 4.22, 5.95];
pub const RUNUP_TIMES: [f64; 4] = [23.28, 25.01, 26.74, 28.47];

/// A maximum of a time series: its value, when (after impact) and, where known, where.
#[derive(Clone, Copy, Debug, Default, Serialize)]
pub struct Peak {
    pub value_m: f64,
    pub time_after_impact_s: f64,
    pub x_m: Option<f64>,
}

#[derive(Clone, Debug, Default, Serialize)]
pub struct Report {
    pub case: String,
    pub froude_scale: f64,
    pub impact: Option<Impact>,
    pub runup: Option<Peak>,
    /// The highest clump of water above the headland slope, joined to the water's body or not
    /// (the `runup_clumps` probe, where a case has one).
    pub runup_clumps: Option<Peak>,
    pub gauge_x885: Option<Peak>,
    pub max_amplitude: Option<Peak>,
    /// Largest slide thickness at x = −67 m, normal to the slope.
    pub entry_thickness: Option<Peak>,
    /// Times the entry thickness rose above half its maximum: 1 for a coherent slide.
    pub entry_pulses: Option<usize>,
    pub run: Option<RunFacts>,
    pub figures: Vec<String>,
}

/// How far the run behind the report got, and what it removed or reset to get there (from
/// its `summary.json`), so that the report's numbers are read with them.
#[derive(Clone, Debug, Default, Serialize)]
pub struct RunFacts {
    pub finished: bool,
    pub error: Option<String>,
    /// Simulated time reached after impact, prototype scale.
    pub reached_after_impact_s: f64,
    pub runaway_resets: usize,
    pub escaped_particles: usize,
    /// The fluid's energy budget, as `summary.json` has it (model scale, J/m).
    pub energy: EnergyTotals,
}

/// The run facts of `DIR/summary.json`, if it is there and readable.
fn run_facts(dir: &Path, impact: &Impact, froude_scale: f64) -> Option<RunFacts> {
    let text = std::fs::read_to_string(dir.join("summary.json")).ok()?;
    let s: crate::run::Summary = serde_json::from_str(&text).ok()?;
    Some(RunFacts {
        finished: s.finished,
        error: s.error,
        reached_after_impact_s: s.simulated_time_s * froude_scale.sqrt() - impact.time_s,
        runaway_resets: s.runaway_resets,
        escaped_particles: s.escaped_particles,
        energy: s.energy,
    })
}

/// Energy per unit width scales like λ³ under Froude similarity (mass per width λ², speed² and
/// height λ); the report gives it in GJ per metre of channel at prototype scale.
fn energy_scale_gj(froude_scale: f64) -> f64 {
    froude_scale.powi(3) * 1e-9
}

/// The running sums of the energy budget's stages in `DIR/steps.csv` against time after
/// impact, at prototype scale (docs/outputs.md, "Energy budget columns").
fn energy_figure(dir: &Path, impact: &Impact, froude_scale: f64) -> Result<Option<Figure>> {
    let path = dir.join("steps.csv");
    if !path.exists() {
        return Ok(None);
    }
    let steps = Table::read(&path)?;
    let Some(time) = steps.column("time_s") else {
        return Ok(None);
    };
    let (root, scale) = (froude_scale.sqrt(), energy_scale_gj(froude_scale));
    let stages = [
        ("viscous", vec!["energy_viscous_J"]),
        ("pressure (with any piston)", vec!["energy_projection_J"]),
        ("walls", vec!["energy_walls_J"]),
        (
            "shifting",
            vec!["energy_shift_position_J", "energy_shift_velocity_J"],
        ),
        ("other (saturation, resets)", vec!["energy_other_J"]),
    ];
    let mut fig = Figure::new(
        "Where the energy goes (running sums)",
        "t after impact (s)",
        "energy (GJ per m of channel)",
    );
    for (label, columns) in stages {
        let Some(columns) = columns
            .iter()
            .map(|c| steps.column(c))
            .collect::<Option<Vec<_>>>()
        else {
            return Ok(None);
        };
        let mut sum = 0.0;
        let points = (0..time.len())
            .map(|k| {
                sum += columns.iter().map(|c| c[k]).sum::<f64>() * scale;
                (time[k] * root - impact.time_s, sum)
            })
            .collect();
        fig = fig.add(label, points, Style::Line);
    }
    Ok(Some(fig))
}

fn peak(table: &Table, column: &str, x_column: Option<&str>) -> Option<Peak> {
    let t = table.column(AFTER_IMPACT)?;
    let v = table.column(column)?;
    let x = x_column.and_then(|c| table.column(c));
    let k = (0..v.len())
        .filter(|&k| v[k].is_finite())
        .max_by(|&a, &b| v[a].total_cmp(&v[b]))?;
    Some(Peak {
        value_m: v[k],
        time_after_impact_s: t[k],
        x_m: x.map(|x| x[k]),
    })
}

/// Number of separate intervals in which `values` exceed half their maximum.
fn pulses(values: &[f64]) -> usize {
    let max = values
        .iter()
        .copied()
        .filter(|v| v.is_finite())
        .fold(0.0, f64::max);
    if max <= 0.0 {
        return 0;
    }
    let mut count = 0;
    let mut above = false;
    for &v in values {
        let now = v > 0.5 * max;
        if now && !above {
            count += 1;
        }
        above = now;
    }
    count
}

fn relative(value: f64, reference: f64) -> String {
    format!("{:+.1} %", 100.0 * (value - reference) / reference)
}

/// Writes the report of the run in `dir`; `None` when the case has no `impact` probe.
pub fn write(dir: &Path) -> Result<Option<Report>> {
    let case_path = dir.join("case.json");
    let case: Case = serde_json::from_str(
        &std::fs::read_to_string(&case_path)
            .with_context(|| format!("reading {}", case_path.display()))?,
    )
    .with_context(|| format!("{} is not an isph case", case_path.display()))?;
    let probes = dir.join("probes");
    let motion_path = probes.join("impact.csv");
    if !motion_path.exists() {
        return Ok(None);
    }
    let mut report = Report {
        case: case.name.clone(),
        froude_scale: case.output.froude_scale,
        ..Default::default()
    };
    report.impact = find_impact(&Table::read(&motion_path)?);
    let Some(impact) = report.impact else {
        write_markdown(dir, &report)?;
        return Ok(Some(report));
    };
    report.run = run_facts(dir, &impact, case.output.froude_scale);

    // Every time series gets t = 0 at impact; profiles (several rows per time) are left alone.
    let time_series = [
        "impact",
        "runup",
        "runup_clumps",
        "gauge_x885",
        "entry_x-67",
        "max_amplitude",
    ];
    let mut tables = std::collections::BTreeMap::new();
    for name in time_series {
        let path = probes.join(format!("{name}.csv"));
        if path.exists() {
            tables.insert(name, retime(&path, impact.time_s)?);
        }
    }
    report.runup = tables
        .get("runup")
        .and_then(|t| peak(t, "elevation_m", Some("x_m")));
    report.runup_clumps = tables
        .get("runup_clumps")
        .and_then(|t| peak(t, "elevation_m", Some("x_m")));
    report.gauge_x885 = tables
        .get("gauge_x885")
        .and_then(|t| peak(t, "elevation_m", None));
    report.max_amplitude = tables
        .get("max_amplitude")
        .and_then(|t| peak(t, "elevation_m", Some("x_m")));
    if let Some(t) = tables.get("entry_x-67") {
        report.entry_thickness = peak(t, "normal_m", None);
        report.entry_pulses = t.column("normal_m").map(|v| pulses(&v));
    }

    let figure = |name: &str, fig: Figure, report: &mut Report| -> Result<()> {
        save_png(&fig, &dir.join(name))?;
        report.figures.push(name.to_string());
        Ok(())
    };
    if let Some(t) = tables.get("runup") {
        let points = t.points(AFTER_IMPACT, "elevation_m");
        let span = span(&points);
        let mut fig = Figure::new(
            "Run-up on the headland slope",
            "t after impact (s)",
            "z (m)",
        );
        if let Some(clumps) = tables.get("runup_clumps") {
            let clumps = clumps.points(AFTER_IMPACT, "elevation_m");
            fig = fig.add("isph, highest clump (joined or not)", clumps, Style::Dots);
        }
        let fig = fig
            .add("isph, run-up of the water's body", points, Style::Line)
            .add(
                "1958 trimline, 524 m",
                vec![(span.0, RUNUP_REFERENCE_M), (span.1, RUNUP_REFERENCE_M)],
                Style::Dashed,
            );
        figure("runup.png", fig, &mut report)?;
    }
    if let Some(t) = tables.get("gauge_x885") {
        let fig = Figure::new(
            "Free-surface elevation at x = 885 m",
            "t after impact (s)",
            "η (m)",
        )
        .add("isph", t.points(AFTER_IMPACT, "elevation_m"), Style::Line);
        figure("gauge_x885.png", fig, &mut report)?;
    }
    if let Some(t) = tables.get("entry_x-67") {
        let fig = Figure::new(
            "Landslide thickness at x = −67 m",
            "t after impact (s)",
            "thickness (m)",
        )
        .add(
            "normal to the slope",
            t.points(AFTER_IMPACT, "normal_m"),
            Style::Line,
        )
        .add(
            "vertical",
            t.points(AFTER_IMPACT, "vertical_m"),
            Style::Dashed,
        );
        figure("entry_x-67.png", fig, &mut report)?;
    }
    if let Some(fig) = energy_figure(dir, &impact, case.output.froude_scale)? {
        figure("energy_budget.png", fig, &mut report)?;
    }
    for (label, times) in [("entry", ENTRY_TIMES), ("runup", RUNUP_TIMES)] {
        for t in times {
            if let Some(name) = snapshot(dir, &case, impact.time_s + t, label, t)? {
                report.figures.push(name);
            }
        }
    }
    write_markdown(dir, &report)?;
    Ok(Some(report))
}

fn span(points: &[(f64, f64)]) -> (f64, f64) {
    let lo = points.iter().map(|p| p.0).fold(f64::INFINITY, f64::min);
    let hi = points.iter().map(|p| p.0).fold(f64::NEG_INFINITY, f64::max);
    if lo <= hi { (lo, hi) } else { (0.0, 1.0) }
}

/// A PNG of the frame nearest to prototype time `time` (since the start), particles coloured
/// by material; `None` without frames or when the nearest is more than 1 s away.
fn snapshot(
    dir: &Path,
    case: &Case,
    time: f64,
    label: &str,
    after_impact: f64,
) -> Result<Option<String>> {
    let root = case.output.froude_scale.sqrt();
    let Some((frame_time, file)) = read_pvd(&dir.join("particles.pvd"))
        .unwrap_or_default()
        .into_iter()
        .min_by(|a, b| {
            (a.0 * root - time)
                .abs()
                .total_cmp(&(b.0 * root - time).abs())
        })
    else {
        return Ok(None);
    };
    if (frame_time * root - time).abs() > 1.0 {
        return Ok(None);
    }
    let frame = read_snapshot(&dir.join(&file))?;
    let lambda = case.output.froude_scale;
    let names: Vec<&String> = case.materials.keys().collect();
    let mut fig = Figure::new(
        format!(
            "{label}: t = {after_impact:.2} s after impact (frame at {:.2} s)",
            frame_time * root - (time - after_impact)
        ),
        "x (m)",
        "z (m)",
    );
    let select = |keep: &dyn Fn(usize) -> bool| -> Vec<(f64, f64)> {
        (0..frame.position.len())
            .filter(|&i| keep(i))
            .map(|i| (frame.position[i][0] * lambda, frame.position[i][1] * lambda))
            .collect()
    };
    fig = fig.add("wall", select(&|i| frame.kind[i] == 1), Style::Dots);
    for (phase, name) in names.iter().enumerate() {
        let points = select(&|i| frame.kind[i] == 0 && frame.phase[i] == phase as i32);
        fig = fig.add(name.as_str(), points, Style::Dots);
    }
    let name = format!("snapshot_{label}_{after_impact:05.2}s.png");
    save_png(&fig, &dir.join(&name))?;
    Ok(Some(name))
}

fn write_markdown(dir: &Path, r: &Report) -> Result<()> {
    let mut md = String::new();
    let _ = writeln!(md, "# {}: landslide and tsunami report\n", r.case);
    let _ = writeln!(
        md,
        "All values at prototype (field) scale{}; t = 0 when the slide front crosses x = 0. \
         Reference values: ../shared/docs/lituya-case-notes.md §2.\n",
        if r.froude_scale != 1.0 {
            format!(" (computed at 1:{}, Froude similarity)", r.froude_scale)
        } else {
            String::new()
        }
    );
    let Some(impact) = r.impact else {
        let _ = writeln!(
            md,
            "The slide front never reached x = 0: no impact, no report."
        );
        return write_atomic(&dir.join("report.md"), md.as_bytes()).map_err(Into::into);
    };
    let _ = writeln!(
        md,
        "| quantity | isph | reference | error |\n|---|---|---|---|"
    );
    let _ = writeln!(
        md,
        "| impact time since release | {:.2} s | | |",
        impact.time_s
    );
    let _ = writeln!(
        md,
        "| mean slide velocity at impact (centre of mass) | {:.1} m/s | {IMPACT_REFERENCE_M_S} m/s | {} |",
        impact.mean_speed_m_s,
        relative(impact.mean_speed_m_s, IMPACT_REFERENCE_M_S)
    );
    let _ = writeln!(
        md,
        "| front velocity at impact | {:.1} m/s | | |",
        impact.front_speed_m_s
    );
    if let (Some(t), Some(v)) = (
        impact.centroid_crossing_after_impact_s,
        impact.centroid_crossing_speed_m_s,
    ) {
        let _ = writeln!(
            md,
            "| centroid velocity as it crosses x = 0 | {v:.1} m/s (at t = {t:.2} s) | | |"
        );
    }
    if let Some(p) = r.runup {
        let _ = writeln!(
            md,
            "| maximum run-up (the water's body on the headland slope) | {:.0} m at t = {:.1} s, x = {:.0} m | {RUNUP_REFERENCE_M} m | {} |",
            p.value_m,
            p.time_after_impact_s,
            p.x_m.unwrap_or(f64::NAN),
            relative(p.value_m, RUNUP_REFERENCE_M)
        );
    }
    if let Some(p) = r.runup_clumps {
        let _ = writeln!(
            md,
            "| highest water clump above the headland slope, joined to the body or not | {:.0} m at t = {:.1} s, x = {:.0} m | | |",
            p.value_m,
            p.time_after_impact_s,
            p.x_m.unwrap_or(f64::NAN)
        );
    }
    if let Some(p) = r.gauge_x885 {
        let _ = writeln!(
            md,
            "| maximum η at x = 885 m | {:.0} m at t = {:.1} s | ~150 m (lab, recalled, low confidence); 203 m (2024 mesh-free model) | |",
            p.value_m, p.time_after_impact_s
        );
    }
    if let Some(p) = r.max_amplitude {
        let _ = writeln!(
            md,
            "| maximum water elevation in the channel | {:.0} m at t = {:.1} s, x = {:.0} m | 120–160 m (empirical, case-notes §2.2) | |",
            p.value_m,
            p.time_after_impact_s,
            p.x_m.unwrap_or(f64::NAN)
        );
    }
    if let Some(p) = r.entry_thickness {
        let _ = writeln!(
            md,
            "| largest slide thickness at x = −67 m (normal) | {:.0} m at t = {:.1} s | 92 m initial, front ~+40 % (case-notes §1.2) | |",
            p.value_m, p.time_after_impact_s
        );
    }
    if let Some(n) = r.entry_pulses {
        let _ = writeln!(
            md,
            "| pulses of the entry thickness above half its maximum | {n} | 1 (a coherent slide) | |"
        );
    }
    let _ = writeln!(md);
    if let Some(run) = &r.run {
        let end = match (&run.error, run.finished) {
            (Some(e), _) => format!("stopped: {e}"),
            (None, true) => "finished".to_string(),
            (None, false) => "interrupted".to_string(),
        };
        let _ = writeln!(
            md,
            "The run reached {:.1} s after impact ({end}); {} velocities of runaway particles \
             were reset (`solver.runaway_speed`) and {} fluid particles left the domain \
             (`summary.json`).\n",
            run.reached_after_impact_s, run.runaway_resets, run.escaped_particles
        );
        let _ = writeln!(
            md,
            "This run is one draw of the model: where the water splashes, runs that differ only \
             in the rounding of their sums reach run-ups and wave heights some tens of per cent \
             apart (docs/validation.md). `isph sweep CASE --draws N` runs N draws and tables \
             their mean and standard error (docs/outputs.md).\n"
        );
        let e = &run.energy;
        let gj = |j: f64| j * energy_scale_gj(r.froude_scale);
        // Summaries written before the budget existed have none.
        if *e != EnergyTotals::default() {
            let _ = writeln!(
                md,
                "Energy of the water and the slide, Σ m (½|u|² + g z) (GJ per metre of \
                 channel, z = 0 at still water; docs/outputs.md): {:.1} at the start, {:.1} at the \
                 end. What the stages did over the run: pressure {:+.1} (with the piston's work, \
                 where there is one), viscous {:+.1}, walls {:+.1}, shifting {:+.1}, other {:+.1} \
                 (saturating particles' density, runaway resets, particles that left).\n",
                gj(e.initial_j),
                gj(e.final_j),
                gj(e.projection_j),
                gj(e.viscous_j),
                gj(e.walls_j),
                gj(e.shift_position_j + e.shift_velocity_j),
                gj(e.other_j),
            );
        }
    }
    for f in &r.figures {
        let _ = writeln!(md, "![{f}]({f})\n");
    }
    write_atomic(&dir.join("report.md"), md.as_bytes())?;
    let json = serde_json::to_string_pretty(r)?;
    write_atomic(&dir.join("report.json"), json.as_bytes())?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::pulses;

    #[test]
    fn pulses_count_separate_rises() {
        assert_eq!(pulses(&[0.0, 1.0, 4.0, 3.0, 1.0, 0.0]), 1);
        assert_eq!(pulses(&[0.0, 4.0, 0.0, 3.0, 0.0]), 2);
        assert_eq!(pulses(&[0.0, 0.0]), 0);
    }
}
