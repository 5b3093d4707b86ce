//! Three phases at rest in layers keep still, keep their layered hydrostatic pressure and do
//! not mix: the phases are any number of materials, not a pair.

use isph::case;
use isph::particles::Kind;
use isph::simulation::Simulation;
use std::path::Path;

#[test]
fn three_layers_at_rest_keep_still_and_their_layered_pressure() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/cases/three_layer_tank.toml");
    let c = case::load(&path, &[]).expect("case loads");
    let mut sim = Simulation::from_case(&c).expect("case builds");
    assert_eq!(sim.state.materials.len(), 3);
    let phase = |name: &str| sim.state.phase_of(name).expect("phase exists");
    let (heavy, middle, water) = (phase("heavy"), phase("middle"), phase("water"));
    sim.advance_to(2.0).expect("runs");
    let g = 9.81;
    let depth = 0.6;
    let p = &sim.state.particles;
    // The free surface (p = 0) is the top row; the interfaces lie at 0.2 and 0.4 m.
    let top = (0..p.len())
        .filter(|&i| p.kind[i] == Kind::Fluid)
        .map(|i| p.position[i][1])
        .fold(f64::MIN, f64::max);
    let layered = |z: f64| {
        let above = |upper: f64, lower: f64, rho: f64| rho * g * (upper - z.max(lower)).max(0.0);
        above(top, 0.4, 1000.0) + above(0.4, 0.2, 1500.0) + above(0.2, 0.0, 2000.0)
    };
    let bottom = layered(0.0);
    let (mut fastest, mut worst) = (0.0f64, 0.0f64);
    for i in (0..p.len()).filter(|&i| p.kind[i] == Kind::Fluid) {
        fastest = fastest.max(p.velocity[i].norm());
        let z = p.position[i][1];
        // Within 3h of an interface the colour smoothing of ρ̃ (in the terms other than the
        // pair densities) blurs the step; it is left out, as in the two-phase validation.
        let near_interface = [0.2, 0.4]
            .iter()
            .any(|&zi| (z - zi).abs() < 3.0 * sim.state.h());
        if !near_interface {
            worst = worst.max((p.pressure[i] - layered(z)).abs());
        }
    }
    assert!(
        fastest < 1e-3 * (g * depth).sqrt(),
        "fastest particle {fastest:.3e} m/s"
    );
    assert!(
        worst < 0.01 * bottom,
        "pressure error {worst:.1} Pa of {bottom:.0} Pa"
    );
    // Every particle keeps its phase and stays in its layer.
    let layer_of = |z: f64| (z / 0.2).floor() as u16;
    let expected = [heavy, middle, water];
    for i in (0..p.len()).filter(|&i| p.kind[i] == Kind::Fluid) {
        let z = p.position[i][1];
        assert_eq!(
            p.phase[i],
            expected[layer_of(z).min(2) as usize],
            "at z = {z:.3}"
        );
    }
}
