//! The case file: plain serde data, every key documented in `docs/case-format.md`.
//! Unknown keys are errors everywhere (`deny_unknown_fields`).

use crate::physics::phases::ViscosityBlend;
use crate::physics::strain_rate::YieldSurface;
use crate::physics::viscosity::{Operator, Scheme};
use crate::state::WallCondition;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

use super::defaults;

#[derive(Clone, Debug, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct Case {
    /// Short identifier, used in outputs.
    pub name: String,
    #[serde(default)]
    pub description: String,
    pub particles: ParticleSettings,
    pub time: TimeSettings,
    #[serde(default)]
    pub physics: PhysicsSettings,
    #[serde(default)]
    pub domain: Option<DomainSettings>,
    #[serde(default)]
    pub solver: SolverSettings,
    #[serde(default)]
    pub viscous: ViscousSettings,
    #[serde(default)]
    pub shifting: ShiftingSettings,
    #[serde(default)]
    pub free_surface: FreeSurfaceSettings,
    /// k-ε constants and initial values, for materials with `turbulent = true`.
    #[serde(default)]
    pub turbulence: crate::physics::turbulence::KEpsilon,
    pub materials: BTreeMap<String, MaterialSpec>,
    #[serde(default)]
    pub fluid: Vec<FluidBlock>,
    #[serde(default)]
    pub wall: Vec<WallSpec>,
    #[serde(default)]
    pub output: OutputSettings,
    #[serde(default)]
    pub probe: Vec<ProbeSpec>,
}

#[derive(Clone, Debug, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct ParticleSettings {
    /// Initial particle spacing dx in m.
    pub dx: f64,
    /// Smoothing length over spacing, h/dx (paper: 1.3).
    #[serde(default = "defaults::smoothing_ratio")]
    pub smoothing_ratio: f64,
    /// Steps between re-sorting the particle arrays into cell order.
    #[serde(default = "defaults::reorder_interval")]
    pub reorder_interval: usize,
}

#[derive(Clone, Debug, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct TimeSettings {
    /// Simulated end time in s.
    pub end: f64,
    #[serde(default = "defaults::cfl")]
    pub cfl: f64,
    /// The CFL coefficient of a droplet in free flight (no neighbour within the kernel
    /// support); unset, `cfl` (the paper's rule).
    #[serde(default)]
    pub droplet_cfl: Option<f64>,
    #[serde(default = "defaults::viscous_number")]
    pub viscous_number: f64,
    #[serde(default = "defaults::force_number")]
    pub force_number: f64,
    /// Largest time step in s.
    #[serde(default = "defaults::dt_max")]
    pub dt_max: f64,
    /// A step smaller than this stops the run as unstable, in s.
    #[serde(default = "defaults::dt_min")]
    pub dt_min: f64,
}

#[derive(Clone, Debug, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct PhysicsSettings {
    /// Body force per unit mass in m/s² (gravity, or a driving force).
    #[serde(default = "defaults::gravity")]
    pub gravity: [f64; 2],
}

impl Default for PhysicsSettings {
    fn default() -> Self {
        Self {
            gravity: defaults::gravity(),
        }
    }
}

#[derive(Clone, Debug, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct DomainSettings {
    pub min: [f64; 2],
    pub max: [f64; 2],
    #[serde(default)]
    pub periodic: [bool; 2],
}

#[derive(Clone, Debug, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct SolverSettings {
    /// Relative residual ‖b − Ax‖/‖b‖ at which the PPE is solved.
    #[serde(default = "defaults::tolerance")]
    pub tolerance: f64,
    #[serde(default = "defaults::max_iterations")]
    pub max_iterations: usize,
    /// The pair density of the PPE and the pressure gradient across an interface between
    /// phases: `smoothed` (from the colour-smoothed ρ̃) or `sharp` (`physics::interface`).
    #[serde(default)]
    pub interface_density: crate::physics::interface::InterfaceDensity,
    /// With `sharp`: the time over which a particle's distance to the interface follows the
    /// estimate from its share of its own phase, s (0: at once).
    #[serde(default)]
    pub interface_relaxation_time: f64,
    /// Relaxation of a density-invariant PPE source, per step (0: off, the paper's
    /// divergence-free projection).
    #[serde(default)]
    pub density_relaxation: f64,
    /// Shortest time over which the density-invariant source closes its error, s: a step
    /// shorter than this closes the same share as a step this long, so the velocity the source
    /// imposes stays bounded as Δt falls (0: every step closes `density_relaxation` of it).
    #[serde(default)]
    pub density_relaxation_time: f64,
    /// Time over which the projection removes the divergence the velocity uⁿ already has at the
    /// new positions, s: each step removes the share Δt/τ of it (all of it when Δt ≥ τ), and all
    /// of the divergence the step itself adds (0: all of it every step, the paper's scheme).
    #[serde(default)]
    pub divergence_relaxation_time: f64,
    /// The p_i subtracted in the difference-form pressure gradient: `clipped` to the range
    /// of the neighbours' pressures (default) or `own` (the paper's eq. 9).
    #[serde(default)]
    pub gradient_reference: crate::physics::pressure_gradient::GradientReference,
    /// Speed, m/s, above which a fluid particle inside the fluid is taken for a numerical
    /// runaway and given its neighbours' mean velocity (`physics::runaways`; 0: off).
    #[serde(default)]
    pub runaway_speed: f64,
    /// Kernel-gradient correction L_i (Bonet & Lok 1999) in gradients, divergences and the
    /// PPE's consistency term; off, the plain kernel gradient, as Lind et al. (2012) and
    /// Xenakis et al. (2017) use.
    #[serde(default = "defaults::yes")]
    pub kernel_correction: bool,
    /// Preconditioner of the PPE's BiCGSTAB: `jacobi` or `amg` (smoothed-aggregation multigrid).
    #[serde(default = "defaults::ppe_preconditioner")]
    pub preconditioner: crate::linalg::Preconditioner,
    /// Consecutive steps one multigrid hierarchy serves the PPE (1: rebuilt every step).
    #[serde(default = "defaults::multigrid_reuse")]
    pub multigrid_reuse: usize,
}

impl Default for SolverSettings {
    fn default() -> Self {
        Self {
            tolerance: defaults::tolerance(),
            max_iterations: defaults::max_iterations(),
            interface_density: Default::default(),
            interface_relaxation_time: 0.0,
            density_relaxation: 0.0,
            density_relaxation_time: 0.0,
            divergence_relaxation_time: 0.0,
            gradient_reference: Default::default(),
            runaway_speed: 0.0,
            kernel_correction: true,
            preconditioner: defaults::ppe_preconditioner(),
            multigrid_reuse: defaults::multigrid_reuse(),
        }
    }
}

/// The viscous term (see `physics::viscosity`).
#[derive(Clone, Debug, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct ViscousSettings {
    #[serde(default = "defaults::viscous_operator")]
    pub operator: Operator,
    #[serde(default = "defaults::viscous_scheme")]
    pub scheme: Scheme,
    /// Relative residual of the implicit solve.
    #[serde(default = "defaults::viscous_tolerance")]
    pub tolerance: f64,
    #[serde(default = "defaults::max_iterations")]
    pub max_iterations: usize,
    /// Blend of phase viscosities across interfaces: paper eq. 28 (arithmetic), harmonic or own.
    #[serde(default = "defaults::viscosity_blend")]
    pub blend: ViscosityBlend,
    /// Preconditioner of the implicit solve.
    #[serde(default)]
    pub preconditioner: crate::linalg::Preconditioner,
    /// Rows whose explicit viscous number Δt Σ_j c_ij is at most this are stepped explicitly
    /// by the implicit scheme (0: every row implicit).
    #[serde(default)]
    pub implicit_above: f64,
    /// Where |D| is fitted at a yield plateau's edge: over the whole support or its unyielded half.
    #[serde(default)]
    pub yield_surface: YieldSurface,
}

impl Default for ViscousSettings {
    fn default() -> Self {
        Self {
            blend: defaults::viscosity_blend(),
            preconditioner: Default::default(),
            operator: defaults::viscous_operator(),
            scheme: defaults::viscous_scheme(),
            tolerance: defaults::viscous_tolerance(),
            max_iterations: defaults::max_iterations(),
            implicit_above: 0.0,
            yield_surface: Default::default(),
        }
    }
}

#[derive(Clone, Debug, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct ShiftingSettings {
    #[serde(default = "defaults::yes")]
    pub enabled: bool,
    /// A in D = A h |u| Δt (paper eq. 11: 2).
    #[serde(default = "defaults::shifting_a")]
    pub a: f64,
    /// |u| in D: `particle` (paper eq. 11) or `fastest` (the fastest fluid particle's speed).
    #[serde(default)]
    pub speed: crate::physics::shifting::ShiftSpeed,
    /// D0 in units of h² (paper: 0.01).
    #[serde(default = "defaults::shifting_d0")]
    pub d0: f64,
    /// Where the floor D0 shifts: `everywhere` (paper eq. 11) or `interior`.
    #[serde(default)]
    pub floor_region: crate::physics::shifting::FloorRegion,
    /// Largest shift per step in units of dx.
    #[serde(default = "defaults::shifting_cap")]
    pub cap: f64,
    /// Limit the Taylor corrections after the shift so that they create no new extremum
    /// (`shifting::limit_increment`); off, the paper's plain linear correction.
    #[serde(default)]
    pub limit_taylor: bool,
    /// Correct the velocity for the shift, u += δr·∇u (the Taylor correction, default); off,
    /// a particle keeps its velocity as it is shifted (k and ε are corrected either way).
    #[serde(default = "defaults::yes")]
    pub velocity_correction: bool,
    /// Anti-clumping coefficient R and exponent n of the concentration gradient.
    #[serde(default = "defaults::tensile_r")]
    pub tensile_r: f64,
    #[serde(default = "defaults::tensile_n")]
    pub tensile_n: i32,
    /// Band above the free-surface threshold (in ∇·r) with tangential-only shifting.
    #[serde(default = "defaults::band")]
    pub band: f64,
    /// Material whose particles are not shifted normal to an interface with another phase
    /// (paper §2.6, after Mokos et al. 2017); none by default.
    #[serde(default)]
    pub interface_phase: Option<String>,
}

impl Default for ShiftingSettings {
    fn default() -> Self {
        Self {
            enabled: true,
            a: defaults::shifting_a(),
            speed: Default::default(),
            d0: defaults::shifting_d0(),
            floor_region: Default::default(),
            cap: defaults::shifting_cap(),
            limit_taylor: false,
            velocity_correction: true,
            tensile_r: defaults::tensile_r(),
            tensile_n: defaults::tensile_n(),
            band: defaults::band(),
            interface_phase: None,
        }
    }
}

#[derive(Clone, Debug, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct FreeSurfaceSettings {
    /// Threshold on ∇·r below which a particle is on the free surface (2D: 1.5).
    #[serde(default = "defaults::fs_threshold")]
    pub threshold: f64,
    /// Width in ∇·r above the threshold of the PPE ramp (method-notes 16b); 0 turns it off.
    #[serde(default)]
    pub ramp: f64,
}

impl Default for FreeSurfaceSettings {
    fn default() -> Self {
        Self {
            threshold: defaults::fs_threshold(),
            ramp: 0.0,
        }
    }
}

#[derive(Clone, Debug, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct MaterialSpec {
    /// kg/m³
    pub density: f64,
    /// µ in Pa·s (Newtonian, Bingham µ_B) or the consistency K in Pa·sᴺ (power law,
    /// Herschel–Bulkley, Papanastasiou).
    pub viscosity: f64,
    #[serde(default)]
    pub rheology: RheologyKind,
    /// τ_y in Pa (Bingham, Herschel–Bulkley, Papanastasiou).
    pub yield_stress: Option<f64>,
    /// N (power law, Herschel–Bulkley, Papanastasiou).
    pub exponent: Option<f64>,
    /// Carries k-ε turbulence (see `[turbulence]`).
    #[serde(default)]
    pub turbulent: bool,
    /// Plateau ratio α of the bilinear models (paper eq. 22: order 100).
    pub alpha: Option<f64>,
    /// Papanastasiou growth m in s.
    pub growth: Option<f64>,
    /// Viscosity cap in Pa·s.
    pub viscosity_max: Option<f64>,
    pub saturation: Option<SaturationSpec>,
}

#[derive(Clone, Copy, Debug, Default, Deserialize, Serialize, PartialEq, Eq)]
#[serde(rename_all = "snake_case")]
pub enum RheologyKind {
    #[default]
    Newtonian,
    PowerLaw,
    Bingham,
    HerschelBulkley,
    Papanastasiou,
}

/// Saturated values (paper Table 2) and the transition of eq. 25.
#[derive(Clone, Debug, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct SaturationSpec {
    /// Initial still-water level, m (vertical coordinate).
    pub water_level: f64,
    /// Transition period T, s.
    pub period: f64,
    pub density: f64,
    pub viscosity: f64,
    pub yield_stress: Option<f64>,
    pub exponent: Option<f64>,
    #[serde(default = "defaults::free_slip")]
    pub dry_wall: WallCondition,
    #[serde(default = "defaults::no_slip")]
    pub wet_wall: WallCondition,
    /// The water taken up comes in at rest: ρu is kept as ρ grows (false: u is kept).
    #[serde(default)]
    pub conserve_momentum: bool,
}

/// A geometric region, resolved from a fluid block's keys.
#[derive(Clone, Debug, PartialEq)]
pub enum Shape {
    /// Axis-aligned rectangle.
    Rectangle { min: [f64; 2], max: [f64; 2] },
    /// Simple polygon, vertices in order.
    Polygon { vertices: Vec<[f64; 2]> },
    /// Circular segment: the region between the chord `start`→`end` and a circular arc bulging
    /// `thickness` to the left of the chord (the landslide on its slope).
    CircularSegment {
        start: [f64; 2],
        end: [f64; 2],
        thickness: f64,
    },
}

#[derive(Clone, Copy, Debug, Deserialize, Serialize, PartialEq, Eq)]
#[serde(rename_all = "snake_case")]
pub enum ShapeKind {
    Rectangle,
    Polygon,
    CircularSegment,
}

/// A block of fluid: a material filling a shape on the particle lattice. The keys a shape
/// needs: rectangle `min`, `max`; polygon `vertices`; circular_segment `start`, `end`,
/// `thickness`.
#[derive(Clone, Debug, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct FluidBlock {
    pub material: String,
    pub shape: ShapeKind,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub min: Option<[f64; 2]>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max: Option<[f64; 2]>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub vertices: Option<Vec<[f64; 2]>>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub start: Option<[f64; 2]>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub end: Option<[f64; 2]>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub thickness: Option<f64>,
    #[serde(default)]
    pub velocity: Option<VelocityField>,
}

impl FluidBlock {
    /// The shape, or a message naming the missing or misplaced keys.
    pub fn shape(&self) -> Result<Shape, String> {
        let present = [
            ("min", self.min.is_some()),
            ("max", self.max.is_some()),
            ("vertices", self.vertices.is_some()),
            ("start", self.start.is_some()),
            ("end", self.end.is_some()),
            ("thickness", self.thickness.is_some()),
        ];
        let needed: &[&str] = match self.shape {
            ShapeKind::Rectangle => &["min", "max"],
            ShapeKind::Polygon => &["vertices"],
            ShapeKind::CircularSegment => &["start", "end", "thickness"],
        };
        let missing: Vec<&str> = needed
            .iter()
            .copied()
            .filter(|k| !present.iter().any(|(n, p)| n == k && *p))
            .collect();
        let extra: Vec<&str> = present
            .iter()
            .filter(|(n, p)| *p && !needed.contains(n))
            .map(|(n, _)| *n)
            .collect();
        if !missing.is_empty() || !extra.is_empty() {
            return Err(format!(
                "shape '{:?}' needs keys {:?}{}{}",
                self.shape,
                needed,
                if missing.is_empty() {
                    String::new()
                } else {
                    format!("; missing {missing:?}")
                },
                if extra.is_empty() {
                    String::new()
                } else {
                    format!("; not used by this shape: {extra:?}")
                },
            ));
        }
        Ok(match self.shape {
            ShapeKind::Rectangle => Shape::Rectangle {
                min: self.min.unwrap_or_default(),
                max: self.max.unwrap_or_default(),
            },
            ShapeKind::Polygon => Shape::Polygon {
                vertices: self.vertices.clone().unwrap_or_default(),
            },
            ShapeKind::CircularSegment => Shape::CircularSegment {
                start: self.start.unwrap_or_default(),
                end: self.end.unwrap_or_default(),
                thickness: self.thickness.unwrap_or_default(),
            },
        })
    }
}

#[derive(Clone, Debug, Deserialize, Serialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum VelocityField {
    Uniform {
        value: [f64; 2],
    },
    /// u = −U cos(2πx/λ) sin(2πy/λ), v = U sin(2πx/λ) cos(2πy/λ).
    TaylorGreen {
        amplitude: f64,
        wavelength: f64,
    },
}

#[derive(Clone, Copy, Debug, Deserialize, Serialize, PartialEq, Eq)]
#[serde(rename_all = "snake_case")]
pub enum Side {
    Left,
    Right,
}

#[derive(Clone, Debug, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct WallSpec {
    pub name: String,
    /// Polyline vertices in m.
    pub points: Vec<[f64; 2]>,
    /// Side of the polyline (looking along it) where the fluid is.
    pub fluid_side: Side,
    /// Particle layers: one wall layer plus dummies; 4 fill the 3h support at h = 1.3 dx.
    #[serde(default = "defaults::layers")]
    pub layers: usize,
    #[serde(default = "defaults::no_slip")]
    pub condition: WallCondition,
    /// Constant wall velocity in m/s.
    #[serde(default)]
    pub velocity: [f64; 2],
    /// Prescribed motion instead of a constant velocity.
    #[serde(default)]
    pub motion: Option<MotionSpec>,
}

/// A wall body's prescribed motion along a direction (normalised when built).
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum MotionSpec {
    /// The paper's piston, eq. 30: peak speed U (m/s), period T (s), from `start` (s).
    DoubleSine {
        direction: [f64; 2],
        peak: f64,
        period: f64,
        #[serde(default)]
        start: f64,
    },
    /// Speed (m/s) interpolated between rows of (time, speed): given inline, or read from the
    /// CSV `file` (relative to the case file; header row, columns time_s, speed_m_s).
    Table {
        direction: [f64; 2],
        #[serde(default)]
        times: Vec<f64>,
        #[serde(default)]
        speeds: Vec<f64>,
        #[serde(default)]
        file: Option<String>,
    },
}

#[derive(Clone, Debug, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct OutputSettings {
    /// Interval between particle frames in s.
    #[serde(default = "defaults::frame_interval")]
    pub interval: f64,
    /// Interval between probe samples in s (0: every step).
    #[serde(default = "defaults::probe_interval")]
    pub probe_interval: f64,
    /// Write particle frames (VTU) at all.
    #[serde(default = "defaults::yes")]
    pub frames: bool,
    /// Model-to-prototype length ratio λ: probes are written at prototype scale by Froude
    /// similarity (1: as computed).
    #[serde(default = "defaults::one")]
    pub froude_scale: f64,
    /// Simulated seconds between checkpoints (0: with every frame interval).
    #[serde(default)]
    pub checkpoint_interval: f64,
}

impl Default for OutputSettings {
    fn default() -> Self {
        Self {
            interval: defaults::frame_interval(),
            probe_interval: defaults::probe_interval(),
            frames: true,
            froude_scale: 1.0,
            checkpoint_interval: 0.0,
        }
    }
}

#[derive(Clone, Debug, Deserialize, Serialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum ProbeSpec {
    /// Free-surface elevation at x (wave gauge).
    Elevation { name: String, x: f64 },
    /// Pressure at a point (Shepard interpolation).
    Pressure { name: String, point: [f64; 2] },
    /// Largest x reached by a material's particles (surge front).
    Front { name: String, material: String },
    /// Highest point of a cluster of a material with x_start ≤ x ≤ x_end (a wave crest); with
    /// `body`, of the material's main body only (fragments thrown over it do not count).
    Highest {
        name: String,
        material: String,
        x_start: f64,
        x_end: f64,
        #[serde(default)]
        body: bool,
    },
    /// Highest point the main body of a material reaches on the straight slope from
    /// `slope[0]` (its toe) to `slope[1]` (the run-up).
    Runup {
        name: String,
        material: String,
        slope: [[f64; 2]; 2],
    },
    /// Thickness of a material's layer above `point` on a slope, along `normal` (out of the
    /// slope) and vertically.
    LayerThickness {
        name: String,
        material: String,
        point: [f64; 2],
        normal: [f64; 2],
    },
    /// Front and centroid position and speed of a material's body (the slide's impact).
    Motion { name: String, material: String },
    /// Kinetic and potential energy of a material's particles (where a slide's energy goes).
    Energy { name: String, material: String },
    /// Velocity along a line at chosen times.
    VelocityProfile {
        name: String,
        start: [f64; 2],
        end: [f64; 2],
        points: usize,
        times: Vec<f64>,
    },
    /// Free-surface elevation at `points` equally spaced x from `x_start` to `x_end`, at
    /// chosen times (a deposit or wave profile).
    SurfaceProfile {
        name: String,
        x_start: f64,
        x_end: f64,
        points: usize,
        times: Vec<f64>,
    },
}

impl ProbeSpec {
    pub fn name(&self) -> &str {
        match self {
            ProbeSpec::Elevation { name, .. }
            | ProbeSpec::Pressure { name, .. }
            | ProbeSpec::Front { name, .. }
            | ProbeSpec::Highest { name, .. }
            | ProbeSpec::Runup { name, .. }
            | ProbeSpec::LayerThickness { name, .. }
            | ProbeSpec::Motion { name, .. }
            | ProbeSpec::Energy { name, .. }
            | ProbeSpec::VelocityProfile { name, .. }
            | ProbeSpec::SurfaceProfile { name, .. } => name,
        }
    }

    /// The material a probe follows, if it follows one.
    pub fn material(&self) -> Option<&str> {
        match self {
            ProbeSpec::Front { material, .. }
            | ProbeSpec::Highest { material, .. }
            | ProbeSpec::Runup { material, .. }
            | ProbeSpec::LayerThickness { material, .. }
            | ProbeSpec::Motion { material, .. }
            | ProbeSpec::Energy { material, .. } => Some(material),
            _ => None,
        }
    }
}
