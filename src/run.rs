//! The time loop of `isph run`: steps, frames, probes, progress and the summary. Every file it
//! writes is complete at any moment: frames and the summary are replaced atomically, probe rows
//! are appended whole.

use crate::case::{BuildReport, Case};
use crate::checkpoint::{self, Checkpoint, CheckpointError};
use crate::neighbours::PairList;
use crate::output::step_log::{STEP_COLUMNS, step_row};
use crate::output::{CsvWriter, Field, FieldData, PvdWriter, write_atomic, write_particles};
use crate::particles::Kind;
use crate::physics::energy::EnergyTotals;
use crate::physics::pressure::mean_interior_volume_fraction;
use crate::physics::saturation;
use crate::physics::timestep::Limit;
use crate::probes::{ProbeProgress, Probes};
use crate::simulation::Simulation;
use crate::state::State;
use crate::step::{self, StageSeconds, StepError};
use indicatif::{ProgressBar, ProgressStyle};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::time::Instant;

#[derive(Clone, Debug)]
pub struct RunOptions {
    pub out: PathBuf,
    /// Replace an existing, non-empty output folder.
    pub force: bool,
    /// Show a progress bar (only drawn on a terminal).
    pub progress: bool,
    /// Continue from this checkpoint, in the output folder that holds it.
    pub restart: Option<PathBuf>,
}

#[derive(Debug, thiserror::Error)]
pub enum RunError {
    #[error(
        "output folder {0} exists and is not empty; pass --force to overwrite it or choose another --out"
    )]
    OutputExists(PathBuf),
    #[error("cannot write output in {path}: {cause}")]
    Io {
        path: PathBuf,
        cause: std::io::Error,
    },
    #[error("{0}")]
    Setup(String),
    #[error(transparent)]
    Checkpoint(#[from] CheckpointError),
    #[error("the run stopped: {cause} (last good frame and summary are in {out})")]
    Step { cause: StepError, out: PathBuf },
    #[error(
        "interrupted at t = {time:.6} s by a signal; the frame of that moment, the probes and the summary are in {out}"
    )]
    Interrupted { time: f64, out: PathBuf },
}

/// The `error` of `summary.json` when a signal stopped the run (its checkpoint continues it).
pub const INTERRUPTED: &str = "interrupted by a signal";

/// Set by SIGINT or SIGTERM; the run loop stops cleanly at the end of the step.
static STOP_REQUESTED: std::sync::atomic::AtomicBool = std::sync::atomic::AtomicBool::new(false);

extern "C" fn request_stop(_signal: libc::c_int) {
    // Only an atomic store: async-signal-safe.
    STOP_REQUESTED.store(true, std::sync::atomic::Ordering::SeqCst);
}

/// Makes Ctrl-C and SIGTERM end the run after the current step instead of killing it.
fn catch_stop_signals() {
    let handler = request_stop as extern "C" fn(libc::c_int) as libc::sighandler_t;
    // SAFETY: the handler only stores to an atomic, which is async-signal-safe.
    unsafe {
        libc::signal(libc::SIGINT, handler);
        libc::signal(libc::SIGTERM, handler);
    }
}

/// Per-limit counts of the time-step constraint that set Δt.
#[derive(Clone, Debug, Default, Serialize, Deserialize)]
pub struct TimeStepHistory {
    /// f64::MAX until the first step (JSON has no infinity).
    pub min_s: f64,
    pub max_s: f64,
    pub mean_s: f64,
    pub limited_by: BTreeMap<String, u64>,
}

#[derive(Clone, Debug, Default, Serialize, Deserialize)]
pub struct Summary {
    pub case: String,
    pub finished: bool,
    /// Why the run stopped early, if it did.
    pub error: Option<String>,
    pub particles: BuildReport,
    pub simulated_time_s: f64,
    pub end_time_s: f64,
    pub steps: u64,
    pub wall_time_s: f64,
    pub time_per_step_s: f64,
    pub particle_steps_per_s: f64,
    pub ppe_iterations_mean: f64,
    pub ppe_iterations_max: usize,
    pub ppe_residual_max: f64,
    /// Share of the step time spent in the PPE (assembly, solve, correction).
    pub ppe_time_fraction: f64,
    pub neighbour_time_fraction: f64,
    /// Wall seconds of the steps by stage (`stage_seconds.total` is all of them).
    #[serde(default)]
    pub stage_seconds: StageSeconds,
    pub time_step: TimeStepHistory,
    /// Relative change of the total fluid mass since the start.
    pub mass_error: f64,
    /// Fluid particles removed after leaving the domain box.
    pub escaped_particles: usize,
    /// Velocity resets of runaway particles (`solver.runaway_speed`).
    #[serde(default)]
    pub runaway_resets: usize,
    /// Steps whose neighbour list at rⁿ⁺¹ needed a new scan of the cells because a particle had
    /// moved more than half the skin since the scan at r* (`Neighbours::refresh`).
    #[serde(default)]
    pub neighbour_rescans: usize,
    /// Relative change since the start of the mean kernel volume fraction Σ_j V_j W_ij of
    /// interior fluid particles (compression shows here; Σ V_i itself is constant).
    pub volume_error: f64,
    pub frames: usize,
    /// Times the run was continued from a checkpoint.
    #[serde(default)]
    pub restarts: usize,
    #[serde(default)]
    pub health: RunHealth,
    /// The fluid's mechanical energy at the start and the end, and the run's sum of each
    /// stage's change (`physics::energy`).
    #[serde(default)]
    pub energy: EnergyTotals,
}

/// How well the particle arrangement and the projection held up over the run: the numbers to
/// read when a run slows down or stops (docs/outputs.md).
#[derive(Clone, Debug, Default, Serialize, Deserialize)]
pub struct RunHealth {
    /// The closest two fluid particles seen, in units of dx (null before the first step).
    pub min_spacing_dx: Option<f64>,
    /// The fastest fluid particle seen, m/s.
    pub max_speed_m_s: f64,
    /// Mean over the steps of the volume strain per step |∇·u|Δt before and after the
    /// projection (means over the fluid), and the largest strain left after it.
    pub strain_before_mean: f64,
    pub strain_after_mean: f64,
    pub strain_after_max: f64,
}

/// Total fluid mass, and the mean kernel volume fraction of interior fluid particles.
fn fluid_totals(s: &State<2>, pairs: &PairList<2>) -> (f64, f64) {
    let p = &s.particles;
    let mass = (0..p.len())
        .filter(|&i| p.kind[i] == Kind::Fluid)
        .map(|i| p.mass(i))
        .sum();
    (mass, mean_interior_volume_fraction(s, pairs))
}

/// Prepares the output folder: refuses a non-empty one unless forced.
fn prepare_output(opts: &RunOptions) -> Result<(), RunError> {
    let io = |cause| RunError::Io {
        path: opts.out.clone(),
        cause,
    };
    if opts.out.exists() {
        let non_empty = std::fs::read_dir(&opts.out).map_err(io)?.next().is_some();
        if non_empty && !opts.force {
            return Err(RunError::OutputExists(opts.out.clone()));
        }
        if non_empty {
            for sub in ["particles", "probes"] {
                let p = opts.out.join(sub);
                if p.exists() {
                    std::fs::remove_dir_all(&p).map_err(io)?;
                }
            }
        }
    }
    std::fs::create_dir_all(opts.out.join("particles")).map_err(io)?;
    Ok(())
}

struct Frames {
    pvd: PvdWriter,
    dir: PathBuf,
    count: usize,
}

impl Frames {
    fn write(&mut self, s: &State<2>, label: &str) -> std::io::Result<()> {
        let name = format!("{label}_{:05}.vtu", self.count);
        let saturation: Vec<f64> = (0..s.particles.len())
            .map(|i| saturation::fraction_of(s, i))
            .collect();
        let extra = [Field {
            name: "saturation",
            data: FieldData::Scalar(&saturation),
        }];
        write_particles(&self.dir.join(&name), &s.particles, &extra)?;
        self.pvd.add(s.time, format!("particles/{name}"))?;
        self.count += 1;
        Ok(())
    }

    /// Reopens the frames of a checkpoint: its collection, with the frame files written after
    /// it removed.
    fn resume(out: &Path, entries: Vec<(f64, String)>) -> std::io::Result<Self> {
        let dir = out.join("particles");
        let count = entries.len();
        for entry in std::fs::read_dir(&dir)? {
            let path = entry?.path();
            let index = path
                .file_stem()
                .and_then(|n| n.to_str())
                .and_then(|n| n.rsplit_once('_'))
                .and_then(|(_, i)| i.parse::<usize>().ok());
            if index.is_some_and(|i| i >= count) {
                std::fs::remove_file(&path)?;
            }
        }
        let pvd = PvdWriter::with_entries(out.join("particles.pvd"), entries);
        pvd.write()?;
        Ok(Self { pvd, dir, count })
    }
}

/// Running totals of a run, turned into the summary's figures.
#[derive(Clone, Debug, Default, Serialize, Deserialize)]
struct Totals {
    iterations: usize,
    #[serde(default)]
    strain_before: f64,
    #[serde(default)]
    strain_after: f64,
    /// Wall seconds of every step, by stage.
    #[serde(default)]
    stages: StageSeconds,
    /// Wall-clock seconds of the sessions before the last restart.
    earlier_wall_seconds: f64,
    mass0: f64,
    volume0: f64,
    limits: BTreeMap<String, u64>,
}

impl Totals {
    fn fill(
        &self,
        summary: &mut Summary,
        s: &State<2>,
        pairs: &PairList<2>,
        frames: usize,
        started: Instant,
    ) {
        let steps = summary.steps.max(1) as f64;
        let share = |seconds: f64| {
            if self.stages.total > 0.0 {
                seconds / self.stages.total
            } else {
                0.0
            }
        };
        summary.simulated_time_s = s.time;
        summary.wall_time_s = self.earlier_wall_seconds + started.elapsed().as_secs_f64();
        summary.time_per_step_s = self.stages.total / steps;
        summary.particle_steps_per_s = share(s.particles.len() as f64 * steps);
        summary.ppe_iterations_mean = self.iterations as f64 / steps;
        summary.health.strain_before_mean = self.strain_before / steps;
        summary.health.strain_after_mean = self.strain_after / steps;
        summary.ppe_time_fraction = share(self.stages.pressure);
        summary.neighbour_time_fraction = share(self.stages.neighbours);
        summary.stage_seconds = self.stages;
        summary.time_step.mean_s = s.time / steps;
        summary.time_step.limited_by = self.limits.clone();
        let (mass, volume) = fluid_totals(s, pairs);
        summary.mass_error = (mass - self.mass0) / self.mass0;
        summary.escaped_particles = s.escaped;
        summary.volume_error = (volume - self.volume0) / self.volume0;
        summary.frames = frames;
    }
}

/// The run loop's bookkeeping, carried (as JSON) by a checkpoint.
#[derive(Clone, Debug, Serialize, Deserialize)]
struct Progress {
    summary: Summary,
    totals: Totals,
    next_frame: f64,
    next_probe: f64,
    next_checkpoint: f64,
    frames: Vec<(f64, String)>,
    step_rows: u64,
    probes: Vec<ProbeProgress>,
}

/// Writes `OUT/checkpoint.bin` for the state at the end of the current step.
fn save_checkpoint(
    out: &Path,
    case: &Case,
    s: &State<2>,
    progress: &Progress,
) -> std::io::Result<()> {
    let c = Checkpoint {
        fingerprint: checkpoint::fingerprint(case),
        time: s.time,
        step: s.step,
        wall_clock: s.wall_clock,
        escaped: s.escaped,
        particles: s.particles.clone(),
        progress: serde_json::to_string(progress).map_err(std::io::Error::other)?,
    };
    write_atomic(&out.join("checkpoint.bin"), &c.encode())
}

/// Runs a built case to its end time, writing everything under `opts.out`; with
/// `opts.restart`, continues the run of that checkpoint instead of starting at t = 0.
pub fn run(
    case: &Case,
    state: State<2>,
    report: BuildReport,
    opts: &RunOptions,
) -> Result<Summary, RunError> {
    let out = opts.out.clone();
    let io = |cause| RunError::Io {
        path: out.clone(),
        cause,
    };
    let resumed = match &opts.restart {
        Some(path) => {
            let c = Checkpoint::<2>::load(path, case)?;
            let progress: Progress = serde_json::from_str(&c.progress).map_err(|e| {
                RunError::Setup(format!("{}: unreadable run progress: {e}", path.display()))
            })?;
            Some((c, progress))
        }
        None => {
            prepare_output(opts)?;
            None
        }
    };
    let resolved =
        serde_json::to_string_pretty(case).map_err(|e| RunError::Setup(e.to_string()))?;
    write_atomic(&out.join("case.json"), resolved.as_bytes()).map_err(io)?;

    let mut state = state;
    let (mut summary, mut totals, progress) = match resumed {
        Some((c, progress)) => {
            state.particles = c.particles;
            state.time = c.time;
            state.step = c.step;
            state.wall_clock = c.wall_clock;
            state.escaped = c.escaped;
            let mut summary = progress.summary.clone();
            summary.restarts += 1;
            let mut totals = progress.totals.clone();
            totals.earlier_wall_seconds = summary.wall_time_s;
            (summary, totals, Some(progress))
        }
        None => (
            Summary {
                case: case.name.clone(),
                particles: report,
                time_step: TimeStepHistory {
                    min_s: f64::MAX,
                    ..Default::default()
                },
                ..Default::default()
            },
            Totals {
                limits: Limit::ALL
                    .iter()
                    .map(|l| (l.name().to_string(), 0))
                    .collect(),
                ..Default::default()
            },
            None,
        ),
    };
    summary.end_time_s = case.time.end;
    summary.finished = false;
    summary.error = None;
    write_summary(&out, &summary).map_err(io)?;

    let mut sim = if progress.is_some() {
        Simulation::resume(state)
    } else {
        Simulation::new(state)
    }
    .map_err(RunError::Setup)?;
    if progress.is_some() {
        // The report of the stopped run re-timed its probe files; the run appends to the raw ones.
        for spec in &case.probe {
            let path = out.join("probes").join(format!("{}.csv", spec.name()));
            if path.exists() {
                crate::report::timeline::undo_retime(&path)
                    .map_err(|e| RunError::Setup(format!("{e:#}")))?;
            }
        }
    }
    let mut probes = Probes::create(
        &case.probe,
        &sim.state,
        &out.join("probes"),
        case.output.froude_scale,
        progress.as_ref().map(|p| p.probes.as_slice()),
    )
    .map_err(io)?;
    let steps_path = out.join("steps.csv");
    let mut step_log = match &progress {
        Some(p) => CsvWriter::resume(&steps_path, &STEP_COLUMNS, p.step_rows),
        None => CsvWriter::create(&steps_path, &STEP_COLUMNS),
    }
    .map_err(io)?;
    let mut frames = match &progress {
        Some(p) => Frames::resume(&out, p.frames.clone()).map_err(io)?,
        None => Frames {
            pvd: PvdWriter::new(out.join("particles.pvd")),
            dir: out.join("particles"),
            count: 0,
        },
    };
    let checkpoint_interval = if case.output.checkpoint_interval > 0.0 {
        case.output.checkpoint_interval
    } else {
        case.output.interval
    };
    let (mut next_frame, mut next_probe, mut next_checkpoint) = match &progress {
        Some(p) => (p.next_frame, p.next_probe, p.next_checkpoint),
        None => {
            if case.output.frames {
                frames.write(&sim.state, "frame").map_err(io)?;
            }
            probes.sample(&sim.state).map_err(io)?;
            probes.sample_profiles(&sim.state).map_err(io)?;
            (totals.mass0, totals.volume0) = fluid_totals(&sim.state, &sim.ws.neighbours.pairs);
            (
                case.output.interval,
                case.output.probe_interval,
                checkpoint_interval,
            )
        }
    };
    let started = Instant::now();
    let progress_bar = if opts.progress {
        ProgressBar::new(1000)
    } else {
        ProgressBar::hidden()
    };
    progress_bar.set_style(
        ProgressStyle::with_template(
            "{bar:30} {percent:>3}% t={msg} [{elapsed_precise}<{eta_precise}]",
        )
        .unwrap_or_else(|_| ProgressStyle::default_bar()),
    );
    let end = case.time.end;
    // Everything a checkpoint needs beside the state, as it stands after the current step.
    let bookkeeping = |summary: &Summary,
                       totals: &Totals,
                       frames: &Frames,
                       step_log: &CsvWriter,
                       probes: &Probes,
                       next: (f64, f64, f64)| Progress {
        summary: summary.clone(),
        totals: totals.clone(),
        next_frame: next.0,
        next_probe: next.1,
        next_checkpoint: next.2,
        frames: frames.pvd.entries().to_vec(),
        step_rows: step_log.rows(),
        probes: probes.progress(),
    };

    catch_stop_signals();
    let (mut interrupted, mut stop_requested) = (false, false);
    let result = loop {
        if sim.state.time >= end * (1.0 - 1e-12) {
            break Ok(());
        }
        stop_requested |= STOP_REQUESTED.swap(false, std::sync::atomic::Ordering::SeqCst);
        // A signal stops the run at the first step after which a run continued from its
        // checkpoint makes the same steps (at most `solver.multigrid_reuse` − 1 steps on).
        if stop_requested && sim.can_stop_exactly() {
            interrupted = true;
            break Ok(());
        }
        let remaining = end - sim.state.time;
        // Where no law reads |D|, only a step that ends on a frame computes it.
        sim.ws.strain_rate_output_from = if case.output.frames {
            next_frame
        } else {
            f64::INFINITY
        };
        let stats = match sim.step(remaining) {
            Ok(s) => s,
            Err(e) => break Err(e),
        };
        summary.steps += 1;
        summary.runaway_resets += stats.runaway_resets;
        summary.neighbour_rescans += usize::from(stats.neighbours_rescanned);
        summary.energy.add(&stats.energy, summary.steps == 1);
        step_log
            .row(&step_row(sim.state.time, &stats))
            .map_err(io)?;
        totals.iterations += stats.ppe.iterations;
        totals.strain_before += stats.ppe.strain_before;
        totals.strain_after += stats.ppe.strain_after;
        let health = &mut summary.health;
        health.strain_after_max = health.strain_after_max.max(stats.ppe.strain_after);
        health.max_speed_m_s = health.max_speed_m_s.max(stats.max_speed);
        if stats.min_spacing_dx.is_finite() {
            let seen = health.min_spacing_dx.unwrap_or(f64::INFINITY);
            health.min_spacing_dx = Some(seen.min(stats.min_spacing_dx));
        }
        summary.ppe_iterations_max = summary.ppe_iterations_max.max(stats.ppe.iterations);
        summary.ppe_residual_max = summary.ppe_residual_max.max(stats.ppe.relative_residual);
        totals.stages.add(&stats.seconds);
        let h = &mut summary.time_step;
        h.min_s = h.min_s.min(stats.dt);
        h.max_s = h.max_s.max(stats.dt);
        *totals
            .limits
            .entry(stats.limit.name().to_string())
            .or_default() += 1;

        if step::reaches(sim.state.time, next_probe) {
            probes.sample(&sim.state).map_err(io)?;
            next_probe = sim.state.time + case.output.probe_interval;
        }
        probes.sample_profiles(&sim.state).map_err(io)?;
        let frame_due = case.output.frames && step::reaches(sim.state.time, next_frame);
        let checkpoint_due = step::reaches(sim.state.time, next_checkpoint);
        if frame_due {
            frames.write(&sim.state, "frame").map_err(io)?;
            next_frame += case.output.interval;
            while next_frame <= sim.state.time {
                next_frame += case.output.interval;
            }
        }
        if frame_due || checkpoint_due {
            totals.fill(
                &mut summary,
                &sim.state,
                &sim.ws.neighbours.pairs,
                frames.count,
                started,
            );
        }
        if frame_due {
            write_summary(&out, &summary).map_err(io)?;
        }
        if checkpoint_due {
            while next_checkpoint <= sim.state.time + 1e-12 {
                next_checkpoint += checkpoint_interval;
            }
            let p = bookkeeping(
                &summary,
                &totals,
                &frames,
                &step_log,
                &probes,
                (next_frame, next_probe, next_checkpoint),
            );
            save_checkpoint(&out, case, &sim.state, &p).map_err(io)?;
            sim.forget_preconditioners();
        }
        progress_bar.set_position((1000.0 * sim.state.time / end) as u64);
        progress_bar.set_message(format!(
            "{:.4} s  step {}  dt {:.2e} ({})  PPE {} it  closest {:.2} dx  fastest {:.3} m/s",
            sim.state.time,
            sim.state.step,
            stats.dt,
            stats.limit.name(),
            stats.ppe.iterations,
            stats.min_spacing_dx,
            stats.max_speed
        ));
    };
    progress_bar.finish_and_clear();
    sim.ensure_pairs().map_err(RunError::Setup)?;
    totals.fill(
        &mut summary,
        &sim.state,
        &sim.ws.neighbours.pairs,
        frames.count,
        started,
    );
    let next = (next_frame, next_probe, next_checkpoint);
    match result {
        Ok(()) if interrupted => {
            // The checkpoint first: a restart drops the extra frame of the interruption, so
            // its frames are those of an uninterrupted run.
            let p = bookkeeping(&summary, &totals, &frames, &step_log, &probes, next);
            save_checkpoint(&out, case, &sim.state, &p).map_err(io)?;
            if case.output.frames {
                frames.write(&sim.state, "frame").map_err(io)?;
            }
            summary.frames = frames.count;
            summary.error = Some(INTERRUPTED.to_string());
            write_summary(&out, &summary).map_err(io)?;
            Err(RunError::Interrupted {
                time: sim.state.time,
                out,
            })
        }
        Ok(()) => {
            let p = bookkeeping(&summary, &totals, &frames, &step_log, &probes, next);
            save_checkpoint(&out, case, &sim.state, &p).map_err(io)?;
            summary.finished = true;
            write_summary(&out, &summary).map_err(io)?;
            Ok(summary)
        }
        Err(cause) => {
            // Keep the failing sim.state for inspection next to the last good frame; the last
            // checkpoint stays that of a good state.
            let _ = frames.write(&sim.state, "failed");
            summary.error = Some(cause.to_string());
            write_summary(&out, &summary).map_err(io)?;
            Err(RunError::Step { cause, out })
        }
    }
}

fn write_summary(out: &Path, summary: &Summary) -> std::io::Result<()> {
    let mut s = summary.clone();
    if s.time_step.min_s == f64::MAX {
        s.time_step.min_s = 0.0;
    }
    let text = serde_json::to_string_pretty(&s).map_err(std::io::Error::other)?;
    write_atomic(&out.join("summary.json"), text.as_bytes())
}

/// What `isph check` reports about the work a case will take.
#[derive(Clone, Copy, Debug)]
pub struct Estimate {
    pub initial_dt: f64,
    pub initial_limit: Limit,
    /// Velocity scale used for the CFL estimate: the largest of the initial speeds and the
    /// free-fall speed √(2 g H) over the fluid's height H.
    pub velocity_scale: f64,
    pub steps: f64,
    pub particle_steps: f64,
}

pub fn estimate(case: &Case, s: &State<2>) -> Estimate {
    let crate::physics::timestep::TimeStep {
        dt: initial_dt,
        limit: initial_limit,
        ..
    } = crate::physics::timestep::choose(s, None);
    let p = &s.particles;
    let fluid: Vec<usize> = (0..p.len()).filter(|&i| p.kind[i] == Kind::Fluid).collect();
    let (lo, hi) = fluid
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), &i| {
            (lo.min(p.position[i][1]), hi.max(p.position[i][1]))
        });
    let fall = (2.0 * s.gravity.norm() * (hi - lo).max(0.0)).sqrt();
    let speed = fluid
        .iter()
        .map(|&i| p.velocity[i].norm())
        .fold(0.0, f64::max);
    let velocity_scale = fall.max(speed);
    let st = &s.settings;
    let mut dt = initial_dt;
    if velocity_scale > 0.0 {
        dt = dt.min(st.cfl * s.h() / velocity_scale);
    }
    let steps = (case.time.end / dt).ceil();
    Estimate {
        initial_dt,
        initial_limit,
        velocity_scale,
        steps,
        particle_steps: steps * p.len() as f64,
    }
}
