//! `solver.runaway_speed`: a particle inside the fluid that is faster than the case allows gets
//! its neighbours' mean velocity; a splash droplet as fast is left alone; off by default.

mod common;

use isph::vector::Vector;

/// Still water with one particle in its middle at 30 m/s, and a lone droplet far away at
/// 30 m/s; returns the speeds of both after one step and the step's reset count.
fn after_one_step(runaway_speed: f64) -> (f64, f64, usize) {
    let overrides = [format!("solver.runaway_speed={runaway_speed}")];
    let mut sim = common::still_water("runaways", Some(30.0), &overrides);
    let p = &mut sim.state.particles;
    let inside = common::nearest_fluid(p, 0.2, 0.2);
    p.velocity[inside] = Vector([30.0, 0.0]);
    let (inside, droplet) = (p.id[inside], p.id[common::nearest_fluid(p, 1.51, 1.51)]);
    let stats = sim.step(1e-4).unwrap();
    let p = &sim.state.particles;
    let speed_of = |id: u32| {
        let i = (0..p.len()).find(|&i| p.id[i] == id).unwrap();
        p.velocity[i].norm()
    };
    (speed_of(inside), speed_of(droplet), stats.runaway_resets)
}

#[test]
fn a_runaway_inside_the_fluid_is_reset_and_a_fast_droplet_is_not() {
    let (inside, droplet, resets) = after_one_step(10.0);
    assert_eq!(resets, 1);
    assert!(inside < 5.0, "the runaway keeps {inside} m/s");
    assert!(droplet > 29.0, "the droplet was slowed to {droplet} m/s");
    // Off (the default), nothing is reset: the projection alone leaves the particle fast.
    let (inside, droplet, resets) = after_one_step(0.0);
    assert_eq!(resets, 0);
    assert!(inside > 10.0, "without resets: {inside} m/s");
    assert!(droplet > 29.0);
}
