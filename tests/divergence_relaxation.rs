//! `solver.divergence_relaxation_time`: the projection removes the divergence uⁿ carries into
//! a step over τ instead of at once. Removed at once, the dam break's projection adds energy
//! through and after the impact, and more the smaller the step (an error made once a step);
//! relaxed, the water loses energy, and about as much at either step (docs/validation.md, dam
//! break).

use isph::case;
use isph::physics::energy::EnergyTotals;
use isph::simulation::Simulation;
use std::path::Path;

/// The dam break at a/20 to 0.6 s (through the impact on the far wall and the run-up) with
/// the given τ and CFL number: the energy budget.
fn dam_break(relaxation_time: f64, cfl: f64) -> EnergyTotals {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("cases/dam_break.toml");
    let sets = [
        "particles.dx=0.0073".to_string(),
        "time.end=0.6".to_string(),
        format!("solver.divergence_relaxation_time={relaxation_time}"),
        format!("time.cfl={cfl}"),
    ];
    let c = case::load(&path, &sets).expect("case loads");
    let mut sim = Simulation::from_case(&c).expect("case builds");
    let mut totals = EnergyTotals::default();
    sim.advance_to_with(0.6, |stats, state| {
        totals.add(&stats.energy, state.step == 1)
    })
    .expect("steps");
    totals
}

fn change(e: &EnergyTotals) -> f64 {
    (e.final_j - e.initial_j) / e.initial_j
}

#[test]
fn the_relaxed_projection_takes_energy_out_of_the_dam_break_whatever_the_step() {
    let (case_step, short_step) = (dam_break(0.002, 0.2), dam_break(0.002, 0.125));
    for e in [&case_step, &short_step] {
        assert!(
            e.projection_j < 0.0 && change(e) < 0.0,
            "the relaxed projection adds energy: {e:?}"
        );
    }
    assert!(
        (change(&case_step) - change(&short_step)).abs() < 0.02,
        "the energy change depends on the step: {:.4} at CFL 0.2, {:.4} at 0.125",
        change(&case_step),
        change(&short_step)
    );
    // The paper's projection, at the shorter step: +17 % (its projection +24 %).
    let at_once = dam_break(0.0, 0.125);
    assert!(
        change(&at_once) > 0.1,
        "without the relaxation the projection no longer adds energy: {at_once:?}"
    );
}

#[test]
fn a_negative_relaxation_time_is_refused_by_name() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("cases/dam_break.toml");
    let sets = ["solver.divergence_relaxation_time=-0.001".to_string()];
    let message = case::load(&path, &sets)
        .expect_err("a negative time is refused")
        .to_string();
    assert!(
        message.contains("solver.divergence_relaxation_time"),
        "{message}"
    );
}
