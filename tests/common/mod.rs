//! Helpers shared by the integration tests that set up a particle by hand.

use isph::case;
use isph::particles::{Kind, Particles};
use isph::simulation::Simulation;

/// A 0.4 m square of still water (dx = 0.02 m, no gravity, no walls) in a 4 m domain, with
/// `overrides` applied; with `droplet_speed`, also a one-particle droplet at (1.51, 1.51)
/// moving up at that speed.
pub fn still_water(name: &str, droplet_speed: Option<f64>, overrides: &[String]) -> Simulation<2> {
    let mut text = format!(
        r#"
name = "{name}"
[particles]
dx = 0.02
[time]
end = 1.0
[physics]
gravity = [0.0, 0.0]
[materials.water]
density = 1000.0
viscosity = 1.0e-3
[domain]
min = [-1.0, -1.0]
max = [3.0, 3.0]
[[fluid]]
material = "water"
shape = "rectangle"
min = [0.0, 0.0]
max = [0.4, 0.4]
"#
    );
    if let Some(speed) = droplet_speed {
        text += &format!(
            r#"
[[fluid]]
material = "water"
shape = "rectangle"
min = [1.5, 1.5]
max = [1.52, 1.52]
velocity = {{ kind = "uniform", value = [0.0, {speed:?}] }}
"#
        );
    }
    Simulation::from_case(&case::parse(&text, name, overrides).unwrap()).unwrap()
}

/// Index of the fluid particle nearest to (x, y).
pub fn nearest_fluid(p: &Particles<2>, x: f64, y: f64) -> usize {
    (0..p.len())
        .filter(|&i| p.kind[i] == Kind::Fluid)
        .min_by(|&a, &b| {
            let d = |i: usize| (p.position[i][0] - x).hypot(p.position[i][1] - y);
            d(a).total_cmp(&d(b))
        })
        .expect("the case has fluid")
}
