//! Walls at an angle: water at rest in a tank with 45° sides stays at rest (dummy layers on
//! inclined segments, arcs at the corners, wet/dry detection at a sloping waterline).

use isph::case;
use isph::particles::Kind;
use isph::simulation::Simulation;
use std::path::Path;

#[test]
fn water_stays_at_rest_between_45_degree_walls() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/cases/sloped_tank.toml");
    let c = case::load(&path, &[]).unwrap();
    let mut sim = Simulation::from_case(&c).unwrap();
    sim.advance_to(1.0).unwrap();
    let p = &sim.state.particles;
    let fluid = (0..p.len()).filter(|&i| p.kind[i] == Kind::Fluid);
    let u_max = fluid
        .clone()
        .map(|i| p.velocity[i].norm())
        .fold(0.0, f64::max);
    let depth: f64 = 0.5;
    assert!(u_max < 1e-3 * (9.81 * depth).sqrt(), "max |u| = {u_max}");
    // Bottom pressure is hydrostatic to 1 % of ρgH.
    let bottom =
        fluid.filter(|&i| p.position[i][1] < 0.011 && (p.position[i][0] - 0.5).abs() < 0.2);
    for i in bottom {
        let exact = 1000.0 * 9.81 * (0.49 - p.position[i][1]);
        assert!(
            (p.pressure[i] - exact).abs() < 0.01 * 1000.0 * 9.81 * depth,
            "p = {} vs {exact}",
            p.pressure[i]
        );
    }
}
