//! `time.droplet_cfl`: a splash droplet in free flight, with no neighbour within the kernel
//! support, limits the step to droplet_cfl · h/|u| instead of cfl · h/|u|; one within reach of
//! the water is held to the ordinary CFL limit; unset, droplets count like any particle.

mod common;

/// Still water and a one-particle droplet at (x, y) moving up at 10 m/s: the first step.
fn first_step(x: f64, y: f64, droplet_cfl: Option<f64>) -> f64 {
    let mut overrides = vec![
        format!("fluid.1.min=[{x}, {y}]"),
        format!("fluid.1.max=[{}, {}]", x + 0.02, y + 0.02),
    ];
    overrides.extend(droplet_cfl.map(|c| format!("time.droplet_cfl={c}")));
    let mut sim = common::still_water("droplet_step", Some(10.0), &overrides);
    let p = &sim.state.particles;
    let droplet = common::nearest_fluid(p, x + 0.01, y + 0.01);
    let offset = (p.position[droplet] - isph::vector::Vector([x + 0.01, y + 0.01])).norm();
    assert!(offset < 1e-9 && (p.velocity[droplet].norm() - 10.0).abs() < 1e-12);
    sim.step(1.0).unwrap().dt
}

#[test]
fn a_droplet_in_free_flight_does_not_hold_the_step_to_the_fluids_cfl_limit() {
    let h = 1.3 * 0.02;
    let (free, paper, near) = (
        first_step(1.5, 1.5, Some(1.0)),
        first_step(1.5, 1.5, None),
        first_step(0.18, 0.42, Some(1.0)),
    );
    assert!(
        (free - h / 10.0).abs() < 1e-3 * free,
        "free droplet: Δt = {free}"
    );
    assert!(
        (paper - 0.2 * h / 10.0).abs() < 1e-3 * paper,
        "unset (the paper's rule): Δt = {paper}"
    );
    assert!(
        (near - 0.2 * h / 10.0).abs() < 0.05 * near,
        "droplet beside the water: Δt = {near}"
    );
}
