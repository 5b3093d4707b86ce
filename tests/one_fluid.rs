//! One fluid skips the kernel sums of the phase blend (`phases::smooth`): ρ̃ = ρ, ∇ρ̃ = 0 and
//! µ̃ = µ are what eq. 28 gives when every particle has the same phase, density and saturation.
//! The same water split into two materials with the same properties takes the general path;
//! both must make the same steps to rounding.

use isph::case;
use isph::particles::Kind;
use isph::simulation::Simulation;

/// A column of water collapsing in a tank, its lower half made of material `lower`.
fn case_text(lower: &str) -> String {
    format!(
        r#"
name = "split_column"
[particles]
dx = 0.01
[time]
end = 0.05
[shifting]
enabled = false
[domain]
min = [-0.1, -0.1]
max = [0.5, 0.5]
[materials.water]
density = 1000.0
viscosity = 0.001
[materials.same_water]
density = 1000.0
viscosity = 0.001
[[fluid]]
material = "{lower}"
shape = "rectangle"
min = [0.0, 0.0]
max = [0.1, 0.1]
[[fluid]]
material = "water"
shape = "rectangle"
min = [0.0, 0.1]
max = [0.1, 0.2]
[[wall]]
name = "tank"
points = [[0.0, 0.4], [0.0, 0.0], [0.4, 0.0], [0.4, 0.4]]
fluid_side = "left"
condition = "free_slip"
"#
    )
}

fn run(lower: &str) -> Simulation<2> {
    let c = case::parse(&case_text(lower), "split_column", &[]).expect("parses");
    let mut sim = Simulation::from_case(&c).expect("builds");
    sim.advance_to(0.05).expect("runs");
    sim
}

#[test]
fn one_fluid_steps_as_the_same_fluid_split_into_two_materials() {
    let (one, split) = (run("water"), run("same_water"));
    assert!(one.state.particles.one_fluid, "one material: the shortcut");
    assert!(!split.state.particles.one_fluid, "two materials: the blend");
    assert_eq!(one.state.step, split.state.step);
    let (a, b) = (&one.state.particles, &split.state.particles);
    let speed = (0..a.len())
        .map(|i| a.velocity[i].norm())
        .fold(0.0, f64::max);
    assert!(speed > 0.1, "the column is collapsing: {speed} m/s");
    let mut worst = (0.0f64, 0.0f64);
    for i in (0..a.len()).filter(|&i| a.kind[i] == Kind::Fluid) {
        assert_eq!(a.id[i], b.id[i], "same particle order");
        worst.0 = worst.0.max((a.velocity[i] - b.velocity[i]).norm() / speed);
        worst.1 = worst
            .1
            .max((a.smoothed_density[i] - b.smoothed_density[i]).abs() / 1000.0);
    }
    assert!(
        worst.0 < 1e-9,
        "velocities differ by {:e} of the fastest",
        worst.0
    );
    assert!(worst.1 < 1e-12, "ρ̃ differs by {:e}", worst.1);
}
