//! The PPE solve does not depend on the physical size of a case: a dam break and its copy
//! scaled 675 times (Froude similarity, as the Lituya experiment and the field event) take the
//! same multigrid-preconditioned iterations. Walls and free-surface rows are pure numbers while
//! the Laplacian rows scale like 1/(ρh²), so without rescaling the multigrid saw the walls
//! decoupled at field scale.

use isph::case;
use isph::simulation::Simulation;

/// PPE iterations over the first 10 steps of a 1 × 2 column in a 4 × 3 tank, lengths × `scale`,
/// times and the step cap × √scale, viscosity × scale^1.5 (the same Froude and Reynolds numbers).
fn iterations(scale: f64) -> usize {
    let l = |x: f64| x * scale;
    let text = format!(
        r#"
name = "scaled_dam_break"
[particles]
dx = {dx:?}
[time]
end = 100.0
dt_max = {dt_max:?}
[materials.water]
density = 1000.0
viscosity = {mu:?}
[domain]
min = [{m:?}, {m:?}]
max = [{wx:?}, {wy:?}]
[[fluid]]
material = "water"
shape = "rectangle"
min = [0.0, 0.0]
max = [{cx:?}, {cy:?}]
[[wall]]
name = "tank"
points = [[0.0, {wy2:?}], [0.0, 0.0], [{tx:?}, 0.0], [{tx:?}, {wy2:?}]]
fluid_side = "left"
"#,
        dx = l(0.05),
        dt_max = 0.01 * scale.sqrt(),
        mu = 1.0e-3 * scale.powf(1.5),
        m = l(-0.5),
        wx = l(4.5),
        wy = l(3.5),
        cx = l(1.0),
        cy = l(2.0),
        tx = l(4.0),
        wy2 = l(3.0),
    );
    let c = case::parse(&text, "scaled_dam_break", &[]).unwrap();
    let mut sim = Simulation::from_case(&c).unwrap();
    (0..10).map(|_| sim.step(1e9).unwrap().ppe.iterations).sum()
}

#[test]
fn a_case_scaled_675_times_takes_the_same_ppe_iterations() {
    let (lab, field) = (iterations(1.0), iterations(675.0));
    assert!(
        field.abs_diff(lab) <= 2,
        "{lab} iterations at scale 1 against {field} at scale 675"
    );
}
