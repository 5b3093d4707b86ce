//! How phase viscosities meet at an interface (`viscous.blend`, physics::phases). A stiff layer
//! (100 Pa·s) beside water (0.001 Pa·s): with the harmonic blend the stiff particles within 3h of
//! the water take nearly the water's viscosity, which in the Lituya slide cancelled its rheology
//! and its saturation over the whole interface band (docs/validation.md); with `own` every
//! particle keeps its own law and only the Morris pair mean joins the layers.

use isph::case;
use isph::particles::Kind;
use isph::simulation::Simulation;

const CASE: &str = r#"
name = "layers"
[particles]
dx = 0.01
[time]
end = 0.01
[viscous]
scheme = "implicit"
[domain]
min = [-0.1, -0.1]
max = [0.3, 0.3]
[materials.stiff]
density = 1000.0
viscosity = 100.0
[materials.water]
density = 1000.0
viscosity = 0.001
[[fluid]]
material = "stiff"
shape = "rectangle"
min = [0.0, 0.0]
max = [0.2, 0.05]
[[fluid]]
material = "water"
shape = "rectangle"
min = [0.0, 0.05]
max = [0.2, 0.1]
[[wall]]
name = "tank"
points = [[0.0, 0.2], [0.0, 0.0], [0.2, 0.0], [0.2, 0.2]]
fluid_side = "right"
condition = "no_slip"
"#;

/// The viscosity µ̃ of the stiff particles nearest the interface (the row just below it), after
/// one step with the given blend.
fn stiff_row_viscosity(blend: &str) -> Vec<f64> {
    let c = case::parse(CASE, "layers", &[format!("viscous.blend={blend}")]).expect("parses");
    let mut sim = Simulation::from_case(&c).expect("builds");
    sim.step(1e-4).expect("one step");
    let p = &sim.state.particles;
    let stiff = sim.state.phase_of("stiff").expect("stiff material");
    (0..p.len())
        .filter(|&i| p.kind[i] == Kind::Fluid && p.phase[i] == stiff)
        .filter(|&i| (p.position[i][1] - 0.045).abs() < 0.002)
        .map(|i| p.viscosity[i])
        .collect()
}

#[test]
fn own_keeps_each_layer_its_viscosity_where_the_harmonic_blend_takes_the_waters() {
    let own = stiff_row_viscosity("own");
    assert!(!own.is_empty());
    assert!(own.iter().all(|&mu| mu == 100.0), "own: {own:?}");
    let harmonic = stiff_row_viscosity("harmonic");
    assert!(
        harmonic.iter().all(|&mu| mu < 0.01),
        "harmonic: {harmonic:?}"
    );
    let arithmetic = stiff_row_viscosity("arithmetic");
    assert!(
        arithmetic.iter().all(|&mu| mu > 50.0 && mu < 100.0),
        "arithmetic: {arithmetic:?}"
    );
}
