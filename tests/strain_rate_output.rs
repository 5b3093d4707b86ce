//! Where no law reads the strain rate (one Newtonian fluid, Morris viscous operator, no k-ε),
//! a step computes |D| and |Ω| only when it ends on a frame (`Workspace::
//! strain_rate_output_from`): the steps are those of a run that computes them every step, and
//! the frame's fields are the same bit for bit. A rate-dependent law reads them every step.

use isph::case;
use isph::particles::Kind;
use isph::simulation::Simulation;

/// A column of `material` (given as TOML keys) collapsing in a tank.
fn column(material: &str) -> Simulation<2> {
    let text = format!(
        r#"
name = "column"
[particles]
dx = 0.01
[time]
end = 0.05
[domain]
min = [-0.1, -0.1]
max = [0.5, 0.5]
[materials.fluid]
density = 1000.0
{material}
[[fluid]]
material = "fluid"
shape = "rectangle"
min = [0.0, 0.0]
max = [0.1, 0.2]
[[wall]]
name = "tank"
points = [[0.0, 0.4], [0.0, 0.0], [0.4, 0.0], [0.4, 0.4]]
fluid_side = "left"
condition = "no_slip"
"#
    );
    let c = case::parse(&text, "column", &[]).expect("parses");
    Simulation::from_case(&c).expect("builds")
}

const FRAME: f64 = 0.03;

/// Steps a run computing the strain rate every step beside one told of a frame at `FRAME`, and
/// returns, for each step, whether the second's |D| equals the first's.
fn rates_agree_per_step(material: &str) -> Vec<(f64, bool)> {
    let (mut every, mut framed) = (column(material), column(material));
    framed.ws.strain_rate_output_from = FRAME;
    let (mut agreement, mut fastest_rate) = (Vec::new(), 0.0f64);
    while every.state.time < 0.05 * (1.0 - 1e-12) {
        every.step(0.05 - every.state.time).expect("steps");
        framed.step(0.05 - framed.state.time).expect("steps");
        let (a, b) = (&every.state.particles, &framed.state.particles);
        assert_eq!(every.state.time, framed.state.time, "the same steps");
        assert_eq!(a.position, b.position, "the same positions");
        assert_eq!(a.velocity, b.velocity, "the same velocities");
        let fluid = (0..a.len()).filter(|&i| a.kind[i] == Kind::Fluid);
        let same = fluid
            .clone()
            .all(|i| a.strain_rate[i] == b.strain_rate[i] && a.vorticity[i] == b.vorticity[i]);
        fastest_rate = fluid.map(|i| a.strain_rate[i]).fold(fastest_rate, f64::max);
        agreement.push((every.state.time, same));
    }
    assert!(
        fastest_rate > 0.1,
        "the column shears: |D| up to {fastest_rate} 1/s"
    );
    agreement
}

#[test]
fn a_newtonian_run_computes_the_strain_rate_for_its_frames_alone() {
    let water = "viscosity = 0.001";
    assert!(!column(water).state.physics_reads_strain_rate());
    let agreement = rates_agree_per_step(water);
    let first_frame_step = agreement
        .iter()
        .position(|&(t, _)| t >= FRAME - 1e-12)
        .expect("a step reaches the frame");
    assert!(
        first_frame_step > 1,
        "steps before the frame: {agreement:?}"
    );
    // The first step fits u⁰ = 0, so both runs hold zeros after it; then, before the frame, the
    // framed run keeps them. From the frame on (a driver moves the frame time on after
    // writing; this test does not) every step computes.
    for (k, &(t, same)) in agreement.iter().enumerate().skip(1) {
        assert_eq!(same, k >= first_frame_step, "step {k} at t = {t}");
    }
}

#[test]
fn a_rate_dependent_law_reads_the_strain_rate_every_step() {
    let bingham = r#"rheology = "bingham"
viscosity = 1.0
yield_stress = 5.0
alpha = 1000.0"#;
    assert!(column(bingham).state.physics_reads_strain_rate());
    let agreement = rates_agree_per_step(bingham);
    assert!(agreement.iter().all(|&(_, same)| same), "{agreement:?}");
}
