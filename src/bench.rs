//! `isph bench`: the dam break at several resolutions, timed per stage, for one or more variants
//! of the case (`--variant "solver.preconditioner=amg"`) run alternately in the same process, so
//! that a change is measured as a ratio against its baseline on the same noisy machine.

use crate::case;
use crate::output::vtu;
use crate::simulation::Simulation;
use crate::step::StageSeconds;
use anyhow::Result;
use std::path::Path;
use std::time::Instant;

/// Width of the dam-break column in `cases/dam_break.toml`, m.
const COLUMN_WIDTH: f64 = 0.146;

/// How long each run lasts.
#[derive(Clone, Copy, Debug)]
pub struct Length {
    /// Simulated seconds.
    pub time: f64,
    /// At most this many timed steps (whichever comes first).
    pub max_steps: Option<u64>,
    /// Steps run before the timing starts, counted in neither the steps nor the times (the
    /// memory peak includes them).
    pub warmup_steps: u64,
}

/// One timed run.
#[derive(Clone, Debug, serde::Serialize)]
pub struct BenchRow {
    pub variant: String,
    pub particles_across: usize,
    pub particles: usize,
    pub steps: u64,
    pub seconds: f64,
    pub stages: StageSeconds,
    pub ppe_iterations_mean: f64,
    /// Seconds to write one VTU frame of the final state.
    pub frame_seconds: f64,
    /// Resident memory added by the simulation, bytes per particle (None off Linux).
    pub bytes_per_particle: Option<f64>,
    /// The most resident memory the simulation added at any moment of the run (its set-up
    /// included), bytes per particle (None off Linux).
    pub peak_bytes_per_particle: Option<f64>,
}

impl BenchRow {
    pub fn seconds_per_step(&self) -> f64 {
        self.seconds / self.steps.max(1) as f64
    }
}

/// Runs the dam break with `across` particles over the column width, with `overrides`.
pub fn dam_break(across: usize, length: Length, variant: &str) -> Result<BenchRow> {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("cases/dam_break.toml");
    let dx = COLUMN_WIDTH / across as f64;
    let mut overrides = vec![
        format!("particles.dx={dx}"),
        format!("time.end={}", length.time),
    ];
    overrides.extend(
        variant
            .split(',')
            .map(str::trim)
            .filter(|s| !s.is_empty())
            .map(String::from),
    );
    let c = case::load(&path, &overrides)?;
    reset_peak_resident();
    let resident_before = resident_bytes();
    let mut sim = Simulation::from_case(&c).map_err(anyhow::Error::msg)?;
    // No frames are written: |D| only where a law reads it, as in a run between frames.
    sim.ws.strain_rate_output_from = f64::INFINITY;
    let unfinished = |sim: &Simulation<2>| sim.state.time < length.time * (1.0 - 1e-12);
    while unfinished(&sim) && sim.state.step < length.warmup_steps {
        sim.step(length.time - sim.state.time)?;
    }
    let first_timed = sim.state.step;
    let mut stages = StageSeconds::default();
    let mut iterations = 0usize;
    let started = Instant::now();
    while unfinished(&sim)
        && length
            .max_steps
            .is_none_or(|m| sim.state.step - first_timed < m)
    {
        let st = sim.step(length.time - sim.state.time)?;
        stages.add(&st.seconds);
        iterations += st.ppe.iterations;
    }
    let seconds = started.elapsed().as_secs_f64();
    let resident_after = resident_bytes();
    let peak = peak_resident_bytes();
    let frame = std::env::temp_dir().join(format!("isph-bench-{}.vtu", std::process::id()));
    let frame_started = Instant::now();
    vtu::write_particles(&frame, &sim.state.particles, &[])?;
    let frame_seconds = frame_started.elapsed().as_secs_f64();
    let _ = std::fs::remove_file(&frame);
    let s = &sim.state;
    let n = s.particles.len();
    let steps = s.step - first_timed;
    Ok(BenchRow {
        variant: variant.to_string(),
        particles_across: across,
        particles: n,
        steps,
        seconds,
        stages,
        ppe_iterations_mean: iterations as f64 / steps.max(1) as f64,
        frame_seconds,
        bytes_per_particle: resident_before
            .zip(resident_after)
            .map(|(a, b)| b.saturating_sub(a) as f64 / n as f64),
        peak_bytes_per_particle: resident_before
            .zip(peak)
            .map(|(a, b)| b.saturating_sub(a) as f64 / n as f64),
    })
}

/// Resident set size of this process in bytes, from /proc (Linux).
fn resident_bytes() -> Option<u64> {
    let statm = std::fs::read_to_string("/proc/self/statm").ok()?;
    let pages: u64 = statm.split_whitespace().nth(1)?.parse().ok()?;
    Some(pages * 4096)
}

/// Resets the process's peak resident set size to the current one (Linux: `/proc/self/clear_refs`),
/// so that each run's peak is its own.
fn reset_peak_resident() {
    let _ = std::fs::write("/proc/self/clear_refs", "5");
}

/// Peak resident set size since the last reset (`VmHWM`), bytes.
fn peak_resident_bytes() -> Option<u64> {
    let status = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = status.lines().find(|l| l.starts_with("VmHWM:"))?;
    let kib: u64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kib * 1024)
}

/// Markdown tables of dam-break runs: every resolution with every variant (the first variant is
/// the baseline of the ratio column), alternating variants at each resolution.
pub fn dam_break_table(
    resolutions: &[usize],
    length: Length,
    variants: &[String],
) -> Result<String> {
    let baseline = [String::new()];
    let variants = if variants.is_empty() {
        &baseline[..]
    } else {
        variants
    };
    let mut s = format!(
        "Dam break (column {COLUMN_WIDTH} m wide), {} s simulated{}{}, {} rayon threads\n\n",
        length.time,
        length
            .max_steps
            .map_or(String::new(), |m| format!(" or {m} steps")),
        if length.warmup_steps > 0 {
            format!(", timed after {} steps", length.warmup_steps)
        } else {
            String::new()
        },
        rayon::current_num_threads()
    );
    s += "| variant | a/dx | particles | steps | s/step | vs first | particle-steps/s | PPE it/step | neighbours | kernel sums | turbulence | viscous | PPE assembly, correction | PPE solve | shifting | frame s | bytes/particle | peak bytes/particle |\n";
    s += "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n";
    let bytes = |b: Option<f64>| b.map_or("—".to_string(), |b| format!("{b:.0}"));
    for &n in resolutions {
        let mut first: Option<f64> = None;
        for v in variants {
            let r = dam_break(n, length, v)?;
            let per_step = r.seconds_per_step();
            let ratio = per_step / *first.get_or_insert(per_step);
            let share = |x: f64| format!("{:.0} %", 100.0 * x / r.seconds);
            let st = &r.stages;
            s += &format!(
                "| {} | {} | {} | {} | {:.4} | {:.2} | {:.3e} | {:.1} | {} | {} | {} | {} | {} | {} | {} | {:.3} | {} | {} |\n",
                if v.is_empty() { "case as is" } else { v },
                r.particles_across,
                r.particles,
                r.steps,
                per_step,
                ratio,
                r.particles as f64 * r.steps as f64 / r.seconds,
                r.ppe_iterations_mean,
                share(st.neighbours),
                share(st.kernel_sums),
                share(st.turbulence),
                share(st.viscous),
                share(st.pressure - st.ppe_solve),
                share(st.ppe_solve),
                share(st.shifting),
                r.frame_seconds,
                bytes(r.bytes_per_particle),
                bytes(r.peak_bytes_per_particle),
            );
        }
    }
    Ok(s)
}
