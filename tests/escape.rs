//! Splash thrown out of the domain box is removed and counted, not fatal; a flow that loses more
//! than 5 % of its fluid stops with an error that says so.

use isph::case;
use isph::simulation::Simulation;
use isph::step::StepError;

fn case_with_drop(drop_velocity: f64, pool_velocity: f64) -> case::Case {
    let text = format!(
        r#"
name = "escape"
[particles]
dx = 0.025
[time]
end = 0.05
[materials.water]
density = 1000.0
viscosity = 1.0e-3
[domain]
min = [-0.2, -0.2]
max = [1.0, 1.0]
[[fluid]]
material = "water"
shape = "rectangle"
min = [0.0, 0.0]
max = [0.5, 0.25]
velocity = {{ kind = "uniform", value = [{pool_velocity}, 0.0] }}
[[fluid]]
material = "water"
shape = "rectangle"
min = [0.95, 0.6]
max = [0.975, 0.625]
velocity = {{ kind = "uniform", value = [{drop_velocity}, 0.0] }}
[[wall]]
name = "floor"
points = [[-0.1, 0.0], [0.9, 0.0]]
fluid_side = "left"
"#
    );
    case::parse(&text, "escape", &[]).unwrap()
}

#[test]
fn a_drop_leaving_the_domain_is_removed_and_counted() {
    let c = case_with_drop(5.0, 0.0);
    let mut sim = Simulation::from_case(&c).unwrap();
    let fluid = sim.state.particles.count(isph::particles::Kind::Fluid);
    sim.advance_to(0.05).unwrap();
    assert_eq!(sim.state.escaped, 1);
    assert_eq!(
        sim.state.particles.count(isph::particles::Kind::Fluid),
        fluid - 1
    );
}

#[test]
fn losing_much_of_the_fluid_is_an_error() {
    // The whole pool shoots off at 40 m/s: it reaches the box's side within the run.
    let mut c = case_with_drop(0.0, 40.0);
    c.time.end = 0.05;
    let mut sim = Simulation::from_case(&c).unwrap();
    match sim.advance_to(0.05) {
        Err(StepError::Escaped { escaped, .. }) => assert!(escaped > 2),
        other => panic!("expected an escape error, got {other:?}"),
    }
}
