//! The columns of `steps.csv`, one row a step (docs/outputs.md).

use crate::step::StepStats;

pub const STEP_COLUMNS: [&str; 20] = [
    "time_s",
    "dt_s",
    "dt_limit",
    "ppe_iterations",
    "ppe_residual",
    "max_shift_dx",
    "strain_before",
    "strain_after",
    "min_spacing_dx",
    "max_speed_m_s",
    "viscous_iterations",
    "viscous_rows",
    "turbulence_iterations",
    "energy_J",
    "energy_viscous_J",
    "energy_projection_J",
    "energy_walls_J",
    "energy_shift_position_J",
    "energy_shift_velocity_J",
    "energy_other_J",
];

/// The row of a step that ended at `time`.
pub fn step_row(time: f64, stats: &StepStats) -> [f64; STEP_COLUMNS.len()] {
    let e = &stats.energy;
    [
        time,
        stats.dt,
        stats.limit as u8 as f64,
        stats.ppe.iterations as f64,
        stats.ppe.relative_residual,
        stats.max_shift_dx,
        stats.ppe.strain_before,
        stats.ppe.strain_after,
        stats.min_spacing_dx,
        stats.max_speed,
        stats.viscous_iterations as f64,
        stats.viscous_rows as f64,
        stats.turbulence_iterations as f64,
        e.energy,
        e.viscous,
        e.projection,
        e.walls,
        e.shift_position,
        e.shift_velocity,
        e.other,
    ]
}
