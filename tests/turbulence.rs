//! k-ε through the whole time step: homogeneous turbulence decaying at the exact rate, which a
//! laminar material beside it does not pick up.

use isph::case;
use isph::particles::Kind;
use isph::simulation::Simulation;

/// A periodic box at rest, no body force: k and ε decay with
/// dk/dt = −ε, dε/dt = −C_ε2 ε²/k, so k(t) = k0 (1 + (C_ε2 − 1) ε0 t/k0)^(−1/(C_ε2 − 1)).
#[test]
fn homogeneous_turbulence_decays_at_the_exact_rate() {
    let text = r#"
name = "decay"
[particles]
dx = 0.05
[time]
end = 2.0
dt_max = 0.002
[physics]
gravity = [0.0, 0.0]
[domain]
min = [0.0, 0.0]
max = [0.8, 0.8]
periodic = [true, true]
[materials.water]
density = 1000.0
viscosity = 1.0e-3
turbulent = true
[materials.slurry]
density = 1000.0
viscosity = 1.0e-3
[turbulence]
initial_k = 1.0
initial_epsilon = 0.5
[[fluid]]
material = "water"
shape = "rectangle"
min = [0.0, 0.0]
max = [0.8, 0.4]
[[fluid]]
material = "slurry"
shape = "rectangle"
min = [0.0, 0.4]
max = [0.8, 0.8]
"#;
    let c = case::parse(text, "decay", &[]).unwrap();
    let mut sim = Simulation::from_case(&c).unwrap();
    let end = 2.0;
    sim.advance_to(end).unwrap();
    let c2 = c.turbulence.c_epsilon2 - 1.0;
    let exact = (1.0 + c2 * 0.5 * end).powf(-1.0 / c2);
    let p = &sim.state.particles;
    let water = c.materials.keys().position(|m| m == "water").unwrap() as u16;
    let mut checked = 0;
    for i in 0..p.len() {
        if p.kind[i] != Kind::Fluid {
            continue;
        }
        if p.phase[i] == water {
            let k = p.turbulent_energy[i];
            assert!((k / exact - 1.0).abs() < 0.01, "k = {k}, exact {exact}");
            checked += 1;
        } else {
            assert_eq!(p.turbulent_energy[i], 0.0);
            assert_eq!(p.eddy_viscosity[i], 0.0);
        }
    }
    assert!(checked > 50);
}
