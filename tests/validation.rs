//! Fast versions of the validations (`isph validate NAME --fast`). Full-resolution runs and
//! their tables are in docs/validation.md.

use isph::validate;
use std::path::PathBuf;

fn out(name: &str) -> PathBuf {
    std::env::temp_dir().join(format!("isph-validation-{}-{name}", std::process::id()))
}

fn check(name: &str) -> validate::Report {
    let report = validate::run(name, &out(name), true, &[]).expect("validation runs");
    println!("{}", report.render());
    report
}

#[test]
fn lattice_operators_match_the_reference_table() {
    assert!(check("operators").passed());
}

#[test]
fn hydrostatic_tank_stays_at_rest_with_exact_pressure() {
    assert!(check("hydrostatic").passed());
}

#[test]
fn poiseuille_start_up_matches_the_series_solution_and_converges() {
    assert!(check("poiseuille").passed());
}

#[test]
fn couette_start_up_matches_the_series_solution_and_converges() {
    assert!(check("couette").passed());
}

#[test]
fn dam_break_front_is_monotone_and_bounded_and_its_volume_drift_falls_with_dx() {
    assert!(check("dam_break").passed());
}

/// With the case's shifting A = 6 (the paper's A = 2 is not stable for this flow here; see
/// cases/taylor_green.toml and docs/validation.md).
#[test]
fn taylor_green_decays_at_the_viscous_rate_and_converges() {
    assert!(check("taylor_green").passed());
}

#[test]
fn non_newtonian_channel_profiles_and_plugs_match_the_steady_solution() {
    assert!(check("non_newtonian_channel").passed());
}

/// Other yield stresses than the 0.2 G H, at both spacings: the case fits |D| at the
/// plug's edge on its unyielded side (`viscous.yield_surface`); the paper's central fit leaves
/// the plug 3 dx too narrow (docs/validation.md).
#[test]
fn plugs_of_other_yield_stresses_are_as_wide_as_the_yield_stress_makes_them() {
    let run = |sets: &[&str]| {
        let sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
        let report = validate::run("non_newtonian_channel", &out("plug"), true, &sets)
            .expect("validation runs");
        println!("{}", report.render());
        report
    };
    assert!(run(&["materials.fluid.yield_stress=0.3"]).passed());
    assert!(run(&["materials.fluid.yield_stress=0.4", "particles.dx=5e-4"]).passed());
    // The central fit: the profile still passes, the plug does not.
    let central = run(&[
        "materials.fluid.yield_stress=0.3",
        "viscous.yield_surface=central",
    ]);
    let failed: Vec<&str> = central
        .metrics
        .iter()
        .filter(|m| !m.passed)
        .map(|m| m.name.as_str())
        .collect();
    assert!(
        failed.len() == 1 && failed[0].starts_with("|plug width"),
        "{failed:?}"
    );
}

#[test]
fn two_layer_couette_matches_the_piecewise_profile_and_a_layered_tank_stays_at_rest() {
    // The fast tank (dx = 0.02 m, 1 s); at dx = 0.01 m a slowly growing mode sets in after
    // about 1.2 s (docs/validation.md, two-phase hydrostatic).
    assert!(check("two_phase").passed());
}

#[test]
fn bingham_block_stands_below_yield_slumps_past_it_and_the_slump_stops_with_a_monotone_deposit() {
    assert!(check("bingham").passed());
}

#[test]
fn piston_moves_exactly_as_eq_30_and_makes_the_simple_wave() {
    assert!(check("piston").passed());
}

#[test]
fn block_on_a_free_slip_slope_accelerates_at_g_sin_45() {
    assert!(check("free_slip_slope").passed());
}

#[test]
fn turbulent_channel_matches_the_dns_with_log_law_walls() {
    assert!(check("turbulent_channel").passed());
}

#[test]
fn k_epsilon_leaves_laminar_poiseuille_unchanged() {
    assert!(check("laminar_limit").passed());
}
