//! The command line as a user meets it: checking and running cases, outputs, and clear errors.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn isph(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_isph"))
        .args(args)
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .expect("isph runs")
}

fn temp(name: &str) -> PathBuf {
    let p = std::env::temp_dir().join(format!("isph-cli-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&p);
    p
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// `isph run CASE --out OUT --set S ...`.
fn run_case(case: &str, out: &Path, sets: &[&str]) -> Output {
    let mut args = vec!["run", case, "--out", out.to_str().unwrap()];
    for s in sets {
        args.extend(["--set", s]);
    }
    isph(&args)
}

/// A run's `summary.json`, parsed.
fn summary_of(out: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap()
}

#[test]
fn every_case_file_checks() {
    for entry in std::fs::read_dir(Path::new(env!("CARGO_MANIFEST_DIR")).join("cases")).unwrap() {
        let path = entry.unwrap().path();
        let o = isph(&["check", path.to_str().unwrap()]);
        assert!(o.status.success(), "{}: {}", path.display(), stderr(&o));
        let text = String::from_utf8_lossy(&o.stdout);
        assert!(
            text.contains("particles:") && text.contains("initial time step"),
            "{text}"
        );
    }
}

#[test]
fn a_run_writes_frames_probes_and_a_summary() {
    let out = temp("run");
    let o = run_case(
        "cases/dam_break.toml",
        &out,
        &[
            "time.end=0.02",
            "output.interval=0.01",
            "particles.dx=0.0146",
        ],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let pvd = std::fs::read_to_string(out.join("particles.pvd")).unwrap();
    assert_eq!(pvd.matches("<DataSet").count(), 3, "{pvd}");
    let frames: Vec<_> = std::fs::read_dir(out.join("particles")).unwrap().collect();
    assert_eq!(frames.len(), 3);
    let front = std::fs::read_to_string(out.join("probes/front.csv")).unwrap();
    assert!(front.starts_with("time_s,front_x_m\n"), "{front}");
    assert!(front.lines().count() > 3);
    let pressure = std::fs::read_to_string(out.join("probes/wall_pressure_z003.csv")).unwrap();
    assert!(pressure.starts_with("time_s,pressure_pa\n"));
    let steps = std::fs::read_to_string(out.join("steps.csv")).unwrap();
    assert!(steps.starts_with(
        "time_s,dt_s,dt_limit,ppe_iterations,ppe_residual,max_shift_dx,\
         strain_before,strain_after,min_spacing_dx,max_speed_m_s,\
         viscous_iterations,viscous_rows,turbulence_iterations,\
         energy_J,energy_viscous_J,energy_projection_J,energy_walls_J,\
         energy_shift_position_J,energy_shift_velocity_J,energy_other_J\n"
    ));
    let summary = summary_of(&out);
    assert_eq!(summary["finished"], true);
    assert!(summary["steps"].as_u64().unwrap() > 0);
    assert!(summary["ppe_iterations_mean"].as_f64().unwrap() > 0.0);
    assert!(summary["time_step"]["limited_by"].is_object());
    // The stage split accounts for the step time (the rest is bookkeeping between stages).
    let stages = &summary["stage_seconds"];
    let stage = |k: &str| stages[k].as_f64().unwrap();
    let parts: f64 = [
        "neighbours",
        "kernel_sums",
        "turbulence",
        "viscous",
        "pressure",
        "shifting",
    ]
    .iter()
    .map(|k| stage(k))
    .sum();
    assert!(
        parts > 0.5 * stage("total") && parts <= stage("total") && stage("ppe_solve") > 0.0,
        "{stages}"
    );
    let health = &summary["health"];
    let spacing = health["min_spacing_dx"].as_f64().unwrap();
    assert!(spacing > 0.5 && spacing <= 1.0, "{health}");
    assert!(health["max_speed_m_s"].as_f64().unwrap() > 0.0, "{health}");
    assert!(
        health["strain_after_max"].as_f64().unwrap() > 0.0,
        "{health}"
    );
    // An existing output folder is not overwritten without --force.
    let again = isph(&[
        "run",
        "cases/dam_break.toml",
        "--out",
        out.to_str().unwrap(),
        "--set",
        "time.end=0.01",
    ]);
    assert!(!again.status.success());
    assert!(stderr(&again).contains("--force"), "{}", stderr(&again));
}

#[test]
fn a_velocity_profile_is_written_at_its_times() {
    let out = temp("profile");
    let o = isph(&[
        "run",
        "cases/couette.toml",
        "--out",
        out.to_str().unwrap(),
        "--set",
        "time.end=0.05",
        "--set",
        "particles.dx=1e-4",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let csv = std::fs::read_to_string(out.join("probes/profile.csv")).unwrap();
    assert!(csv.starts_with("time_s,distance_m,x_m,y_m,u_x_m_s,u_y_m_s\n"));
    // Times 0.0225 and 0.045 are reached, 21 points each.
    assert_eq!(csv.lines().count(), 1 + 2 * 21, "{csv}");
}

fn check_error(args: &[&str], expected: &[&str]) {
    let o = isph(args);
    assert!(!o.status.success(), "{args:?} should fail");
    let e = stderr(&o);
    for part in expected {
        assert!(e.contains(part), "{args:?}: '{part}' missing from: {e}");
    }
}

#[test]
fn bad_input_gets_a_message_naming_the_problem() {
    let dir = temp("bad");
    std::fs::create_dir_all(&dir).unwrap();
    let base = std::fs::read_to_string(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("cases/hydrostatic.toml"),
    )
    .unwrap();
    let write = |name: &str, text: &str| {
        let p = dir.join(name);
        std::fs::write(&p, text).unwrap();
        p.to_str().unwrap().to_string()
    };
    let unknown = write(
        "unknown.toml",
        &base.replace("[time]\n", "[time]\nstop = 1.0\n"),
    );
    check_error(&["check", &unknown], &["stop", "time"]);
    let syntax = write("syntax.toml", &base.replace("end = 3.0", "end = = 3.0"));
    check_error(&["check", &syntax], &["line"]);
    let wrong_type = write("type.toml", &base.replace("end = 3.0", "end = \"soon\""));
    check_error(&["check", &wrong_type], &["time.end"]);
    check_error(
        &[
            "check",
            "cases/hydrostatic.toml",
            "--set",
            "particles.dx=-0.01",
        ],
        &["particles.dx", "-0.01", "positive"],
    );
    check_error(
        &[
            "check",
            "cases/hydrostatic.toml",
            "--set",
            "materials.water.density=0",
        ],
        &["materials.water.density"],
    );
    check_error(
        &[
            "check",
            "cases/hydrostatic.toml",
            "--set",
            "wall.0.layers=0",
        ],
        &["wall.0.layers"],
    );
    check_error(
        &["check", "cases/hydrostatic.toml", "--set", "time.dt_min=1"],
        &["time.dt_min", "dt_max"],
    );
    check_error(
        &[
            "check",
            "cases/hydrostatic.toml",
            "--set",
            "probe.0.point=[9.0, 0.0]",
        ],
        &["probe.0", "outside the domain"],
    );
    check_error(
        &["check", "cases/hydrostatic.toml", "--set", "solver.bogus=1"],
        &["bogus"],
    );
    check_error(
        &[
            "check",
            "cases/hydrostatic.toml",
            "--set",
            "fluid.0.material=oil",
        ],
        &["oil", "no such material"],
    );
    check_error(
        &["check", "cases/hydrostatic.toml", "--set", "novalue"],
        &["key=value"],
    );
    check_error(
        &[
            "check",
            "cases/hydrostatic.toml",
            "--set",
            "solver.multigrid_reuse=0",
        ],
        &["solver.multigrid_reuse", "at least 1"],
    );
    check_error(
        &[
            "check",
            "cases/hydrostatic.toml",
            "--set",
            "time.droplet_cfl=2",
        ],
        &["time.droplet_cfl", "between"],
    );
    check_error(&["check", "cases/missing.toml"], &["cannot read"]);
}

#[test]
fn rheology_and_viscous_settings_that_cannot_work_are_refused_by_key() {
    let case = "cases/non_newtonian_channel.toml";
    let o = isph(&["check", case, "--set", "viscous.operator=stress_divergence"]);
    assert!(!o.status.success());
    assert!(stderr(&o).contains("viscous.operator"), "{}", stderr(&o));
    let o = isph(&[
        "check",
        case,
        "--set",
        "materials.fluid.rheology=power_law",
        "--set",
        "materials.fluid.exponent=0.5",
    ]);
    assert!(!o.status.success());
    assert!(
        stderr(&o).contains("materials.fluid: the viscosity is unbounded"),
        "{}",
        stderr(&o)
    );
    let o = isph(&[
        "check",
        case,
        "--set",
        "materials.fluid.rheology=herschel_bulkley",
    ]);
    assert!(!o.status.success());
    assert!(
        stderr(&o).contains("materials.fluid.exponent: required"),
        "{}",
        stderr(&o)
    );
    // Explicit rows above a viscous number of 1 would not be stable; and only the implicit
    // scheme has rows to choose; the interface relaxation needs the sharp interface and a
    // time ≥ 0.
    for sets in [
        ["viscous.implicit_above=1.5", "viscous.scheme=implicit"],
        ["viscous.implicit_above=0.4", "viscous.scheme=explicit"],
        [
            "solver.interface_relaxation_time=2",
            "solver.interface_density=smoothed",
        ],
        [
            "solver.interface_relaxation_time=-1",
            "solver.interface_density=sharp",
        ],
    ] {
        let o = isph(&["check", case, "--set", sets[0], "--set", sets[1]]);
        assert!(!o.status.success());
        let key = sets[0].split('=').next().unwrap();
        assert!(stderr(&o).contains(key), "{}", stderr(&o));
    }
}

#[test]
fn the_channel_validation_runs_other_parameters_and_the_others_refuse_overrides() {
    let out = temp("channel-yield");
    let o = isph(&[
        "validate",
        "non_newtonian_channel",
        "--fast",
        "--set",
        "materials.fluid.yield_stress=0.1",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let report = std::fs::read_to_string(out.join("report.md")).unwrap();
    // One model, the case with the override, against the plug its own yield stress makes.
    assert!(
        report.contains("the case with materials.fluid.yield_stress=0.1"),
        "{report}"
    );
    assert!(report.contains("against 2.0 mm"), "{report}");
    let _ = std::fs::remove_dir_all(&out);
    let o = isph(&["validate", "hydrostatic", "--set", "time.end=1"]);
    assert!(!o.status.success());
    assert!(stderr(&o).contains("--set"), "{}", stderr(&o));
}

#[test]
fn a_fast_validation_leaves_the_recorded_results_alone() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let recorded = root.join("validation/results/operators/report.md");
    let before = std::fs::read_to_string(&recorded).unwrap();
    let fast = root.join("runs/validate/operators/report.md");
    let _ = std::fs::remove_file(&fast);
    let o = isph(&["validate", "operators", "--fast"]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(fast.exists(), "the fast report goes to runs/validate/");
    assert_eq!(std::fs::read_to_string(&recorded).unwrap(), before);
}

#[test]
fn report_and_sweep_refuse_what_they_cannot_do() {
    // A run folder without a landslide impact probe has no report.
    let out = temp("no-impact");
    let o = isph(&[
        "run",
        "cases/hydrostatic.toml",
        "--out",
        out.to_str().unwrap(),
        "--set",
        "time.end=0.01",
        "--quiet",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let o = isph(&["report", out.to_str().unwrap()]);
    assert!(!o.status.success());
    assert!(stderr(&o).contains("impact"), "{}", stderr(&o));
    // A sweep needs an axis, and every grid point must be a valid case before anything runs.
    let o = isph(&[
        "sweep",
        "cases/hydrostatic.toml",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(
        !o.status.success() && stderr(&o).contains("--vary"),
        "{}",
        stderr(&o)
    );
    let o = isph(&[
        "sweep",
        "cases/hydrostatic.toml",
        "--vary",
        "particles.dx=0.02,-1",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(
        !o.status.success() && stderr(&o).contains("particles.dx"),
        "{}",
        stderr(&o)
    );
    let _ = std::fs::remove_dir_all(&out);
}

#[test]
fn sweep_draws_scale_the_cap_and_summarise_each_point() {
    let out = temp("draws");
    // Three draws of a short still-water run; returns what the sweep printed.
    let sweep = |extra: &[&str]| {
        let mut args = vec![
            "sweep",
            "cases/hydrostatic.toml",
            "--draws",
            "3",
            "--set",
            "time.end=0.004",
            "--set",
            "time.dt_max=0.0005",
            "--out",
            out.to_str().unwrap(),
        ];
        args.extend_from_slice(extra);
        let o = isph(&args);
        assert!(o.status.success(), "{}", stderr(&o));
        stderr(&o)
    };
    sweep(&["--jobs", "2"]);
    for (d, dt_max) in [(0, 0.0005), (1, 0.0005025), (2, 0.0004975)] {
        let case: serde_json::Value = serde_json::from_str(
            &std::fs::read_to_string(out.join(format!("draw_{d}/case.json"))).unwrap(),
        )
        .unwrap();
        assert_eq!(case["time"]["dt_max"].as_f64(), Some(dt_max), "draw {d}");
    }
    let table = std::fs::read_to_string(out.join("sweep.csv")).unwrap();
    let draws: Vec<&str> = table
        .lines()
        .skip(1)
        .map(|l| l.split(',').nth(1).unwrap())
        .collect();
    assert_eq!(draws, ["0", "1", "2"]);
    let stats = std::fs::read_to_string(out.join("sweep_stats.csv")).unwrap();
    let lines: Vec<&str> = stats.lines().collect();
    assert_eq!(lines.len(), 2, "{stats}");
    assert!(lines[0].starts_with("point,finished_draws,impact_mean_speed_m_s_mean,"));
    assert!(lines[1].starts_with("0,3,"), "{stats}");
    // Run again in the same folder, the finished runs are kept and an interrupted one goes on
    // from its checkpoint; with --rerun every run starts afresh.
    let summary = out.join("draw_1/summary.json");
    let mut s: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&summary).unwrap()).unwrap();
    s["finished"] = serde_json::Value::Bool(false);
    s["error"] = serde_json::Value::String("interrupted by a signal".into());
    std::fs::write(&summary, serde_json::to_string_pretty(&s).unwrap()).unwrap();
    let log = sweep(&[]);
    assert_eq!(log.matches("(kept from before)").count(), 2, "{log}");
    assert_eq!(
        log.matches("(continued from its checkpoint)").count(),
        1,
        "{log}"
    );
    assert_eq!(summary_of(&out.join("draw_1"))["finished"], true);
    let log = sweep(&["--rerun"]);
    assert!(!log.contains("kept") && !log.contains("continued"), "{log}");
    // The draws are the cap's own axis: it cannot also be varied.
    let o = isph(&[
        "sweep",
        "cases/hydrostatic.toml",
        "--vary",
        "time.dt_max=0.001,0.002",
        "--draws",
        "2",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(
        !o.status.success() && stderr(&o).contains("--draws"),
        "{}",
        stderr(&o)
    );
    let _ = std::fs::remove_dir_all(&out);
}

#[test]
fn ctrl_c_ends_the_run_cleanly_with_a_frame_and_a_summary() {
    let out = temp("interrupt");
    let child = Command::new(env!("CARGO_BIN_EXE_isph"))
        .args([
            "run",
            "cases/dam_break.toml",
            "--out",
            out.to_str().unwrap(),
            "--set",
            "time.end=100",
            "--quiet",
        ])
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    // Wait until it is stepping (a step row is written), then interrupt it as Ctrl-C would.
    let steps = out.join("steps.csv");
    let started = std::time::Instant::now();
    while std::fs::read_to_string(&steps).map_or(0, |t| t.lines().count()) < 3 {
        assert!(started.elapsed().as_secs() < 60, "the run never started");
        std::thread::sleep(std::time::Duration::from_millis(50));
    }
    // SAFETY: sending a signal to our own child process.
    unsafe {
        libc::kill(child.id() as libc::pid_t, libc::SIGINT);
    }
    let o = child.wait_with_output().unwrap();
    assert!(!o.status.success());
    assert!(stderr(&o).contains("interrupted"), "{}", stderr(&o));
    let summary = std::fs::read_to_string(out.join("summary.json")).unwrap();
    assert!(summary.contains("\"finished\": false") && summary.contains("interrupted by a signal"));
    // The moment of the interruption is a frame in the collection.
    let pvd = std::fs::read_to_string(out.join("particles.pvd")).unwrap();
    assert!(pvd.matches("<DataSet").count() >= 2, "{pvd}");
    let _ = std::fs::remove_dir_all(&out);
}

#[test]
fn a_collapsing_time_step_stops_the_run_with_a_failed_frame() {
    let out = temp("collapse");
    let o = isph(&[
        "run",
        "cases/dam_break.toml",
        "--out",
        out.to_str().unwrap(),
        "--quiet",
        "--set",
        "particles.dx=0.0146",
        "--set",
        "time.dt_min=0.009",
    ]);
    assert!(!o.status.success());
    let e = stderr(&o);
    assert!(
        e.contains("fell below the floor") && e.contains("Cfl"),
        "{e}"
    );
    let summary = std::fs::read_to_string(out.join("summary.json")).unwrap();
    assert!(summary.contains("\"finished\": false") && summary.contains("fell below"));
    let failed = std::fs::read_dir(out.join("particles")).unwrap().any(|e| {
        e.unwrap()
            .file_name()
            .to_string_lossy()
            .starts_with("failed_")
    });
    assert!(failed, "no frame of the failing state");
    let _ = std::fs::remove_dir_all(&out);
}

#[test]
fn a_closed_pipe_ends_the_output_quietly() {
    use std::io::Read;
    let mut child = Command::new(env!("CARGO_BIN_EXE_isph"))
        .args(["check", "cases/lituya_bay.toml"])
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    // Read nothing and close the pipe at once, as `| head -0` would.
    drop(child.stdout.take());
    let mut err = String::new();
    child
        .stderr
        .take()
        .unwrap()
        .read_to_string(&mut err)
        .unwrap();
    child.wait().unwrap();
    assert!(!err.contains("panicked"), "{err}");
}

#[test]
fn bench_times_variants_side_by_side_and_rejects_a_bad_one() {
    let o = isph(&[
        "bench",
        "--resolution",
        "10",
        "--time",
        "0.05",
        "--steps",
        "3",
        "--variant",
        "solver.preconditioner=jacobi",
        "--variant",
        "solver.preconditioner=amg",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let text = String::from_utf8_lossy(&o.stdout);
    let rows: Vec<&str> = text
        .lines()
        .filter(|l| l.starts_with("| solver."))
        .collect();
    assert_eq!(rows.len(), 2, "{text}");
    // The baseline's ratio is 1; every run stopped after 3 steps; the multigrid needs fewer
    // PPE iterations than Jacobi.
    let cells =
        |row: &str| -> Vec<String> { row.split('|').map(|c| c.trim().to_string()).collect() };
    let (jacobi, amg) = (cells(rows[0]), cells(rows[1]));
    assert_eq!(jacobi[6], "1.00");
    assert_eq!(jacobi[4], "3");
    assert_eq!(amg[4], "3");
    let iterations = |c: &[String]| c[8].parse::<f64>().unwrap();
    assert!(iterations(&amg) < iterations(&jacobi), "{text}");
    // Memory (Linux): the peak the run added is at least what it holds at its end.
    let (resident, peak) = (&jacobi[17], &jacobi[18]);
    if let (Ok(resident), Ok(peak)) = (resident.parse::<f64>(), peak.parse::<f64>()) {
        assert!(peak >= resident && peak > 0.0, "{text}");
    }

    let o = isph(&[
        "bench",
        "--resolution",
        "10",
        "--variant",
        "solver.preconditioner=ilu",
    ]);
    assert!(!o.status.success());
    assert!(stderr(&o).contains("preconditioner"), "{}", stderr(&o));
}

/// `--warmup` steps run before the timing starts and are not counted: the first steps from
/// rest (the PPE from zero) are not typical of a run.
#[test]
fn bench_times_the_steps_after_its_warmup() {
    let o = isph(&[
        "bench",
        "--resolution",
        "10",
        "--time",
        "1",
        "--steps",
        "3",
        "--warmup",
        "2",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(text.contains("or 3 steps, timed after 2 steps"), "{text}");
    let row = text
        .lines()
        .find(|l| l.starts_with("| case as is"))
        .expect("a row");
    let cells: Vec<&str> = row.split('|').map(str::trim).collect();
    assert_eq!(cells[4], "3", "{text}");
}

/// Water at rest keeps its lattice and the projection leaves it no volume strain: the health
/// numbers of the summary read near 1 dx and near 0 when nothing is wrong.
#[test]
fn water_at_rest_reports_an_ordered_lattice_and_no_strain() {
    let out = temp("health");
    let o = run_case(
        "cases/hydrostatic.toml",
        &out,
        &["time.end=0.3", "particles.dx=0.05", "output.interval=0.3"],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let summary = summary_of(&out);
    let health = &summary["health"];
    assert!(
        health["min_spacing_dx"].as_f64().unwrap() > 0.85,
        "{health}"
    );
    assert!(
        health["strain_after_max"].as_f64().unwrap() < 1e-6,
        "{health}"
    );
    assert!(health["max_speed_m_s"].as_f64().unwrap() < 1e-3, "{health}");
}

#[test]
fn a_run_lands_on_its_end_time_without_a_sliver_of_a_step() {
    // Still water steps at the 0.01 s cap; 10⁻⁷ s past the tenth step, the last two steps share
    // the remaining 0.0100001 s instead of ending on a step of 10⁻⁷ s.
    let out = temp("landing");
    let o = run_case(
        "cases/hydrostatic.toml",
        &out,
        &[
            "time.end=0.1000001",
            "particles.dx=0.05",
            "output.interval=0.1",
        ],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let summary = summary_of(&out);
    let steps = &summary["time_step"];
    assert_eq!(summary["steps"], 11, "{summary}");
    assert!(steps["min_s"].as_f64().unwrap() > 0.005, "{steps}");
    assert!((summary["simulated_time_s"].as_f64().unwrap() - 0.1000001).abs() < 1e-12);
}

#[test]
fn validate_help_names_every_validation() {
    let o = isph(&["validate", "--help"]);
    let help = String::from_utf8_lossy(&o.stdout);
    for name in isph::validate::NAMES {
        assert!(help.contains(name), "{name} missing from:\n{help}");
    }
}
