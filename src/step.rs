//! One time step of divergence-free ISPH, in the order of the paper (§2.2):
//! predictor (eq. 5), intermediate velocity (eq. 6), PPE (eqs. 7–8), correction (eq. 9),
//! centred position update (eq. 10), compound shifting (eq. 11).

use crate::linalg::SolveError;
use crate::neighbours::{Neighbours, OutsideDomain};
use crate::particles::Kind;
use crate::physics::energy::EnergyBudget;
use crate::physics::interface::{self, InterfaceDensity};
use crate::physics::pressure::{Ppe, PpeStats};
use crate::physics::timestep::{self, Limit};
use crate::physics::{
    advect, energy, free_surface, gradient, phases, runaways, saturation, shifting, strain_rate,
    turbulence, viscosity, walls,
};
use crate::state::State;
use crate::vector::{Matrix, Vector};
use std::time::Instant;

/// Scratch arrays and the neighbour structure, allocated once and reused by every step.
#[derive(Debug)]
pub struct Workspace<const D: usize> {
    pub neighbours: Neighbours<D>,
    pub correction: Vec<Matrix<D>>,
    pub position_old: Vec<Vector<D>>,
    pub velocity_old: Vec<Vector<D>>,
    pub velocity_star: Vec<Vector<D>>,
    /// u* − Δt∇p/ρ, before the walls block what enters them (for the energy budget).
    pub velocity_projected: Vec<Vector<D>>,
    /// D = ∇u + ∇uᵀ of every particle (paper eq. 18).
    pub strain_tensor: Vec<Matrix<D>>,
    /// Where no law reads |D| (`State::physics_reads_strain_rate`), a step computes D, |D| and
    /// |Ω| only for output: when it ends at or after this time (a driver's next frame; −∞, the
    /// default, every step).
    pub strain_rate_output_from: f64,
    pub viscous: viscosity::ImplicitSolve<D>,
    pub ppe: Ppe<D>,
    pub turbulence: turbulence::Solve<D>,
    /// Wall-function shear acceleration (empty without turbulence).
    pub wall_shear: Vec<Vector<D>>,
    /// Shifting displacement of every particle in this step.
    pub shifts: Vec<Vector<D>>,
    /// Its limited Taylor correction of the velocity.
    pub shift_increments: Vec<Vector<D>>,
}

impl<const D: usize> Workspace<D> {
    pub fn new(s: &State<D>) -> Result<Self, String> {
        Ok(Self {
            neighbours: Neighbours::new(s.domain, s.kernel.support())?,
            correction: Vec::new(),
            position_old: Vec::new(),
            velocity_old: Vec::new(),
            velocity_star: Vec::new(),
            velocity_projected: Vec::new(),
            strain_tensor: Vec::new(),
            strain_rate_output_from: f64::NEG_INFINITY,
            viscous: viscosity::ImplicitSolve::default(),
            ppe: Ppe::default(),
            turbulence: turbulence::Solve::default(),
            wall_shear: Vec::new(),
            shifts: Vec::new(),
            shift_increments: Vec::new(),
        })
    }
}

/// What a step did, for logs, progress and the summary.
#[derive(Clone, Copy, Debug)]
pub struct StepStats {
    pub dt: f64,
    pub limit: Limit,
    pub ppe: PpeStats,
    /// Iterations of the implicit viscous solve (0 when explicit).
    pub viscous_iterations: usize,
    /// Rows of the implicit viscous solve (0 when explicit; see `viscous.implicit_above`).
    pub viscous_rows: usize,
    /// Iterations of the k and ε solves (0 without turbulence).
    pub turbulence_iterations: usize,
    pub max_shift_dx: f64,
    /// The closest two fluid particles at r*, in units of dx: near 1 while the particles stay
    /// ordered, it falls when they pair up or clump.
    pub min_spacing_dx: f64,
    /// The fastest fluid particle at the start of the step (the speed the CFL limit saw), m/s.
    pub max_speed: f64,
    /// Runaway particles whose velocity was reset at the end of the step (`physics::runaways`).
    pub runaway_resets: usize,
    /// Whether the list at rⁿ⁺¹ needed a new scan instead of the kept pairs of the scan at r*.
    pub neighbours_rescanned: bool,
    pub pairs: usize,
    /// The fluid's mechanical energy at the end of the step and what each stage changed it by.
    pub energy: EnergyBudget,
    pub seconds: StageSeconds,
}

/// Wall-clock seconds spent in a step and in each of its stages; the stages sum to `total`
/// up to the bookkeeping between them (escape checks, reordering, predictor, checks), except
/// that the k and ε solves run beside the viscous and pressure stages, so with turbulence the
/// stages add up to more than `total`.
#[derive(Clone, Copy, Debug, Default, serde::Serialize, serde::Deserialize)]
pub struct StageSeconds {
    pub total: f64,
    /// The neighbour-list rebuild at r* and, for shifting, its refresh at rⁿ⁺¹.
    pub neighbours: f64,
    /// Free surface, gradient correction, strain rate, rheology and phase smoothing at r*.
    pub kernel_sums: f64,
    /// k-ε update and wall functions (the k and ε solves overlap `viscous` and `pressure`).
    pub turbulence: f64,
    /// Intermediate velocity, explicit or implicit.
    pub viscous: f64,
    /// PPE assembly, solve and velocity correction.
    pub pressure: f64,
    /// The BiCGSTAB solve alone (a part of `pressure`).
    pub ppe_solve: f64,
    /// Position update, ∇·r and ∇u at rⁿ⁺¹, shifting and its Taylor corrections.
    pub shifting: f64,
}

impl StageSeconds {
    /// Adds another step's times.
    pub fn add(&mut self, o: &StageSeconds) {
        self.total += o.total;
        self.neighbours += o.neighbours;
        self.kernel_sums += o.kernel_sums;
        self.turbulence += o.turbulence;
        self.viscous += o.viscous;
        self.pressure += o.pressure;
        self.ppe_solve += o.ppe_solve;
        self.shifting += o.shifting;
    }
}

/// Wall time since the last lap.
struct Laps(Instant);

impl Laps {
    fn lap(&mut self) -> f64 {
        let now = Instant::now();
        let s = (now - self.0).as_secs_f64();
        self.0 = now;
        s
    }
}

#[derive(Debug, thiserror::Error)]
pub enum StepError {
    #[error("step {step} at t = {time:.6} s: {cause}")]
    OutsideDomain {
        step: u64,
        time: f64,
        cause: OutsideDomain,
    },
    #[error("step {step} at t = {time:.6} s: implicit viscous solve failed: {cause}")]
    Viscous {
        step: u64,
        time: f64,
        cause: SolveError,
    },
    #[error("step {step} at t = {time:.6} s: k-ε solve failed: {cause}")]
    Turbulence {
        step: u64,
        time: f64,
        cause: SolveError,
    },
    #[error("step {step} at t = {time:.6} s: pressure Poisson equation failed: {cause}")]
    Pressure {
        step: u64,
        time: f64,
        cause: SolveError,
    },
    #[error(
        "step {step} at t = {time:.6} s: time step {dt:.3e} s fell below the floor {floor:.3e} s (limited by {limit:?})"
    )]
    TimeStepCollapse {
        step: u64,
        time: f64,
        dt: f64,
        floor: f64,
        limit: Limit,
    },
    #[error(
        "step {step} at t = {time:.6} s: {escaped} fluid particles have left the domain box, more than {max_percent} % of the fluid: the flow is unstable or the domain too small"
    )]
    Escaped {
        step: u64,
        time: f64,
        escaped: usize,
        max_percent: f64,
    },
    #[error(
        "step {step} at t = {time:.6} s: the kinetic energy jumped from {before:.3e} to {after:.3e} J/m in one step (more than {ENERGY_JUMP}×, and above {ENERGY_FLOOR} of the case's energy scale); fastest particle {index} (id {id}) at {speed:.3e} m/s"
    )]
    EnergyJump {
        step: u64,
        time: f64,
        before: f64,
        after: f64,
        index: usize,
        id: u32,
        speed: f64,
    },
    #[error("step {step} at t = {time:.6} s: non-finite {field} at particle {index} (id {id})")]
    NonFinite {
        step: u64,
        time: f64,
        field: &'static str,
        index: usize,
        id: u32,
    },
}

/// A step that multiplies the fluid's kinetic energy by more than this is a blow-up...
pub const ENERGY_JUMP: f64 = 100.0;
/// ...once the energy exceeds this share of the energy scale Σm(|g|H + U_wall²) + E_k⁰ (so
/// that the start from rest, where any growth is a large ratio, is not flagged).
pub const ENERGY_FLOOR: f64 = 0.1;

/// Fails the step if the kinetic energy jumped by `ENERGY_JUMP` above the floor.
fn check_energy<const D: usize>(s: &State<D>, before: f64) -> Result<(), StepError> {
    let p = &s.particles;
    let after = energy::kinetic(p, &p.velocity);
    if after <= ENERGY_JUMP * before {
        return Ok(());
    }
    let height = (0..D)
        .map(|k| s.domain.max[k] - s.domain.min[k])
        .fold(0.0, f64::max);
    let wall_speed = (0..s.walls.len())
        .map(|b| s.wall_velocity(b as u16).norm())
        .fold(0.0, f64::max);
    let mass: f64 = (0..p.len())
        .filter(|&i| p.kind[i] == Kind::Fluid)
        .map(|i| p.mass(i))
        .sum();
    let scale = mass * (s.gravity.norm() * height + wall_speed * wall_speed) + before;
    if after <= ENERGY_FLOOR * scale {
        return Ok(());
    }
    let (index, speed) = (0..p.len())
        .filter(|&i| p.kind[i] == Kind::Fluid)
        .map(|i| (i, p.velocity[i].norm()))
        .fold((0, 0.0), |a, b| if b.1 > a.1 { b } else { a });
    Err(StepError::EnergyJump {
        step: s.step,
        time: s.time,
        before,
        after,
        index,
        id: p.id[index],
        speed,
    })
}

/// Above this share of the fluid, particles leaving the domain stop the run.
pub const MAX_ESCAPED_FRACTION: f64 = 0.05;

/// Removes fluid particles outside the domain box now or after a predictor step of `dt`: a
/// splash particle thrown out of the domain is dropped (and counted in `State::escaped`) rather
/// than ending the run, unless more than `MAX_ESCAPED_FRACTION` of the fluid has gone.
fn remove_escaped<const D: usize>(s: &mut State<D>, dt: f64) -> Result<(), StepError> {
    let p = &s.particles;
    let stays = |i: usize| {
        p.kind[i] != Kind::Fluid || {
            let mut ahead = p.position[i] + p.velocity[i] * dt;
            s.domain.wrap(&mut ahead);
            s.domain.contains(&p.position[i]) && s.domain.contains(&ahead)
        }
    };
    // The usual case, nobody leaves, allocates nothing.
    if (0..p.len()).all(stays) {
        return Ok(());
    }
    let keep: Vec<u32> = (0..p.len() as u32).filter(|&i| stays(i as usize)).collect();
    s.escaped += p.len() - keep.len();
    s.particles.permute(&keep);
    let fluid = s.particles.count(Kind::Fluid) + s.escaped;
    if s.escaped as f64 > MAX_ESCAPED_FRACTION * fluid as f64 {
        return Err(StepError::Escaped {
            step: s.step,
            time: s.time,
            escaped: s.escaped,
            max_percent: 100.0 * MAX_ESCAPED_FRACTION,
        });
    }
    Ok(())
}

/// Stores particles in cell order, so that neighbours are close in memory.
/// Whether a time made of summed steps has reached a mark (a frame, a probe sample, a
/// checkpoint), within their rounding. The step and the run loop must agree on it: a step
/// computes the strain rate for the frame the loop then writes.
pub fn reaches(time: f64, mark: f64) -> bool {
    time >= mark - 1e-12
}

pub fn reorder<const D: usize>(s: &mut State<D>, ws: &mut Workspace<D>) -> Result<(), StepError> {
    let (step, time) = (s.step, s.time);
    let outside = |cause| StepError::OutsideDomain { step, time, cause };
    let p = &mut s.particles;
    ws.neighbours
        .rebuild(&p.position, &p.kind, &s.kernel)
        .map_err(outside)?;
    let order = ws.neighbours.cell_order().to_vec();
    p.permute(&order);
    // The pair list refers to the old order.
    ws.neighbours
        .rebuild(&p.position, &p.kind, &s.kernel)
        .map_err(outside)?;
    Ok(())
}

/// The step toward a target `remaining` seconds away, given the step the limits allow: the
/// target in one step if it is that close, in two equal steps if it is within two, so the run
/// never ends on a sliver. A sliver (10⁻⁷ s after steps of 3 × 10⁻⁴ s, as the Lituya case
/// restarted to 2.75 s produced) multiplies the velocity the density-invariant source imposes
/// by the ratio of the two steps and throws the fluid.
pub fn landing_step(allowed: f64, remaining: f64) -> f64 {
    if remaining <= allowed {
        remaining
    } else if remaining < 2.0 * allowed {
        0.5 * remaining
    } else {
        allowed
    }
}

/// Advances the state by one step of at most `max_dt` (used to land on the end time).
pub fn step<const D: usize>(
    s: &mut State<D>,
    ws: &mut Workspace<D>,
    max_dt: f64,
) -> Result<StepStats, StepError> {
    let started = Instant::now();
    let (step_no, time) = (s.step, s.time);
    let outside = |cause| StepError::OutsideDomain {
        step: step_no,
        time,
        cause,
    };
    // The energy budget starts before particles leave or saturate, which `other` then counts.
    let energy_start = energy::kinetic(&s.particles, &s.particles.velocity)
        + energy::potential(&s.particles, &s.particles.position, s.gravity);
    remove_escaped(s, 0.0)?;
    if s.settings.reorder_interval > 0 && s.step % s.settings.reorder_interval as u64 == 0 {
        reorder(s, ws)?;
    }
    // Saturation clocks and densities on rⁿ (§2.5).
    saturation::update(s);
    let timestep::TimeStep {
        mut dt,
        limit,
        max_speed,
    } = timestep::choose(s, Some(&ws.neighbours.pairs));
    if dt < s.settings.dt_min {
        return Err(StepError::TimeStepCollapse {
            step: step_no,
            time,
            dt,
            floor: s.settings.dt_min,
            limit,
        });
    }
    dt = landing_step(dt, max_dt);
    remove_escaped(s, dt)?;
    // Wall velocities within the step are those at its end, the state the projection aims for.
    s.wall_clock = s.time + dt;
    walls::impose_velocity(s);
    ws.position_old.clone_from(&s.particles.position);
    ws.velocity_old.clone_from(&s.particles.velocity);

    // Predictor r* (eq. 5); walls move with their prescribed velocity.
    advect::predictor(&mut s.particles, &s.domain, dt);
    walls::move_bodies(s, dt);

    // Kernel sums at r*: neighbours, free surface, gradient correction.
    let mut seconds = StageSeconds::default();
    let mut laps = Laps(Instant::now());
    let p = &mut s.particles;
    ws.neighbours
        .rebuild(&p.position, &p.kind, &s.kernel)
        .map_err(outside)?;
    seconds.neighbours = laps.lap();
    let min_spacing_dx = ws.neighbours.pairs.closest(|i| p.kind[i] == Kind::Fluid) / s.settings.dx;
    // The free surface (paper §2.2) with the correction matrices: ∇·r and L_i share a pass.
    let pairs = &ws.neighbours.pairs;
    free_surface::flag_dry_walls(p, pairs, s.settings.dx);
    gradient::position_sums(p, pairs, s.settings.kernel_correction, &mut ws.correction);
    free_surface::flag_fluid_surface(p, pairs, s.settings.free_surface_threshold);

    // Rheology and phases: |D| (eqs. 17–19), µ(|D|) (§2.4), ρ̃ and µ̃ (eqs. 27–28).
    if s.physics_reads_strain_rate() || reaches(s.time + dt, ws.strain_rate_output_from) {
        strain_rate::compute(s, &ws.neighbours.pairs, &mut ws.strain_tensor);
    }
    phases::smooth(s, &ws.neighbours.pairs);
    if s.settings.interface_density == InterfaceDensity::Sharp {
        interface::locate(s, &ws.neighbours.pairs, dt);
    }
    seconds.kernel_sums = laps.lap();
    // Turbulence (eqs. 12–14): ν_T of step n joins µ̃ and the wall-function shear is set; k and
    // ε then advance while the intermediate velocity (eq. 6) and the projection (eqs. 7–9) are
    // computed, which read neither.
    turbulence::prepare(
        s,
        &ws.neighbours.pairs,
        &mut ws.wall_shear,
        &mut ws.turbulence,
    );
    seconds.turbulence = laps.lap();
    let advance = s.settings.turbulence.map(|model| turbulence::Advance {
        model,
        dt,
        eta2: s.eta2(),
        tolerance: s.settings.viscous_tolerance,
        max_iterations: s.settings.viscous_max_iterations,
    });
    let ppe_rebuilds_hierarchy = ws.ppe.will_rebuild_hierarchy(s.settings.multigrid_reuse);
    let pairs = &ws.neighbours.pairs;
    let k_epsilon = &mut ws.turbulence;
    let ((k_epsilon_result, k_epsilon_seconds), flow) = rayon::join(
        || {
            let started = Instant::now();
            let result = advance.map_or(Ok(0), |a| k_epsilon.advance(pairs, &a));
            (result, started.elapsed().as_secs_f64())
        },
        || -> Result<_, StepError> {
            let mut laps = Laps(Instant::now());
            let viscous = viscosity::predict(
                s,
                &viscosity::Inputs {
                    pairs,
                    correction: &ws.correction,
                    strain_tensor: &ws.strain_tensor,
                    wall_shear: &ws.wall_shear,
                    ppe_rebuilds_hierarchy,
                },
                dt,
                &mut ws.velocity_star,
                &mut ws.viscous,
            )
            .map_err(|cause| StepError::Viscous {
                step: step_no,
                time,
                cause,
            })?;
            let viscous_seconds = laps.lap();
            let ppe = ws
                .ppe
                .project(s, pairs, &ws.correction, &ws.velocity_star, dt)
                .map_err(|cause| StepError::Pressure {
                    step: step_no,
                    time,
                    cause,
                })?;
            Ok((viscous, ppe, viscous_seconds, laps.lap()))
        },
    );
    let turbulence_iterations = k_epsilon_result.map_err(|cause| StepError::Turbulence {
        step: step_no,
        time,
        cause,
    })?;
    let (viscous, ppe, viscous_seconds, pressure_seconds) = flow?;
    if advance.is_some() {
        turbulence::finish(s, &mut ws.turbulence);
    }
    seconds.turbulence += k_epsilon_seconds;
    seconds.viscous = viscous_seconds;
    seconds.pressure = pressure_seconds;
    seconds.ppe_solve = ppe.solve_seconds;
    laps.lap();

    ws.velocity_projected.clone_from(&s.particles.velocity);
    walls::block_penetrating_velocities(s, &ws.neighbours.pairs);

    // Centred position update (eq. 10).
    advect::centred(
        &mut s.particles,
        &s.domain,
        &ws.position_old,
        &ws.velocity_old,
        dt,
    );

    // Energy budget of the step so far (`physics::energy`): the work of each velocity change.
    let velocities = energy::StepVelocities {
        old: &ws.velocity_old,
        star: &ws.velocity_star,
        projected: &ws.velocity_projected,
        new: &s.particles.velocity,
    };
    let (viscous_work, projection_work, wall_work) =
        energy::step_work(&s.particles, &velocities, s.gravity, dt);
    let mut budget = EnergyBudget {
        viscous: viscous_work,
        projection: projection_work,
        walls: wall_work,
        ..EnergyBudget::default()
    };
    let kinetic_unshifted = energy::kinetic(&s.particles, &s.particles.velocity);

    // Compound shifting (eq. 11) at rⁿ⁺¹ with a Taylor correction of the velocity.
    let mut max_shift_dx = 0.0;
    let mut neighbours_rescanned = false;
    if s.settings.shifting_enabled {
        let p = &mut s.particles;
        seconds.shifting = laps.lap();
        neighbours_rescanned = !ws
            .neighbours
            .refresh(&p.position, &p.kind, &s.kernel)
            .map_err(outside)?;
        seconds.neighbours += laps.lap();
        let pairs = &ws.neighbours.pairs;
        gradient::position_sums(p, pairs, s.settings.kernel_correction, &mut ws.correction);
        max_shift_dx = shifting::apply(
            s,
            pairs,
            &ws.correction,
            dt,
            &mut ws.shifts,
            &mut ws.shift_increments,
        )
        .max_shift_dx;
        turbulence::shift(s, pairs, &ws.correction, &ws.shifts);
    }
    seconds.shifting += laps.lap();
    let p = &s.particles;
    if s.settings.shifting_enabled {
        budget.shift_position = energy::potential(p, &ws.shifts, s.gravity);
        budget.shift_velocity = energy::kinetic(p, &p.velocity) - kinetic_unshifted;
    }
    // Beyond the paper, off unless the case sets `solver.runaway_speed`: at the end of the step,
    // so that the next step's CFL limit does not see a particle the projection threw.
    let runaway_resets = runaways::reset(s, &ws.neighbours.pairs);
    let p = &s.particles;
    budget.energy = energy::kinetic(p, &p.velocity) + energy::potential(p, &p.position, s.gravity);
    // `other` is still 0 here, so `change` sums the stages measured above.
    budget.other = budget.energy - energy_start - budget.change();

    check_finite(s)?;
    check_energy(s, energy::kinetic(&s.particles, &ws.velocity_old))?;
    s.time += dt;
    s.wall_clock = s.time;
    s.step += 1;
    Ok(StepStats {
        dt,
        limit,
        ppe,
        viscous_iterations: viscous.iterations,
        viscous_rows: viscous.rows,
        turbulence_iterations,
        max_shift_dx,
        min_spacing_dx,
        max_speed,
        runaway_resets,
        neighbours_rescanned,
        pairs: ws.neighbours.pairs.pair_count(),
        energy: budget,
        seconds: StageSeconds {
            total: started.elapsed().as_secs_f64(),
            ..seconds
        },
    })
}

fn check_finite<const D: usize>(s: &State<D>) -> Result<(), StepError> {
    let p = &s.particles;
    for i in 0..p.len() {
        if p.kind[i] != Kind::Fluid {
            continue;
        }
        let field = if !p.position[i].is_finite() {
            "position"
        } else if !p.velocity[i].is_finite() {
            "velocity"
        } else if !p.pressure[i].is_finite() {
            "pressure"
        } else if !(p.turbulent_energy[i].is_finite() && p.dissipation[i].is_finite()) {
            "k or ε"
        } else {
            continue;
        };
        return Err(StepError::NonFinite {
            step: s.step,
            time: s.time,
            field,
            index: i,
            id: p.id[i],
        });
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn pool() -> State<2> {
        let text = r#"
            name = "pool"
            [particles]
            dx = 0.05
            [time]
            end = 1.0
            [materials.water]
            density = 1000.0
            viscosity = 1.0e-3
            [[fluid]]
            material = "water"
            shape = "rectangle"
            min = [0.0, 0.0]
            max = [0.5, 0.5]
            [[wall]]
            name = "tank"
            points = [[0.0, 1.0], [0.0, 0.0], [1.0, 0.0], [1.0, 1.0]]
            fluid_side = "left"
        "#;
        crate::case::build(&crate::case::parse(text, "pool", &[]).unwrap())
            .unwrap()
            .0
    }

    #[test]
    fn the_last_two_steps_share_the_remaining_time() {
        assert_eq!(landing_step(0.01, 0.5), 0.01);
        assert_eq!(landing_step(0.01, 0.004), 0.004);
        // 0.0100001 s left: two steps of 0.00500005 s, not 0.01 s and 10⁻⁷ s.
        let first = landing_step(0.01, 0.0100001);
        assert!((first - 0.00500005).abs() < 1e-15);
        let rest = 0.0100001 - first;
        assert_eq!(landing_step(0.01, rest), rest);
    }

    #[test]
    fn a_kinetic_energy_jump_is_caught_and_names_the_fastest_particle() {
        let mut s = pool();
        let fluid: Vec<usize> = (0..s.particles.len())
            .filter(|&i| s.particles.kind[i] == Kind::Fluid)
            .collect();
        for &i in &fluid {
            s.particles.velocity[i] = Vector([1.0, 0.0]);
        }
        let fast = fluid[7];
        s.particles.velocity[fast] = Vector([30.0, 0.0]);
        let now = energy::kinetic(&s.particles, &s.particles.velocity);
        // A 1000-fold jump in one step: caught.
        match check_energy(&s, now / 1000.0) {
            Err(StepError::EnergyJump { index, .. }) => assert_eq!(index, fast),
            other => panic!("not caught: {other:?}"),
        }
        // Doubling is flow, not a blow-up.
        assert!(check_energy(&s, now / 2.0).is_ok());
        // Growth from rest, while the energy is still small against M g H: not flagged.
        for &i in &fluid {
            s.particles.velocity[i] = Vector([1e-3, 0.0]);
        }
        assert!(check_energy(&s, 1e-12).is_ok());
    }
}
