//! Dam break (method-notes §3.6): the surge front in the dimensionless form Z = x/a against
//! T = t √(2g/a), with the checks the project can make on its own — a monotone front, an
//! early speed below the Ritter shallow-water bound 2√(2ga), and volume conservation, at two
//! spacings.

use super::{Report, load_case, prepare, volume_fraction};
use crate::output::write_table;
use crate::particles::Kind;
use crate::physics::energy::EnergyTotals;
use crate::plot::{Figure, Style, save_png};
use crate::probes::front;
use anyhow::Result;
use std::path::Path;

const A: f64 = 0.146;

/// A fluid particle with fewer fluid neighbours than this (about 48 in a full support) is
/// counted as spray.
const SPRAY_NEIGHBOURS: usize = 20;

/// Shares of the fluid particles that are interior (∇·r above the shifting band, as the volume
/// fraction counts them) and in spray: a volume fraction taken over a few remaining interior
/// particles says little, so the report gives both.
fn breakup(sim: &crate::simulation::Simulation<2>) -> (f64, f64) {
    let (s, pairs) = (&sim.state, &sim.ws.neighbours.pairs);
    let p = &s.particles;
    let limit = s.settings.free_surface_threshold + s.settings.shifting_band;
    let fluid: Vec<usize> = (0..p.len()).filter(|&i| p.kind[i] == Kind::Fluid).collect();
    let n = fluid.len().max(1) as f64;
    let interior = fluid
        .iter()
        .filter(|&&i| !p.free_surface[i] && p.div_position[i] > limit)
        .count();
    let spray = fluid
        .iter()
        .filter(|&&i| {
            let wet = pairs.range(i).filter(|&k| {
                let j = pairs.neighbour[k] as usize;
                j != i && p.kind[j] == Kind::Fluid
            });
            wet.count() < SPRAY_NEIGHBOURS
        })
        .count();
    (interior as f64 / n, spray as f64 / n)
}

/// What one run of the case at one spacing gives.
struct Run {
    dx: f64,
    /// (t, front x) every `SAMPLE` s, from t = 0.
    front: Vec<(f64, f64)>,
    /// Relative change of the mean interior kernel volume fraction from t = 0 to the end.
    fraction_change: f64,
    interior: f64,
    spray: f64,
    energy: EnergyTotals,
    /// (t, running sums of the stages) after every step, for the budget's figure.
    budget: Vec<(f64, EnergyTotals)>,
}

impl Run {
    fn label(&self) -> String {
        format!("a/{:.0}", A / self.dx)
    }
}

/// Interval of the front samples, s.
const SAMPLE: f64 = 0.005;

fn run_at(dx: f64) -> Result<Run> {
    let case = load_case("dam_break.toml", &[format!("particles.dx={dx}")])?;
    let mut sim = prepare(&case)?;
    let fraction0 = volume_fraction(&sim);
    let mut energy = EnergyTotals::default();
    let mut budget = Vec::new();
    let mut front_series = vec![(0.0, front(&sim.state, 0).unwrap_or(0.0))];
    let mut t = 0.0;
    while t < case.time.end - 1e-12 {
        t = (t + SAMPLE).min(case.time.end);
        sim.advance_to_with(t, |stats, state| {
            energy.add(&stats.energy, state.step == 1);
            budget.push((state.time, energy));
        })?;
        front_series.push((t, front(&sim.state, 0).unwrap_or(f64::NAN)));
    }
    let fraction_change = (volume_fraction(&sim) - fraction0).abs() / fraction0;
    let (interior, spray) = breakup(&sim);
    Ok(Run {
        dx,
        front: front_series,
        fraction_change,
        interior,
        spray,
        energy,
        budget,
    })
}

/// The case at its own spacing and at half of it (fast: a/10 and a/20). The front checks hold
/// at both; the volume-fraction drift must fall when dx halves, as the errors of the channel
/// flows must, and (full) be below 2 % at the finer spacing.
pub fn run(out: &Path, fast: bool) -> Result<Report> {
    let case = load_case("dam_break.toml", &[])?;
    let g = case.physics.gravity[1].abs();
    let coarse = if fast { 0.0146 } else { case.particles.dx };
    let runs = [run_at(coarse)?, run_at(0.5 * coarse)?];
    let tank = 4.0 * A;
    let mut r = Report::new("dam_break", fast);
    let ritter = 2.0 * (g * 2.0 * A).sqrt();
    for run in &runs {
        let label = run.label();
        r.notes.push(format!(
            "{label}: at the end {:.1} % of the water is interior (the sample of the volume \
             fraction) and {:.1} % spray (fewer than {SPRAY_NEIGHBOURS} fluid neighbours in the \
             support)",
            100.0 * run.interior,
            100.0 * run.spray
        ));
        let e = &run.energy;
        let share = |j: f64| 100.0 * j / e.initial_j;
        r.notes.push(format!(
            "{label}: the mechanical energy ½|u|² + g z of the water changed by {:+.1} % \
             (nothing in the case can add to it): projection {:+.2} %, walls {:+.2} %, shift of \
             the positions {:+.2} %, its Taylor correction {:+.2} %, viscous {:+.2} %, the rest \
             {:+.2} %",
            share(e.final_j - e.initial_j),
            share(e.projection_j),
            share(e.walls_j),
            share(e.shift_position_j),
            share(e.shift_velocity_j),
            share(e.viscous_j),
            share(e.other_j),
        ));
        let retreat = run
            .front
            .windows(2)
            .map(|w| w[0].1 - w[1].1)
            .fold(0.0, f64::max);
        r.below(
            format!("largest retreat of the front / dx, {label}"),
            retreat / run.dx,
            0.5,
        );
        let before_impact: Vec<&(f64, f64)> = run
            .front
            .iter()
            .filter(|(_, x)| *x < tank - 2.0 * run.dx)
            .collect();
        let speed = before_impact
            .windows(4)
            .map(|w| (w[3].1 - w[0].1) / (w[3].0 - w[0].0))
            .fold(0.0, f64::max);
        r.below(
            format!("front speed before impact / Ritter bound {ritter:.3} m/s, {label}"),
            speed / ritter,
            1.0,
        );
    }
    let [coarse_run, fine_run] = &runs;
    let fine_label = fine_run.label();
    for run in &runs {
        r.notes.push(format!(
            "{}: the interior kernel volume fraction changed by {:.2} %",
            run.label(),
            100.0 * run.fraction_change
        ));
    }
    // The 2 % bound is for a/dx ≥ 40 (method-notes' minimum); the fast spacings show the trend.
    if !fast {
        r.below(
            format!("relative change of the interior kernel volume fraction, {fine_label}"),
            fine_run.fraction_change,
            0.02,
        );
    }
    r.above(
        "volume-fraction change ratio coarse/fine",
        coarse_run.fraction_change / fine_run.fraction_change,
        1.0,
    );

    let scale = (2.0 * g / A).sqrt();
    let mut rows = Vec::new();
    for run in &runs {
        rows.extend(
            run.front
                .iter()
                .map(|(t, x)| vec![A / run.dx, *t, *x, t * scale, x / A]),
        );
    }
    write_table(
        &out.join("front.csv"),
        &["a_over_dx", "time_s", "front_x_m", "T", "Z"],
        &rows,
    )?;
    r.files.push("front.csv".into());
    let ritter_line: Vec<(f64, f64)> = (0..=20)
        .map(|k| {
            let tt = 3.0 * k as f64 / 20.0;
            (tt, (1.0 + 2.0 * tt).min(4.0))
        })
        .collect();
    let mut fig = Figure::new("Dam break surge front", "T = t sqrt(2g/a)", "Z = x/a");
    for run in &runs {
        let dimensionless = run.front.iter().map(|(t, x)| (t * scale, x / A)).collect();
        fig = fig.add(
            format!("ISPH front, a/dx = {:.0}", A / run.dx),
            dimensionless,
            Style::Points,
        );
    }
    let fig = fig.add(
        "Ritter bound Z = 1 + 2T (to the wall)",
        ritter_line,
        Style::Dashed,
    );
    save_png(&fig, &out.join("dam_break_front.png"))?;
    r.files.push("dam_break_front.png".into());
    let (budget, e0) = (&fine_run.budget, fine_run.energy.initial_j);
    let series = |stage: fn(&EnergyTotals) -> f64| -> Vec<(f64, f64)> {
        budget
            .iter()
            .map(|(t, e)| (*t, 100.0 * stage(e) / e0))
            .collect()
    };
    let fig = Figure::new(
        format!("Dam break energy budget (running sums), {fine_label}"),
        "t (s)",
        "% of the initial mechanical energy",
    )
    .add("E - E0", series(|e| e.final_j - e.initial_j), Style::Line)
    .add("projection", series(|e| e.projection_j), Style::Line)
    .add("walls", series(|e| e.walls_j), Style::Line)
    .add(
        "shifting",
        series(|e| e.shift_position_j + e.shift_velocity_j),
        Style::Line,
    )
    .add("viscous", series(|e| e.viscous_j), Style::Line);
    save_png(&fig, &out.join("dam_break_energy.png"))?;
    r.files.push("dam_break_energy.png".into());
    Ok(r)
}
