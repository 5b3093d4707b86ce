//! The implicit viscous step: a stiff bilinear Bingham channel (plateau α µ_B = 100 Pa·s) steps
//! at a Δt the viscosity does not limit, and reaches the same flow as the explicit step.

use isph::case;
use isph::particles::Kind;
use isph::physics::timestep::Limit;
use isph::simulation::Simulation;
use isph::vector::Vector;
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
fn factored_viscous_solves_give_the_jacobi_flow_in_fewer_iterations() {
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
            .filter(|&i| p.kind[i] == Kind::Fluid)
            .map(|i| p.velocity[i][0])
            .collect();
        (u, iterations)
    };
    let (jacobi, jacobi_iterations) = run("jacobi");
    let scale = jacobi.iter().fold(0.0f64, |m, u| m.max(u.abs()));
    for preconditioner in ["amg", "lu"] {
        let (u, iterations) = run(preconditioner);
        let worst = jacobi
            .iter()
            .zip(&u)
            .fold(0.0f64, |m, (a, b)| m.max((a - b).abs()));
        assert!(
            worst < 1e-3 * scale,
            "{preconditioner}: differs by {worst:.3e} of {scale:.3e}"
        );
        assert!(
            2 * iterations < jacobi_iterations,
            "{preconditioner}: {iterations} against Jacobi's {jacobi_iterations} iterations"
        );
    }
    // The exact factors: at most one iteration a component (none where the start already
    // solves it), so at most two a step in each of the ten steps.
    let (_, lu_iterations) = run("lu");
    assert!(
        (10..=20).contains(&lu_iterations),
        "{lu_iterations} against Jacobi's {jacobi_iterations}"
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
            .filter(|&i| p.kind[i] == Kind::Fluid)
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

/// The two-layer Couette flow (viscosity ratio 100) at a fixed Δt: at 0.25 ms the explicit
/// viscous number of the upper layer's rows (µ = 10⁻³ Pa·s) is about 0.2, of the lower's
/// (0.1 Pa·s) about 20, whose explicit step would need Δt ≈ 5 µs.
fn couette_with(dt: f64, implicit_above: f64) -> Simulation<2> {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("cases/two_layer_couette.toml");
    let sets = [
        format!("time.dt_max={dt}"),
        format!("viscous.implicit_above={implicit_above}"),
    ];
    let c = case::load(&path, &sets).expect("case loads");
    Simulation::from_case(&c).expect("case builds")
}

fn largest_difference(a: &[Vector<2>], b: &[Vector<2>]) -> f64 {
    a.iter()
        .zip(b)
        .fold(0.0f64, |m, (x, y)| m.max((*x - *y).norm()))
}

#[test]
fn only_the_stiff_rows_are_solved_for_and_the_flow_converges_to_that_of_the_whole_solve() {
    // Start-up to 50 ms with both schemes at Δt and Δt/2: the explicit rows see their
    // neighbours' velocities one step late, a first-order error in Δt like backward Euler's own.
    let mut differences = Vec::new();
    for (dt, steps) in [(2.5e-4, 200), (1.25e-4, 400)] {
        let (mut mixed, mut whole) = (couette_with(dt, 0.4), couette_with(dt, 0.0));
        let p = &whole.state.particles;
        let fluid = (0..p.len()).filter(|&i| p.kind[i] == Kind::Fluid).count();
        let lower = (0..p.len())
            .filter(|&i| p.kind[i] == Kind::Fluid && p.phase[i] == 0)
            .count();
        let (mut fewest, mut most) = (usize::MAX, 0);
        for _ in 0..steps {
            let s = mixed.step(f64::INFINITY).expect("mixed step");
            assert_ne!(s.limit, Limit::Viscous);
            (fewest, most) = (fewest.min(s.viscous_rows), most.max(s.viscous_rows));
            let all = whole.step(f64::INFINITY).expect("whole step");
            assert_eq!(all.viscous_rows, fluid);
        }
        // The stiff layer is solved for (less, at the shorter step, its row at the interface,
        // whose blended viscosity is the weaker layer's), and at most a band of the other.
        assert!(
            4 * fewest > 3 * lower && most < lower + (fluid - lower) / 4,
            "Δt {dt:e}: {fewest}–{most} rows of {fluid} fluid particles, {lower} in the stiff layer"
        );
        let wall_speed = 1e-4;
        differences.push(
            largest_difference(
                &mixed.state.particles.velocity,
                &whole.state.particles.velocity,
            ) / wall_speed,
        );
    }
    assert!(
        differences[0] < 3e-3 && differences[1] < 0.6 * differences[0],
        "largest difference / wall speed at Δt and Δt/2: {differences:?}"
    );
}

#[test]
fn a_slumping_stiff_bingham_column_steps_at_the_cfl_limit_when_implicit() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("cases/bingham_slump.toml");
    let slump = |scheme: &str| {
        let c = case::load(&path, &[format!("viscous.scheme={scheme}")]).expect("case loads");
        Simulation::from_case(&c).expect("case builds")
    };
    let explicit = slump("explicit")
        .step(f64::INFINITY)
        .expect("explicit step");
    assert_eq!(explicit.limit, Limit::Viscous);
    // While it slumps (0.08–0.3 s) the column moves fast enough for the CFL limit to set Δt.
    let mut implicit = slump("implicit");
    let (mut cfl, mut steps) = (0, 0);
    while implicit.state.time < 0.3 {
        let s = implicit.step(f64::INFINITY).expect("implicit step");
        assert_ne!(s.limit, Limit::Viscous);
        if implicit.state.time > 0.08 {
            steps += 1;
            cfl += usize::from(s.limit == Limit::Cfl);
            assert!(s.dt > 100.0 * explicit.dt, "Δt {:.2e} s", s.dt);
        }
    }
    assert!(
        cfl == steps && steps > 20,
        "{cfl} of {steps} steps CFL-limited"
    );
}
