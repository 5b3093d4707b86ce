//! The same answer on any number of threads, for the parts of the step that run side by side:
//! the velocity components of the implicit viscous solve, and the k and ε solves beside the
//! viscous step and the PPE. The coarse Lituya experiment has both (k-ε water, an implicit
//! viscous step, the multigrid PPE); its first 15 steps must be bitwise the same on one, two and
//! three threads. Its neighbour lists at rⁿ⁺¹ come from the kept scan at r*.

use std::path::{Path, PathBuf};
use std::process::Command;

fn run(threads: usize) -> PathBuf {
    let out = std::env::temp_dir().join(format!(
        "isph-thread-count-{threads}-{}",
        std::process::id()
    ));
    let _ = std::fs::remove_dir_all(&out);
    let status = Command::new(env!("CARGO_BIN_EXE_isph"))
        .args(["run", "cases/lituya_bay.toml", "--quiet", "--out"])
        .arg(&out)
        .args([
            "--set",
            "particles.dx=0.0177777778",
            "--set",
            "time.end=0.03",
            "--set",
            "output.interval=0.01",
        ])
        .env("RAYON_NUM_THREADS", threads.to_string())
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .unwrap();
    assert!(
        status.status.success(),
        "{}",
        String::from_utf8_lossy(&status.stderr)
    );
    out
}

/// steps.csv, the probes and the frames: everything the step computes, not the wall times.
fn results(out: &Path) -> Vec<(PathBuf, Vec<u8>)> {
    let mut files = vec![out.join("steps.csv")];
    for folder in ["probes", "particles"] {
        let mut names: Vec<PathBuf> = std::fs::read_dir(out.join(folder))
            .unwrap()
            .map(|e| e.unwrap().path())
            .collect();
        names.sort();
        files.extend(names);
    }
    files
        .into_iter()
        .map(|f| {
            let bytes = std::fs::read(&f).unwrap();
            (f.strip_prefix(out).unwrap().to_path_buf(), bytes)
        })
        .collect()
}

#[test]
fn the_turbulent_implicit_case_is_the_same_on_one_two_and_three_threads() {
    let runs: Vec<PathBuf> = [1, 2, 3].into_iter().map(run).collect();
    let reference = results(&runs[0]);
    let steps = String::from_utf8_lossy(&reference[0].1).lines().count() - 1;
    assert_eq!(steps, 15, "the case should take 15 steps of 2 ms");
    // The k-ε and viscous solves did work in these steps.
    let csv = String::from_utf8_lossy(&reference[0].1).into_owned();
    let header: Vec<&str> = csv.lines().next().unwrap().split(',').collect();
    let column = |name: &str| header.iter().position(|h| *h == name).unwrap();
    let (viscous, turbulence) = (
        column("viscous_iterations"),
        column("turbulence_iterations"),
    );
    let worked = |c: usize| {
        csv.lines()
            .skip(1)
            .any(|l| l.split(',').nth(c).unwrap().parse::<f64>().unwrap() > 0.0)
    };
    assert!(worked(viscous) && worked(turbulence));
    // The list at rⁿ⁺¹ came from the kept scan at r* in most steps (a rescan only when a particle
    // moved half the skin between predictor and corrector).
    let summary: serde_json::Value =
        serde_json::from_slice(&std::fs::read(runs[0].join("summary.json")).unwrap()).unwrap();
    let rescans = summary["neighbour_rescans"].as_u64().unwrap();
    assert!(rescans < 3, "{rescans} of 15 steps rescanned the cells");
    for other in &runs[1..] {
        let got = results(other);
        assert_eq!(got.len(), reference.len());
        for ((name, a), (other_name, b)) in reference.iter().zip(&got) {
            assert_eq!(name, other_name);
            assert!(a == b, "{} differs from the one-thread run", name.display());
        }
    }
    for dir in runs {
        let _ = std::fs::remove_dir_all(dir);
    }
}
