//! The simulation state a time step advances, and the numerical settings it reads. Built once
//! from a case; the time loop never reads the case file.

use crate::kernel::Quintic;
use crate::neighbours::Domain;
use crate::particles::Particles;
use crate::physics::rheology::{Rheology, ViscosityLaw};
use crate::physics::viscosity;
use crate::physics::wall_motion::WallMotion;
use crate::vector::Vector;

/// A fluid material (one phase): its density and its rheology, and optionally how both change
/// once a particle reaches the water (the saturation model, paper §2.5).
#[derive(Clone, Debug)]
pub struct Material {
    pub name: String,
    /// kg/m³ (dry value when the material saturates).
    pub density: f64,
    pub law: ViscosityLaw,
    pub saturation: Option<Saturation>,
    /// Carries k-ε turbulence (the water in the Lituya case; the slide stays laminar).
    pub turbulent: bool,
}

/// Eqs. 24–25: from the time t0 a particle first reaches the initial water level, its density
/// and rheological parameters move linearly to their saturated values over the period T; its wall
/// condition switches at t0 at once.
#[derive(Clone, Debug)]
pub struct Saturation {
    /// Initial still-water level (vertical coordinate, m).
    pub water_level: f64,
    /// Transition period T in s.
    pub period: f64,
    /// Saturated density, kg/m³.
    pub density: f64,
    /// Saturated rheology (same model as the dry one).
    pub law: ViscosityLaw,
    /// Wall condition before t0 and from t0 on.
    pub dry_wall: WallCondition,
    pub wet_wall: WallCondition,
    /// The water taken up comes in at rest, so a particle's momentum ρu is kept as its density
    /// grows (the paper is silent; false keeps the velocity, and momentum grows with the mass).
    pub conserve_momentum: bool,
}

impl Material {
    /// Density at saturation fraction s ∈ [0, 1].
    pub fn density_at(&self, s: f64) -> f64 {
        match &self.saturation {
            Some(sat) if s > 0.0 => self.density + (sat.density - self.density) * s,
            _ => self.density,
        }
    }

    /// The viscosity law at saturation fraction s ∈ [0, 1] (eq. 25 for every parameter).
    pub fn law_at(&self, s: f64) -> ViscosityLaw {
        match &self.saturation {
            Some(sat) if s > 0.0 => {
                ViscosityLaw {
                    rheology: self.law.rheology.blend(&sat.law.rheology, s).expect(
                        "dry and saturated rheologies are of one model (checked when built)",
                    ),
                    viscosity_max: {
                        let (a, b) = (self.law.viscosity_max, sat.law.viscosity_max);
                        if a.is_finite() && b.is_finite() {
                            a + (b - a) * s
                        } else {
                            a.max(b)
                        }
                    },
                }
            }
            _ => self.law,
        }
    }
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Deserialize, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum WallCondition {
    /// Zero velocity relative to the wall (Morris et al. 1997 extrapolated dummy velocity).
    NoSlip,
    /// No tangential stress: walls take no part in the viscous term.
    FreeSlip,
    /// Wall function for turbulent particles (log law above the switch y⁺, linear below; see
    /// `physics::turbulence`); no-slip for laminar ones.
    LogLaw,
}

/// A rigid wall body: its boundary condition and its prescribed motion.
#[derive(Clone, Debug)]
pub struct WallBody {
    pub name: String,
    pub condition: WallCondition,
    pub motion: WallMotion,
}

/// Numerical settings of the step (all case-overridable).
#[derive(Clone, Debug)]
pub struct Settings {
    /// Initial particle spacing in m.
    pub dx: f64,
    /// Free-surface threshold on ∇·r (1.5 in 2D).
    pub free_surface_threshold: f64,
    /// Width of the band above the threshold where shifting is tangential only (0.2).
    pub shifting_band: f64,
    /// Width of the PPE ramp above the threshold (0: off).
    pub surface_ramp: f64,
    /// Compound shifting constant A (paper eq. 11: 2).
    pub shifting_a: f64,
    /// The speed in D = A h |u| Δt: the particle's (paper) or the fastest.
    pub shifting_speed: crate::physics::shifting::ShiftSpeed,
    /// Where the floor D0 shifts.
    pub shifting_floor_region: crate::physics::shifting::FloorRegion,
    /// Compound shifting floor D0 in units of h² (paper: 0.01).
    pub shifting_d0_h2: f64,
    /// Largest shift per step, in units of dx.
    pub shifting_cap_dx: f64,
    /// Taylor corrections after the shift limited (`shifting::limit_increment`).
    pub shifting_limit_taylor: bool,
    /// Whether the shift's Taylor correction is applied to the velocity.
    pub shifting_velocity_correction: bool,
    /// Anti-clumping term of the concentration gradient: R and exponent n.
    pub shifting_tensile_r: f64,
    pub shifting_tensile_n: i32,
    pub shifting_enabled: bool,
    /// Phase (material index) not shifted normal to interfaces with other phases.
    pub shifting_interface_phase: Option<u16>,
    /// η² in units of h² in the Laplacians (0.01).
    pub eta2_h2: f64,
    /// The pair density of the pressure terms across an interface between phases.
    pub interface_density: crate::physics::interface::InterfaceDensity,
    /// Time over which a particle's distance to the interface follows its share estimate, s
    /// (0: at once; `interface::locate`).
    pub interface_relaxation_time: f64,
    /// Relaxation of the density-invariant PPE source (0: divergence-free only, as the paper).
    pub density_relaxation: f64,
    /// The p_i of the difference-form pressure gradient (`pressure_gradient::GradientReference`).
    pub gradient_reference: crate::physics::pressure_gradient::GradientReference,
    /// Floor of the time over which that source closes its error, s (0: the step).
    pub density_relaxation_time: f64,
    /// Time over which the projection removes the divergence uⁿ carries into the step, s (0:
    /// at once).
    pub divergence_relaxation_time: f64,
    /// Above this speed a fluid particle inside the fluid is reset (`physics::runaways`; 0: off).
    pub runaway_speed: f64,
    /// Kernel-gradient correction L_i on (see `physics::gradient`).
    pub kernel_correction: bool,
    /// Preconditioner of the PPE solve.
    pub ppe_preconditioner: crate::linalg::Preconditioner,
    /// Steps one multigrid hierarchy of the PPE (or of the viscous solve) serves (1: rebuilt
    /// every step).
    pub multigrid_reuse: usize,
    /// PPE relative tolerance and iteration cap.
    pub ppe_tolerance: f64,
    pub ppe_max_iterations: usize,
    /// Time-step coefficients: CFL, viscous, body force.
    pub cfl: f64,
    /// CFL coefficient of a fluid particle with no neighbour (a droplet in free flight).
    pub droplet_cfl: f64,
    pub viscous_number: f64,
    pub force_number: f64,
    pub dt_max: f64,
    /// A step below this is an instability, not a result.
    pub dt_min: f64,
    /// Steps between reorderings of the particle arrays into cell order.
    pub reorder_interval: usize,
    /// How phase viscosities are blended across interfaces.
    pub viscosity_blend: crate::physics::phases::ViscosityBlend,
    /// Viscous term: operator, explicit or implicit, and the implicit solve's tolerance.
    pub viscous_operator: viscosity::Operator,
    pub viscous_scheme: viscosity::Scheme,
    pub viscous_tolerance: f64,
    pub viscous_max_iterations: usize,
    pub viscous_preconditioner: crate::linalg::Preconditioner,
    /// Rows of the implicit solve at or below this explicit viscous number Δt Σ_j c_ij are
    /// stepped explicitly instead (0: all rows implicit).
    pub viscous_implicit_above: f64,
    /// Where |D| is fitted at the edge of a yield plateau (`physics::strain_rate`).
    pub yield_surface: crate::physics::strain_rate::YieldSurface,
    /// k-ε model constants; `None` when no material is turbulent.
    pub turbulence: Option<crate::physics::turbulence::KEpsilon>,
}

/// Everything a step reads and advances.
#[derive(Clone, Debug)]
pub struct State<const D: usize> {
    pub particles: Particles<D>,
    pub materials: Vec<Material>,
    pub walls: Vec<WallBody>,
    pub gravity: Vector<D>,
    pub domain: Domain<D>,
    pub kernel: Quintic<D>,
    pub settings: Settings,
    pub time: f64,
    pub step: u64,
    /// The time wall velocities are read at: during a step the step's end time tⁿ⁺¹ (the state
    /// the PPE and viscous terms aim for), otherwise `time`.
    pub wall_clock: f64,
    /// Fluid particles removed after leaving the domain box (splash thrown out of it).
    pub escaped: usize,
}

impl<const D: usize> State<D> {
    /// The phase index of the material called `name`.
    pub fn phase_of(&self, name: &str) -> Option<u16> {
        self.materials
            .iter()
            .position(|m| m.name == name)
            .map(|k| k as u16)
    }
    pub fn h(&self) -> f64 {
        self.kernel.h
    }
    pub fn eta2(&self) -> f64 {
        self.settings.eta2_h2 * self.kernel.h * self.kernel.h
    }
    /// Whether a step's physics reads the strain rate: a rate-dependent viscosity, the k-ε
    /// production or the stress-divergence operator. Otherwise |D| and |Ω| are outputs only.
    pub fn physics_reads_strain_rate(&self) -> bool {
        let rate_dependent =
            |law: &ViscosityLaw| !matches!(law.rheology, Rheology::Newtonian { .. });
        self.settings.turbulence.is_some()
            || self.settings.viscous_operator != viscosity::Operator::Morris
            || self.materials.iter().any(|m| {
                rate_dependent(&m.law)
                    || m.saturation
                        .as_ref()
                        .is_some_and(|s| rate_dependent(&s.law))
            })
    }
    /// Wall velocity as a D-vector (walls are defined in the x–z plane), at `wall_clock`.
    pub fn wall_velocity(&self, body: u16) -> Vector<D> {
        self.wall_velocity_at(body, self.wall_clock)
    }
    /// Wall velocity at time `t`.
    pub fn wall_velocity_at(&self, body: u16, t: f64) -> Vector<D> {
        let v = self.walls[body as usize].motion.velocity(t);
        Vector::from_fn(|k| if k < 2 { v[k] } else { 0.0 })
    }
}
