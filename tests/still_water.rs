//! Still water for longer than the validations run: the hydrostatic tank with the D0 floor kept
//! off the cut supports (`shifting.floor_region = "interior"`) stays at rest to 16 s, where with
//! the floor everywhere (paper eq. 11) it blows up at 13–15 s (docs/validation.md, hydrostatic
//! tank; that run is not repeated here).

use isph::case;
use isph::particles::Kind;
use isph::simulation::Simulation;
use std::path::Path;

#[test]
fn still_water_with_the_floor_in_the_interior_stays_at_rest_for_16_s() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("cases/hydrostatic.toml");
    let sets = [
        "shifting.floor_region=interior".to_string(),
        "time.end=16".to_string(),
    ];
    let c = case::load(&path, &sets).expect("case loads");
    let mut sim = Simulation::from_case(&c).expect("case builds");
    sim.advance_to(16.0).expect("runs to 16 s");
    let p = &sim.state.particles;
    let fluid = |i: usize| p.kind[i] == Kind::Fluid;
    let fastest = (0..p.len())
        .filter(|&i| fluid(i))
        .map(|i| p.velocity[i].norm())
        .fold(0.0, f64::max);
    // The validation's criterion for 3 s is 1e-3 √(gH) = 3.1e-3 m/s (H = 1 m).
    assert!(fastest < 1e-3 * 9.81f64.sqrt(), "max |u| {fastest:.3e} m/s");
    let closest = sim.ws.neighbours.pairs.closest(fluid) / sim.state.settings.dx;
    assert!(closest > 0.95, "closest fluid pair {closest:.3} dx");
}
