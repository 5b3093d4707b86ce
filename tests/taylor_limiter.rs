//! `shifting.limit_taylor`: the Taylor correction after shifting creates no new velocity
//! extremum, so a particle moving faster than the still cluster it is shifted away from keeps
//! its speed, where the plain linear correction u + δr·∇u raises it (and, step after step,
//! can run away). Without `shifting.velocity_correction` the velocity is not corrected at all.

mod common;

use isph::physics::{free_surface, gradient, shifting};
use isph::vector::Vector;

/// Speed after one shift of a 2 m/s particle crowded toward a neighbour in still water, with
/// `shifting.` overrides.
fn speed_after_the_shift(shifting: &str) -> f64 {
    let overrides = [format!("shifting.{shifting}")];
    let mut sim = common::still_water("taylor_limiter", None, &overrides);
    let dt = 1e-3;
    let s = &mut sim.state;
    let p = &mut s.particles;
    let fast = common::nearest_fluid(p, 0.2, 0.2);
    // Crowded toward one neighbour, so shifting moves it away; the rest of the water is still.
    p.position[fast][0] += 0.3 * 0.02;
    let u0 = Vector([2.0, 0.0]);
    p.velocity[fast] = u0;
    let ws = &mut sim.ws;
    ws.neighbours
        .rebuild(&p.position, &p.kind, &s.kernel)
        .unwrap();
    let pairs = &ws.neighbours.pairs;
    let mut div = std::mem::take(&mut p.div_position);
    free_surface::divergence_of_position(p, pairs, &mut div);
    p.div_position = div;
    gradient::correction_matrices(p, pairs, true, &mut ws.correction);
    let id = s.particles.id[fast];
    shifting::apply(
        s,
        pairs,
        &ws.correction,
        dt,
        &mut ws.shifts,
        &mut ws.shift_increments,
    );
    let shift = ws.shifts[fast];
    assert!(
        shift.norm() > 0.01 * 0.02,
        "the crowded particle is shifted: {shift:?}"
    );
    assert_eq!(s.particles.id[fast], id);
    s.particles.velocity[fast].norm()
}

#[test]
fn a_fast_particle_beside_still_water_is_not_accelerated_by_a_limited_shift() {
    let plain = speed_after_the_shift("limit_taylor=false");
    assert!(
        plain > 2.0 * 1.001,
        "the plain correction speeds it up: {plain} m/s"
    );
    let limited = speed_after_the_shift("limit_taylor=true");
    assert!(limited <= 2.0 + 1e-12, "limited: {limited} m/s");
}

#[test]
fn without_the_velocity_correction_a_shifted_particle_keeps_its_velocity() {
    let kept = speed_after_the_shift("velocity_correction=false");
    assert_eq!(
        kept, 2.0,
        "the shift changed the velocity without the correction"
    );
}

/// Fastest fluid particle of the a/20 dam break up to `end`, with the case's settings and
/// `sets` on top.
fn fastest_in_the_dam_break(end: f64, sets: &[&str]) -> f64 {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("cases/dam_break.toml");
    let mut sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
    sets.extend(["particles.dx=0.0073".into(), format!("time.end={end}")]);
    let c = isph::case::load(&path, &sets).expect("case loads");
    let mut sim = isph::simulation::Simulation::from_case(&c).expect("case builds");
    let mut fastest: f64 = 0.0;
    while sim.state.time < end * (1.0 - 1e-12) {
        let remaining = end - sim.state.time;
        if sim.step(remaining).is_err() {
            return f64::INFINITY;
        }
        let p = &sim.state.particles;
        for i in 0..p.len() {
            if p.kind[i] == isph::particles::Kind::Fluid {
                fastest = fastest.max(p.velocity[i].norm());
            }
        }
    }
    fastest
}

/// After the returning wave hits the back wall (0.85 s), a particle sliding alone up that wall
/// was accelerated by the plain Taylor correction (9 → 14.6 m/s at 1.08–1.14 s; 43 m/s by
/// 1.39 s); with the limiter the case sets, no particle exceeds 8 m/s to 1.3 s, about twice
/// the speed of the impact jets (docs/validation.md, dam break, "Past 1 s").
#[test]
fn the_dam_break_past_its_second_impact_throws_no_particle() {
    // The case leaves the velocity's correction out since it relaxed the divergence; the
    // limiter is what this checks.
    let fastest = fastest_in_the_dam_break(1.3, &["shifting.velocity_correction=true"]);
    assert!(fastest < 8.0, "fastest fluid particle {fastest} m/s");
}
