//! The optional density-invariant PPE source (`solver.density_relaxation`, off by default as in
//! the paper) reduces the volume drift of the divergence-free projection in a dam break.

use std::process::Command;

fn volume_drift(relaxation: f64) -> f64 {
    let out = std::env::temp_dir().join(format!("isph-dfdi-{}-{relaxation}", std::process::id()));
    let status = Command::new(env!("CARGO_BIN_EXE_isph"))
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .args([
            "run",
            "cases/dam_break.toml",
            "--quiet",
            "--force",
            "--out",
            out.to_str().unwrap(),
        ])
        .args([
            "--set",
            "particles.dx=0.0146",
            "--set",
            "time.end=0.4",
            "--set",
            "output.frames=false",
        ])
        .args(["--set", &format!("solver.density_relaxation={relaxation}")])
        .status()
        .unwrap();
    assert!(status.success());
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    summary["volume_error"].as_f64().unwrap().abs()
}

#[test]
fn density_relaxation_halves_the_volume_drift_of_a_dam_break() {
    let (plain, relaxed) = (volume_drift(0.0), volume_drift(0.05));
    assert!(
        relaxed < 0.5 * plain,
        "drift {relaxed} with relaxation vs {plain} without"
    );
}
