//! `shifting.speed`: with the paper's particle speed, a disordered particle in still water is
//! shifted by the floor D0 alone; with the fastest speed it is shifted as if the flow moved it.

mod common;

/// Still water with one particle displaced toward its neighbour, and a droplet far away moving at
/// 2 m/s that sets the fastest speed; no gravity, so nothing but shifting moves the still water.
fn displacement_of_the_disordered_particle(speed: &str) -> f64 {
    let overrides = [format!("shifting.speed={speed}")];
    let mut sim = common::still_water("shifting_speed", Some(2.0), &overrides);
    let p = &mut sim.state.particles;
    let centre = common::nearest_fluid(p, 0.2, 0.2);
    let id = p.id[centre];
    p.position[centre][0] += 0.3 * 0.02;
    let start = p.position[centre];
    sim.step(f64::INFINITY).unwrap();
    let p = &sim.state.particles;
    let now = (0..p.len()).find(|&i| p.id[i] == id).unwrap();
    (p.position[now] - start).norm()
}

#[test]
fn the_fastest_speed_shifts_where_the_particle_speed_does_not() {
    let particle = displacement_of_the_disordered_particle("particle");
    let fastest = displacement_of_the_disordered_particle("fastest");
    assert!(particle > 0.0, "the D0 floor still shifts: {particle}");
    assert!(
        fastest > 10.0 * particle,
        "particle {particle}, fastest {fastest}"
    );
    // The shift moves it back toward its lattice site, 0.3 dx away, without overshooting.
    assert!(fastest < 0.3 * 0.02, "fastest {fastest}");
}
