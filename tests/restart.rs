//! Nothing lost, and the same answer: a run stopped (Ctrl-C, or SIGKILL at random moments) and
//! restarted from its checkpoint writes exactly the files of an uninterrupted run; a killed run
//! leaves readable frames, whole probe rows and a summary that says it did not finish; the same
//! case gives bitwise-identical results, also with another thread count; checkpoints of other
//! cases and damaged ones are refused.

use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};

const CASE: &str = "cases/dam_break.toml";
/// A coarse dam break to 0.3 s: a few hundred steps, frames every 0.05 s; with the PPE's
/// multigrid hierarchy kept for up to 5 steps, which a restart must reproduce too.
const SETS: [&str; 4] = [
    "particles.dx=0.0146",
    "time.end=0.3",
    "output.interval=0.05",
    "solver.multigrid_reuse=5",
];

fn temp(name: &str) -> PathBuf {
    let p = std::env::temp_dir().join(format!("isph-restart-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&p);
    p
}

fn command(out: &Path, extra: &[&str], threads: usize) -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_isph"));
    c.args(["run", CASE, "--quiet", "--out", out.to_str().unwrap()]);
    for s in SETS {
        c.args(["--set", s]);
    }
    c.args(extra)
        .env("RAYON_NUM_THREADS", threads.to_string())
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .stdout(Stdio::piped())
        .stderr(Stdio::piped());
    c
}

fn run(out: &Path, extra: &[&str], threads: usize) -> Output {
    command(out, extra, threads).output().unwrap()
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// Every output file that must match between two runs of the same case (not the summary, which
/// holds wall-clock times, nor the checkpoint itself).
fn results(out: &Path) -> Vec<(String, Vec<u8>)> {
    let mut files = Vec::new();
    for sub in ["", "particles", "probes"] {
        let dir = out.join(sub);
        for e in std::fs::read_dir(&dir).unwrap() {
            let path = e.unwrap().path();
            let name = path.file_name().unwrap().to_string_lossy().into_owned();
            let keep = path.is_file()
                && (name.ends_with(".csv") || name.ends_with(".vtu") || name.ends_with(".pvd"));
            if keep {
                files.push((format!("{sub}/{name}"), std::fs::read(&path).unwrap()));
            }
        }
    }
    files.sort();
    files
}

fn assert_same(a: &Path, b: &Path) {
    let (ra, rb) = (results(a), results(b));
    let names = |r: &[(String, Vec<u8>)]| r.iter().map(|f| f.0.clone()).collect::<Vec<_>>();
    assert_eq!(names(&ra), names(&rb));
    for ((name, x), (_, y)) in ra.iter().zip(&rb) {
        assert!(x == y, "{name} differs");
    }
    assert!(ra.len() > 8, "only {} files compared", ra.len());
}

fn wait_for_frames(out: &Path, count: usize, child: &mut std::process::Child) {
    let started = Instant::now();
    let pvd = out.join("particles.pvd");
    while std::fs::read_to_string(&pvd).map_or(0, |t| t.matches("<DataSet").count()) < count {
        assert!(child.try_wait().unwrap().is_none(), "the run ended first");
        assert!(started.elapsed().as_secs() < 120, "no frames");
        std::thread::sleep(Duration::from_millis(10));
    }
}

/// What a run killed at any moment must leave: a summary that says it did not finish, every
/// listed frame readable, probe files that end at a whole row.
fn check_killed_run_outputs(out: &Path) {
    let summary = std::fs::read_to_string(out.join("summary.json")).unwrap();
    let summary: serde_json::Value = serde_json::from_str(&summary).unwrap();
    assert_eq!(summary["finished"], false);
    for (_, file) in isph::output::read_pvd(&out.join("particles.pvd")).unwrap() {
        isph::output::vtu_read::read_snapshot(&out.join(&file)).expect("frame readable");
    }
    for dir in ["probes", ""] {
        for e in std::fs::read_dir(out.join(dir)).unwrap() {
            let path = e.unwrap().path();
            if path.extension().is_some_and(|x| x == "csv") {
                let text = std::fs::read_to_string(&path).unwrap();
                assert!(text.ends_with('\n'), "{} ends mid-row", path.display());
                let mut lines = text.lines();
                let columns = lines.next().unwrap().split(',').count();
                for line in lines {
                    assert_eq!(line.split(',').count(), columns, "{}", path.display());
                    line.split(',').for_each(|v| {
                        v.parse::<f64>().unwrap();
                    });
                }
            }
        }
    }
}

#[test]
fn interrupted_and_killed_runs_restart_to_the_uninterrupted_result() {
    let reference = temp("reference");
    let o = run(&reference, &[], 2);
    assert!(o.status.success(), "{}", stderr(&o));

    // Ctrl-C after two frames, then restart.
    let stopped = temp("sigint");
    let mut child = command(&stopped, &[], 2).spawn().unwrap();
    wait_for_frames(&stopped, 2, &mut child);
    // SAFETY: signalling our own child.
    unsafe { libc::kill(child.id() as libc::pid_t, libc::SIGINT) };
    let o = child.wait_with_output().unwrap();
    assert!(!o.status.success() && stderr(&o).contains("interrupted"));
    let checkpoint = stopped.join("checkpoint.bin");
    let o = run(&stopped, &["--restart", checkpoint.to_str().unwrap()], 2);
    assert!(o.status.success(), "{}", stderr(&o));
    assert_same(&reference, &stopped);
    let summary = std::fs::read_to_string(stopped.join("summary.json")).unwrap();
    assert!(summary.contains("\"finished\": true") && summary.contains("\"restarts\": 1"));

    // SIGKILL at spread-out moments (pseudo-random, fixed seed), then restart each time from
    // whatever checkpoint is there; the last restart finishes the run.
    let killed = temp("sigkill");
    let mut seed: u64 = 0x9e37_79b9_7f4a_7c15;
    let mut kills = 0;
    let mut restarts = 0;
    for round in 0..3 {
        let extra: Vec<String> = if round == 0 {
            vec![]
        } else {
            vec![
                "--restart".into(),
                killed.join("checkpoint.bin").display().to_string(),
            ]
        };
        let extra: Vec<&str> = extra.iter().map(|s| s.as_str()).collect();
        let mut child = command(&killed, &extra, 2).spawn().unwrap();
        wait_for_frames(&killed, 2 + round, &mut child);
        seed ^= seed << 13;
        seed ^= seed >> 7;
        seed ^= seed << 17;
        std::thread::sleep(Duration::from_millis(seed % 150));
        if child.try_wait().unwrap().is_none() {
            child.kill().unwrap(); // SIGKILL
            kills += 1;
        }
        child.wait().unwrap();
        check_killed_run_outputs(&killed);
        restarts += usize::from(round > 0);
    }
    let o = run(
        &killed,
        &["--restart", killed.join("checkpoint.bin").to_str().unwrap()],
        2,
    );
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(kills >= 2, "only {kills} kills landed");
    assert!(restarts == 2);
    assert_same(&reference, &killed);

    // The same case with one thread instead of two: every reduction sums in a fixed order, so
    // the files are identical too.
    let one_thread = temp("one-thread");
    let o = run(&one_thread, &[], 1);
    assert!(o.status.success(), "{}", stderr(&o));
    assert_same(&reference, &one_thread);

    for dir in [reference, stopped, killed, one_thread] {
        let _ = std::fs::remove_dir_all(dir);
    }
}

#[test]
fn checkpoints_of_other_cases_and_damaged_ones_are_refused() {
    let out = temp("refuse");
    let o = run(&out, &["--set", "time.end=0.02"], 2);
    assert!(o.status.success(), "{}", stderr(&o));
    let checkpoint = out.join("checkpoint.bin");
    let restart = ["--restart", checkpoint.to_str().unwrap()];

    // Another case: the same file with another spacing.
    let mut extra = restart.to_vec();
    extra.extend(["--set", "particles.dx=0.02"]);
    let o = run(&out, &extra, 2);
    assert!(!o.status.success());
    assert!(stderr(&o).contains("another case"), "{}", stderr(&o));
    assert_eq!(
        stderr(&o).matches("another case").count(),
        1,
        "said twice: {}",
        stderr(&o)
    );

    // A flipped byte, and a truncated file.
    let good = std::fs::read(&checkpoint).unwrap();
    let mut bad = good.clone();
    let middle = bad.len() / 2;
    bad[middle] ^= 1;
    std::fs::write(&checkpoint, &bad).unwrap();
    let o = run(&out, &restart, 2);
    assert!(stderr(&o).contains("damaged"), "{}", stderr(&o));
    std::fs::write(&checkpoint, &good[..good.len() - 100]).unwrap();
    let o = run(&out, &restart, 2);
    assert!(stderr(&o).contains("damaged"), "{}", stderr(&o));

    // A restart into another folder is refused, and a finished run can be extended.
    std::fs::write(&checkpoint, &good).unwrap();
    let o = Command::new(env!("CARGO_BIN_EXE_isph"))
        .args(["run", CASE, "--out", "/tmp"])
        .args(restart)
        .args(SETS.iter().flat_map(|s| ["--set", s]))
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .unwrap();
    assert!(
        stderr(&o).contains("folder of its checkpoint"),
        "{}",
        stderr(&o)
    );
    let mut extra = restart.to_vec();
    extra.extend(["--set", "time.end=0.04"]);
    let o = run(&out, &extra, 2);
    assert!(o.status.success(), "{}", stderr(&o));
    let summary = std::fs::read_to_string(out.join("summary.json")).unwrap();
    let summary: serde_json::Value = serde_json::from_str(&summary).unwrap();
    assert!((summary["simulated_time_s"].as_f64().unwrap() - 0.04).abs() < 1e-12);
    assert_eq!(summary["finished"], true);
    // Continued at its own end time (as `isph sweep` continues an interrupted run) it takes no
    // step and finishes again (its totals once panicked on the empty pair list).
    let o = run(&out, &extra, 2);
    assert!(o.status.success(), "{}", stderr(&o));
    let again = std::fs::read_to_string(out.join("summary.json")).unwrap();
    let again: serde_json::Value = serde_json::from_str(&again).unwrap();
    assert_eq!(again["finished"], true);
    assert_eq!(again["steps"], summary["steps"]);
    let _ = std::fs::remove_dir_all(&out);
}
