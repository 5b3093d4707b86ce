//! The energy budget of a step (`physics::energy`, the `energy_*` columns of `steps.csv`): its
//! stages account for the whole change of the water's mechanical energy, viscosity only takes
//! energy away, and the energy the projection adds during the dam break's collapse (before the
//! impact) halves when dx halves (docs/validation.md, dam break: +2.30 %, +1.15 % and +0.59 % of
//! the initial energy at a/10, a/20 and a/40 by 0.15 s).

use isph::case;
use isph::physics::energy::EnergyTotals;
use isph::simulation::Simulation;
use std::path::Path;

/// The dam break at spacing `dx` to `end`: the run's budget and the largest |other| of a step.
fn dam_break(dx: f64, end: f64) -> (EnergyTotals, f64) {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("cases/dam_break.toml");
    let sets = [format!("particles.dx={dx}"), format!("time.end={end}")];
    let c = case::load(&path, &sets).expect("case loads");
    let mut sim = Simulation::from_case(&c).expect("case builds");
    let (mut totals, mut other) = (EnergyTotals::default(), 0.0f64);
    sim.advance_to_with(end, |stats, state| {
        totals.add(&stats.energy, state.step == 1);
        other = other.max(stats.energy.other.abs());
    })
    .expect("steps");
    (totals, other)
}

#[test]
fn the_stages_account_for_the_energy_change_and_viscosity_dissipates() {
    // Through the impact on the far wall (about 0.25 s), where the walls block velocities.
    let (e, other) = dam_break(0.0146, 0.3);
    let change = e.final_j - e.initial_j;
    let stages = e.viscous_j + e.projection_j + e.walls_j + e.shift_position_j + e.shift_velocity_j;
    assert!(
        other < 1e-9 * e.initial_j,
        "a step's change is not its stages' sum: {other:e} J/m of {:e}",
        e.initial_j
    );
    assert!((change - stages).abs() < 1e-8 * e.initial_j, "{e:?}");
    assert!(
        e.walls_j < 0.0,
        "blocking velocities into walls takes energy: {e:?}"
    );
    assert!(e.viscous_j < 0.0, "viscosity adds energy: {e:?}");
}

#[test]
fn the_projection_energy_error_of_the_collapse_falls_with_dx() {
    let share = |dx| {
        let (e, _) = dam_break(dx, 0.15);
        e.projection_j / e.initial_j
    };
    let (coarse, fine) = (share(0.0146), share(0.0073));
    assert!(
        fine.abs() < 0.65 * coarse.abs() || fine.abs() < 1e-3,
        "projection's energy change at a/10 {coarse:e}, at a/20 {fine:e} of the initial energy"
    );
}
