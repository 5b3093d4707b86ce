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
        // a/20: at a/10 (four kernel supports across the column) the source closed only 45 % of
        // the drift with the clipped pressure gradient (3.0 % to 1.6 %; 64 % with eq. 9's form).
        .args([
            "--set",
            "particles.dx=0.0073",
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

/// Still water whose particles are displaced by up to 0.15 dx in a fixed pattern, so the
/// density-invariant source has a volume-fraction error to close; returns the fastest fluid
/// speed after one step of at most `max_dt` (that of the step's blow-up report if it fails).
fn fastest_after_one_step(relaxation_time: f64, max_dt: f64) -> f64 {
    let text = r#"
name = "jittered_pool"
[particles]
dx = 0.02
[time]
end = 1.0
[solver]
density_relaxation = 0.05
[materials.water]
density = 1000.0
viscosity = 1.0e-3
[[fluid]]
material = "water"
shape = "rectangle"
min = [0.0, 0.0]
max = [0.4, 0.2]
[[wall]]
name = "tank"
points = [[0.0, 0.4], [0.0, 0.0], [0.4, 0.0], [0.4, 0.4]]
fluid_side = "left"
"#;
    let overrides = [format!("solver.density_relaxation_time={relaxation_time}")];
    let c = isph::case::parse(text, "jittered_pool", &overrides).unwrap();
    let mut sim = isph::simulation::Simulation::from_case(&c).unwrap();
    let p = &mut sim.state.particles;
    for i in 0..p.len() {
        if p.kind[i] == isph::particles::Kind::Fluid {
            let phase = i as f64 * 2.399;
            p.position[i][0] += 0.003 * phase.sin();
            p.position[i][1] += 0.003 * phase.cos();
        }
    }
    match sim.step(max_dt) {
        Ok(_) => {}
        Err(isph::step::StepError::EnergyJump { speed, .. }) => return speed,
        Err(e) => panic!("{e}"),
    }
    let p = &sim.state.particles;
    (0..p.len())
        .filter(|&i| p.kind[i] == isph::particles::Kind::Fluid)
        .map(|i| p.velocity[i].norm())
        .fold(0.0, f64::max)
}

#[test]
fn a_short_step_does_not_throw_the_fluid_once_the_relaxation_time_is_set() {
    let tau = 1e-3;
    let at_tau = fastest_after_one_step(tau, tau);
    for dt in [1e-5, 1e-7] {
        // With the floor, a step shorter than τ imposes the velocity a step of τ does.
        let bounded = fastest_after_one_step(tau, dt);
        assert!(
            bounded < 1.5 * at_tau && bounded > at_tau / 1.5,
            "with τ = {tau} s: {bounded} m/s after a {dt} s step, {at_tau} m/s after a step of τ"
        );
        // Per step, the source closes the same share of the error in Δt whatever Δt is: the
        // velocity it imposes grows like 1/Δt.
        let per_step = fastest_after_one_step(0.0, dt);
        assert!(
            per_step > 0.3 * at_tau * tau / dt,
            "per step: {per_step} m/s after a {dt} s step, {at_tau} m/s after a step of {tau} s"
        );
    }
}
