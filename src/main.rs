//! The `isph` command line: run, check, validate and bench cases.

use anyhow::{Context, Result, bail};
use clap::{Parser, Subcommand};
use isph::case;
use isph::run::{RunOptions, run};
use std::io::IsTerminal;
use std::path::{Path, PathBuf};

#[derive(Parser)]
#[command(
    name = "isph",
    version,
    about = "Multi-phase incompressible SPH for landslide-generated tsunamis"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Run a case file.
    Run {
        case: PathBuf,
        /// Output folder (default: runs/<case name>).
        #[arg(long)]
        out: Option<PathBuf>,
        /// Override a case value by its dotted path, e.g. --set time.end=0.5 (repeatable).
        #[arg(long = "set", value_name = "KEY=VALUE")]
        sets: Vec<String>,
        /// Overwrite a non-empty output folder.
        #[arg(long)]
        force: bool,
        /// No progress bar.
        #[arg(long)]
        quiet: bool,
        /// Continue the run of this checkpoint (OUT/checkpoint.bin) in its folder; the case
        /// and --set values must be those of the run (only time.end may change).
        #[arg(long, value_name = "CHECKPOINT")]
        restart: Option<PathBuf>,
    },
    /// Check a case file and print what it would build, without running it.
    Check {
        case: PathBuf,
        #[arg(long = "set", value_name = "KEY=VALUE")]
        sets: Vec<String>,
    },
    /// Run a validation against its reference and write metrics and plots.
    Validate {
        /// One of: operators, hydrostatic, poiseuille, couette, taylor_green, dam_break,
        /// non_newtonian_channel, two_phase, bingham, piston, free_slip_slope,
        /// turbulent_channel, laminar_limit, all.
        name: String,
        /// Output folder (default: validation/results/<name> for the full version as it is, where
        /// the recorded results live; runs/validate/<name> with --fast or --set, so that neither
        /// overwrites them).
        #[arg(long)]
        out: Option<PathBuf>,
        /// The coarse, quick version that `cargo test` also runs.
        #[arg(long)]
        fast: bool,
        /// non_newtonian_channel only: run the case with these overrides (repeatable, e.g.
        /// --set materials.fluid.yield_stress=0.3) instead of its four standard models, against
        /// the solution computed from them.
        #[arg(long = "set", value_name = "KEY=VALUE")]
        sets: Vec<String>,
    },
    /// Run a grid of variants of a case (in parallel) and table their key measurements.
    Sweep {
        case: PathBuf,
        /// A case key and its values, e.g. --vary materials.landslide.rheology=bingham,power_law
        /// (repeatable: the grid is every combination).
        #[arg(long = "vary", value_name = "KEY=V1,V2,...")]
        vary: Vec<isph::sweep::Axis>,
        /// Settings shared by every point.
        #[arg(long = "set", value_name = "KEY=VALUE")]
        sets: Vec<String>,
        /// Output folder (default: runs/sweep_<case name>).
        #[arg(long)]
        out: Option<PathBuf>,
        /// Runs at once (default: the core count).
        #[arg(long)]
        jobs: Option<usize>,
        /// Runs of each point, time.dt_max scaled by 1, 1.005, 0.995, 1.01, …, so that the
        /// rounding differs; their statistics go to sweep_stats.csv.
        #[arg(long, default_value_t = 1)]
        draws: usize,
        /// Run every point afresh; without it, a run whose folder holds a finished run of the
        /// same case is kept and an interrupted one continued from its checkpoint.
        #[arg(long)]
        rerun: bool,
    },
    /// Write DIR/report.md and figures from a landslide run's probes (isph run does this at the
    /// end of every run with an `impact` probe).
    Report { dir: PathBuf },
    /// Time the dam break at several resolutions and print a Markdown table.
    Bench {
        /// Particles across the water column (repeatable; 60, 176 and 556 give about 10⁴, 10⁵
        /// and 10⁶ particles).
        #[arg(long = "resolution", default_values_t = [40usize, 80])]
        resolutions: Vec<usize>,
        /// Simulated time per run in s.
        #[arg(long, default_value_t = 0.1)]
        time: f64,
        /// Stop each run after this many timed steps, if sooner.
        #[arg(long)]
        steps: Option<u64>,
        /// Steps each run takes before the timing starts (from rest the first steps are not
        /// typical: the PPE starts from zero and the flow accelerates fastest).
        #[arg(long, default_value_t = 0)]
        warmup: u64,
        /// A variant of the case as comma-separated `key=value` overrides (repeatable): each
        /// resolution runs every variant in turn, the first the baseline of the ratio column.
        #[arg(long = "variant")]
        variants: Vec<String>,
    },
}

fn main() {
    // Like other command-line tools, end quietly when the reader of stdout goes away
    // (`isph check ... | head`) instead of panicking on the failed write.
    // SAFETY: restoring the default disposition of SIGPIPE before any thread exists.
    unsafe {
        libc::signal(libc::SIGPIPE, libc::SIG_DFL);
    }
    if let Err(e) = real_main() {
        eprintln!("error: {e:#}");
        std::process::exit(1);
    }
}

fn real_main() -> Result<()> {
    match Cli::parse().command {
        Command::Run {
            case,
            out,
            sets,
            force,
            quiet,
            restart,
        } => {
            let c = case::load(&case, &sets)?;
            let (state, report) = case::build(&c)
                .map_err(anyhow::Error::msg)
                .with_context(|| format!("building {}", case.display()))?;
            let out = match (&restart, out) {
                (None, out) => out.unwrap_or_else(|| PathBuf::from("runs").join(&c.name)),
                (Some(checkpoint), out) => {
                    let folder = checkpoint
                        .parent()
                        .map(|p| {
                            if p.as_os_str().is_empty() {
                                Path::new(".")
                            } else {
                                p
                            }
                        })
                        .unwrap_or(Path::new("."))
                        .to_path_buf();
                    if let Some(o) = out
                        && o.canonicalize().ok() != folder.canonicalize().ok()
                    {
                        bail!(
                            "--restart continues in the folder of its checkpoint ({}); --out {} is another",
                            folder.display(),
                            o.display()
                        );
                    }
                    folder
                }
            };
            eprintln!(
                "isph: {} — {} fluid, {} wall, {} dummy particles; t_end = {} s; output in {}",
                c.name,
                report.fluid,
                report.wall,
                report.dummy,
                c.time.end,
                out.display()
            );
            let opts = RunOptions {
                out: out.clone(),
                force,
                progress: !quiet && std::io::stderr().is_terminal(),
                restart,
            };
            let result = run(&c, state, report, &opts);
            // A failed run still gets its report, from the probes it did write.
            if c.probe.iter().any(|p| p.name() == "impact") {
                match isph::report::write(&out) {
                    Ok(_) => eprintln!("report: {}", out.join("report.md").display()),
                    Err(e) => eprintln!("warning: no report: {e:#}"),
                }
            }
            let s = result?;
            if s.runaway_resets > 0 {
                eprintln!(
                    "note: {} velocities of runaway particles were reset (solver.runaway_speed; summary.json: runaway_resets)",
                    s.runaway_resets
                );
            }
            if s.escaped_particles > 0 {
                eprintln!(
                    "note: {} fluid particles left the domain and were removed (summary.json: escaped_particles)",
                    s.escaped_particles
                );
            }
            println!(
                "done: {} steps to t = {:.4} s in {:.1} s ({:.2e} particle-steps/s), PPE {:.1} iterations/step (max {}), Δt {:.2e}–{:.2e} s, output {}",
                s.steps,
                s.simulated_time_s,
                s.wall_time_s,
                s.particle_steps_per_s,
                s.ppe_iterations_mean,
                s.ppe_iterations_max,
                s.time_step.min_s,
                s.time_step.max_s,
                out.display()
            );
        }
        Command::Check { case, sets } => {
            let c = case::load(&case, &sets)?;
            let (state, report) = case::build(&c).map_err(anyhow::Error::msg)?;
            let estimate = isph::run::estimate(&c, &state);
            println!("case {} ({}): valid", c.name, case.display());
            println!(
                "  particles: {} fluid, {} wall, {} dummy ({} in all)",
                report.fluid,
                report.wall,
                report.dummy,
                state.particles.len()
            );
            if report.fluid_removed_near_walls > 0 || report.fluid_overlaps > 0 {
                println!(
                    "  fluid lattice points dropped: {} within dx/2 of or behind a wall, {} claimed by two blocks",
                    report.fluid_removed_near_walls, report.fluid_overlaps
                );
            }
            println!(
                "  dx = {} m, h = {:.6} m, domain {:?} – {:?}, periodic {:?}",
                c.particles.dx,
                state.h(),
                state.domain.min.0,
                state.domain.max.0,
                state.domain.periodic
            );
            println!(
                "  initial time step {:.3e} s (limited by {})",
                estimate.initial_dt,
                estimate.initial_limit.name()
            );
            println!(
                "  estimated work: about {:.0} steps (velocity scale {:.3} m/s), {:.2e} particle-steps",
                estimate.steps, estimate.velocity_scale, estimate.particle_steps
            );
        }
        Command::Validate {
            name,
            out,
            fast,
            sets,
        } => {
            let out = out.unwrap_or_else(|| {
                let root = if fast || !sets.is_empty() {
                    "runs/validate"
                } else {
                    "validation/results"
                };
                PathBuf::from(root).join(&name)
            });
            let names: Vec<&str> = if name == "all" {
                isph::validate::NAMES.to_vec()
            } else {
                vec![name.as_str()]
            };
            let mut failed = Vec::new();
            for n in names {
                let dir = if name == "all" {
                    out.join(n)
                } else {
                    out.clone()
                };
                let report = isph::validate::run(n, &dir, fast, &sets)?;
                println!("{}", report.render());
                if !report.passed() {
                    failed.push(n.to_string());
                }
            }
            if !failed.is_empty() {
                bail!("validation failed: {}", failed.join(", "));
            }
        }
        Command::Sweep {
            case,
            vary,
            sets,
            out,
            jobs,
            draws,
            rerun,
        } => {
            let c = case::load(&case, &sets)?;
            let out =
                out.unwrap_or_else(|| PathBuf::from("runs").join(format!("sweep_{}", c.name)));
            let jobs =
                jobs.unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()));
            let table = isph::sweep::sweep(&case, &vary, &sets, &out, jobs, draws, rerun)?;
            println!("{}", table.display());
        }
        Command::Report { dir } => match isph::report::write(&dir)? {
            Some(_) => println!("{}", dir.join("report.md").display()),
            None => bail!(
                "{} has no probes/impact.csv: only landslide runs get a report",
                dir.display()
            ),
        },
        Command::Bench {
            resolutions,
            time,
            steps,
            warmup,
            variants,
        } => {
            let length = isph::bench::Length {
                time,
                max_steps: steps,
                warmup_steps: warmup,
            };
            println!(
                "{}",
                isph::bench::dam_break_table(&resolutions, length, &variants)?
            );
        }
    }
    Ok(())
}
