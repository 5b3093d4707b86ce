//! `isph bench`: the dam break at several resolutions, timed per stage. Wall-clock figures on a
//! shared machine are noisy; compare versions by running both in one session.

use crate::case;
use crate::simulation::Simulation;
use anyhow::Result;
use std::path::Path;
use std::time::Instant;

/// One timed run.
#[derive(Clone, Debug, serde::Serialize)]
pub struct BenchRow {
    pub particles_across: usize,
    pub particles: usize,
    pub steps: u64,
    pub seconds: f64,
    pub steps_per_s: f64,
    pub particle_steps_per_s: f64,
    pub ppe_fraction: f64,
    pub neighbour_fraction: f64,
    pub ppe_iterations_mean: f64,
}

/// Runs the dam break with `across` particles over the column width for `time` seconds.
pub fn dam_break(across: usize, time: f64) -> Result<BenchRow> {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("cases/dam_break.toml");
    let dx = 0.146 / across as f64;
    let c = case::load(
        &path,
        &[format!("particles.dx={dx}"), format!("time.end={time}")],
    )?;
    let mut sim = Simulation::from_case(&c).map_err(anyhow::Error::msg)?;
    let (mut ppe, mut neighbours, mut iterations) = (0.0, 0.0, 0usize);
    let started = Instant::now();
    while sim.state.time < time * (1.0 - 1e-12) {
        let remaining = time - sim.state.time;
        let st = sim.step(remaining)?;
        ppe += st.seconds.pressure;
        neighbours += st.seconds.neighbours;
        iterations += st.ppe.iterations;
    }
    let seconds = started.elapsed().as_secs_f64();
    let s = &sim.state;
    let steps = s.step;
    Ok(BenchRow {
        particles_across: across,
        particles: s.particles.len(),
        steps,
        seconds,
        steps_per_s: steps as f64 / seconds,
        particle_steps_per_s: (s.particles.len() as f64 * steps as f64) / seconds,
        ppe_fraction: ppe / seconds,
        neighbour_fraction: neighbours / seconds,
        ppe_iterations_mean: iterations as f64 / steps.max(1) as f64,
    })
}

/// A Markdown table of dam-break runs at the given resolutions.
pub fn dam_break_table(resolutions: &[usize], time: f64) -> Result<String> {
    let mut s = format!(
        "Dam break (a = 0.146 m), {time} s simulated, {} rayon threads\n\n| a/dx | particles | steps | wall s | steps/s | particle-steps/s | PPE share | neighbour share | PPE it/step |\n|---|---|---|---|---|---|---|---|---|\n",
        rayon::current_num_threads()
    );
    for &n in resolutions {
        let r = dam_break(n, time)?;
        s += &format!(
            "| {} | {} | {} | {:.2} | {:.1} | {:.3e} | {:.0} % | {:.0} % | {:.1} |\n",
            r.particles_across,
            r.particles,
            r.steps,
            r.seconds,
            r.steps_per_s,
            r.particle_steps_per_s,
            100.0 * r.ppe_fraction,
            100.0 * r.neighbour_fraction,
            r.ppe_iterations_mean
        );
    }
    Ok(s)
}
