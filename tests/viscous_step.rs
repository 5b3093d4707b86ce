//! The implicit viscous step: a stiff bilinear Bingham channel (plateau α µ_B = 100 Pa·s) steps
//! at a Δt the viscosity does not limit, and reaches the same flow as the explicit step.

use isph::case;
use isph::physics::timestep::Limit;
use isph::simulation::Simulation;
use std::path::Path;

fn channel(scheme: &str) -> Simulation<2> {
    channel_with(&[format!("viscous.scheme={scheme}")])
}

fn channel_with(extra: &[String]) -> Simulation<2> {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("cases/non_newtonian_channel.toml");
    let mut sets = vec!["particles.dx=2e-3".to_string(), "time.dt_max=1".into()];
    sets.extend_from_slice(extra);
    let c = case::load(&path, &sets).expect("case loads");
    Simulation::from_case(&c).expect("case builds")
}

#[test]
fn stiff_bingham_steps_are_not_limited_by_viscosity_when_implicit() {
    let mut explicit = channel("explicit");
    let first = explicit.step(f64::INFINITY).expect("explicit step");
    assert_eq!(first.limit, Limit::Viscous);

    let mut implicit = channel("implicit");
    let mut limits = Vec::new();
    let mut dt_min = f64::INFINITY;
    for _ in 0..20 {
        let s = implicit.step(f64::INFINITY).expect("implicit step");
        assert!(s.viscous_iterations > 0, "the implicit solve ran");
        limits.push(s.limit);
        dt_min = dt_min.min(s.dt);
    }
    assert!(limits.iter().all(|&l| l != Limit::Viscous), "{limits:?}");
    assert!(
        dt_min > 1000.0 * first.dt,
        "implicit Δt {dt_min:.3e} s against explicit {:.3e} s",
        first.dt
    );
}

#[test]
fn a_multigrid_preconditioned_viscous_solve_gives_the_jacobi_flow_in_fewer_iterations() {
    let run = |preconditioner: &str| {
        let mut sim = channel_with(&[
            "viscous.scheme=implicit".into(),
            format!("viscous.preconditioner={preconditioner}"),
        ]);
        let mut iterations = 0;
        for _ in 0..10 {
            iterations += sim.step(f64::INFINITY).expect("step").viscous_iterations;
        }
        let p = &sim.state.particles;
        let u: Vec<f64> = (0..p.len())
            .filter(|&i| p.kind[i] == isph::particles::Kind::Fluid)
            .map(|i| p.velocity[i][0])
            .collect();
        (u, iterations)
    };
    let (jacobi, jacobi_iterations) = run("jacobi");
    let (amg, amg_iterations) = run("amg");
    let scale = jacobi.iter().fold(0.0f64, |m, u| m.max(u.abs()));
    let worst = jacobi
        .iter()
        .zip(&amg)
        .fold(0.0f64, |m, (a, b)| m.max((a - b).abs()));
    assert!(worst < 1e-3 * scale, "differ by {worst:.3e} of {scale:.3e}");
    assert!(
        2 * amg_iterations < jacobi_iterations,
        "multigrid {amg_iterations} against Jacobi {jacobi_iterations} iterations"
    );
}

#[test]
fn implicit_and_explicit_steps_give_the_same_start_up() {
    // Power law n = 1.5 is not stiff, so both schemes can run it to the same time.
    let sets = |scheme: &str| {
        vec![
            format!("viscous.scheme={scheme}"),
            "particles.dx=2e-3".into(),
            "materials.fluid.rheology=power_law".into(),
            "materials.fluid.exponent=1.5".into(),
        ]
    };
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("cases/non_newtonian_channel.toml");
    let centre = |scheme: &str| {
        let c = case::load(&path, &sets(scheme)).expect("case loads");
        let mut sim = Simulation::from_case(&c).expect("case builds");
        sim.advance_to(0.05).expect("runs");
        let p = &sim.state.particles;
        (0..p.len())
            .filter(|&i| p.kind[i] == isph::particles::Kind::Fluid)
            .map(|i| p.velocity[i][0])
            .fold(0.0, f64::max)
    };
    let (e, i) = (centre("explicit"), centre("implicit"));
    assert!(
        (e - i).abs() < 0.02 * e,
        "explicit {e:.4e}, implicit {i:.4e}"
    );
}

/// The standing Bingham block (400 fluid rows: a multigrid hierarchy with a coarse level) with
/// the viscous solve's hierarchy kept for up to five steps.
fn block_with(reuse: usize) -> Simulation<2> {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("cases/bingham_block.toml");
    let sets = [
        "viscous.preconditioner=amg".to_string(),
        format!("solver.multigrid_reuse={reuse}"),
    ];
    let c = case::load(&path, &sets).expect("case loads");
    Simulation::from_case(&c).expect("case builds")
}

#[test]
fn a_kept_viscous_hierarchy_gives_the_flow_of_a_new_one_and_restarts_exactly() {
    let velocities = |sim: &Simulation<2>| sim.state.particles.velocity.clone();
    let (mut kept, mut rebuilt) = (block_with(5), block_with(1));
    for _ in 0..7 {
        kept.step(f64::INFINITY).expect("step");
        rebuilt.step(f64::INFINITY).expect("step");
    }
    // A checkpoint here: the run goes on without its hierarchies, as a restart starts.
    let mut restarted = Simulation::resume(kept.state.clone()).expect("resumes");
    kept.forget_preconditioners();
    for _ in 0..6 {
        kept.step(f64::INFINITY).expect("step");
        restarted.step(f64::INFINITY).expect("step");
        rebuilt.step(f64::INFINITY).expect("step");
    }
    assert!(
        velocities(&kept) == velocities(&restarted),
        "a restart must make the same steps"
    );
    let (a, b) = (velocities(&kept), velocities(&rebuilt));
    let scale = b.iter().fold(0.0f64, |m, u| m.max(u.norm()));
    let worst = a
        .iter()
        .zip(&b)
        .fold(0.0f64, |m, (x, y)| m.max((*x - *y).norm()));
    assert!(worst < 1e-3 * scale, "differ by {worst:.3e} of {scale:.3e}");
}
