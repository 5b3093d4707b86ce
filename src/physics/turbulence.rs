//! k-ε RANS turbulence (paper §2.2.1, eqs. 12–14, Table 1; method-notes §1.9) in the materials
//! marked turbulent, with the log-law wall function of paper §2.7.
//!
//! Each step, from the step-n values (the paper solves eq. 12 explicitly):
//! - ν_T = C_µ k²/ε (eq. 14); ρ̃ν_T is added to µ̃ for the viscous step, so the PPE pressure
//!   stands for p + ⅔ρk (paper eq. 2);
//! - production P = min(c_P, C_µ|D|k/ε)·k|D| (eq. 13) with c_P = √C_µ by default: the limit
//!   then equals the production of the equilibrium log layer (k = u_τ²/√C_µ, |D| = u_τ/κy), so
//!   it only clips non-equilibrium spikes (the extracted paper text shows "C_µ"; with C_µ itself
//!   the limit would cut the log-layer production to 30 %, so the square root was lost);
//! - diffusion in the Morris form of eq. 12 over turbulent fluid neighbours only: no flux into
//!   walls, the free surface or a laminar phase, i.e. ∂k/∂n = ∂ε/∂n = 0 there (§1.9 (40)–(41));
//! - the update keeps the sources of eq. 12 explicit (step-n values) and the sinks and the
//!   diffusion implicit: (1 + Δt ε/k) k' − Δt D_k(k') = k + Δt P, and for ε with C_ε2 ε/k and
//!   C_ε1 εP/k. This is eq. 12 to first order (the paper's update is fully explicit); it keeps k
//!   and ε positive at any Δt (method-notes (38)), and the diffusion no longer bounds Δt where
//!   an impact makes ν_T large (an explicit one stopped the Lituya run at the slide's entry).
//!
//! A case may bound the length scale ℓ = C_µ^¾ k^{3/2}/ε (`turbulence.max_length_scale`, by
//! raising ε): standard k-ε has no bound where ε decays while k does not, and in the Lituya
//! impact single particles reached ν_T = 65 m²/s (ℓ ≈ 50 m in a 2 m channel) without it.
//!
//! Splash particles (∇·r < D/2: less than half a kernel support filled) take no production and
//! no ν_T; their k and ε only decay. Their |D| comes from a few neighbours and is noise: with it,
//! droplets of the Lituya impact reached k = 700 m²/s² at laboratory scale.
//!
//! Wall function, for a turbulent particle with log-law wall particles in its support: its
//! friction velocity u_τ solves u_t/u_τ = ln(E y⁺)/κ (y⁺ = u_τ y/ν) above the switch y⁺, or the
//! linear law u_t/u_τ = y⁺ below, with y its distance from the nearest wall surface and u_t its
//! velocity along the wall (y at least dx/4; beyond a convex corner, the distance to the corner).
//! The wall shear ρu_τ² acts against u_t as −2|Σ_w V_w ∇W| u_τ² per
//! unit mass, Σ over the wall and dummy particles: on a plane wall these weights sum over the
//! fluid to half the kernel (in the continuum limit), so the fluid feels ρu_τ² per unit wall
//! area; the channel's force balance checks it (`isph validate turbulent_channel`). In the first
//! layer (y < dx) production is u_τ³/κy and ε = C_µ^¾ k^{3/2}/κy (the log-law equilibrium).

use crate::linalg::{BiCgStab, CsrMatrix, SolveError};
use crate::neighbours::PairList;
use crate::particles::Kind;
use crate::physics::{gradient, shifting, walls};
use crate::state::{State, WallCondition};
use crate::vector::{Matrix, Vector};
use rayon::prelude::*;

/// Constants of the model (paper Table 1) and of the wall function, and the initial values: the
/// case file's `[turbulence]` table (missing keys take these defaults).
#[derive(Clone, Copy, Debug, PartialEq, serde::Deserialize, serde::Serialize)]
#[serde(default, deny_unknown_fields)]
pub struct KEpsilon {
    pub c_mu: f64,
    pub c_epsilon1: f64,
    pub c_epsilon2: f64,
    pub sigma_k: f64,
    pub sigma_epsilon: f64,
    /// von Kármán constant κ.
    pub kappa: f64,
    /// E of the log law u⁺ = ln(E y⁺)/κ (9.8: B = ln E/κ = 5.57).
    pub log_law_e: f64,
    /// y⁺ below which the wall function uses the linear law u⁺ = y⁺.
    pub y_plus_switch: f64,
    /// c_P of the production limit P ≤ c_P k|D| (eq. 13).
    pub production_limit: f64,
    /// Which production: the paper's eq. 13, or Kato–Launder's.
    pub production: Production,
    /// Floors of k (m²/s²) and ε (m²/s³).
    pub k_min: f64,
    pub epsilon_min: f64,
    /// Largest turbulent length scale ℓ = C_µ^¾ k^{3/2}/ε in m (none by default), kept by
    /// raising ε.
    pub max_length_scale: Option<f64>,
    /// k and ε of every turbulent particle at t = 0 (m²/s², m²/s³).
    pub initial_k: f64,
    pub initial_epsilon: f64,
}

impl Default for KEpsilon {
    fn default() -> Self {
        Self {
            c_mu: 0.09,
            c_epsilon1: 1.44,
            c_epsilon2: 1.92,
            sigma_k: 1.0,
            sigma_epsilon: 1.3,
            kappa: 0.41,
            log_law_e: 9.8,
            y_plus_switch: 11.225,
            production_limit: 0.3,
            production: Production::Strain,
            k_min: 1e-12,
            epsilon_min: 1e-12,
            max_length_scale: None,
            initial_k: 1e-8,
            initial_epsilon: 1e-8,
        }
    }
}

/// The production term of the k equation.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Deserialize, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Production {
    /// P = min(c_P, C_µ|D|k/ε)·k|D| = min(c_P k|D|, ν_T|D|²) (paper eq. 13).
    Strain,
    /// P = min(c_P k|D|, ν_T|D||Ω|) (Kato & Launder 1993): the same in shear, where |Ω| = |D|,
    /// and none in irrotational strain, where standard k-ε makes far too much k (stagnation
    /// points, impinging jets, a slide driving into water).
    KatoLaunder,
}

impl KEpsilon {
    /// ν_T = C_µ k²/ε (eq. 14 over ρ).
    pub fn eddy_viscosity(&self, k: f64, epsilon: f64) -> f64 {
        self.c_mu * k * k / epsilon
    }

    /// Eq. 13, P = min(c_P, C_µ|D|k/ε)·k|D|, or with |Ω| for |D| inside the min (Kato–Launder).
    pub fn production(&self, k: f64, epsilon: f64, rate: f64, vorticity: f64) -> f64 {
        let second = match self.production {
            Production::Strain => rate,
            Production::KatoLaunder => vorticity,
        };
        self.production_limit.min(self.c_mu * second * k / epsilon) * k * rate
    }

    /// The smallest ε that keeps ℓ = C_µ^¾ k^{3/2}/ε within `max_length_scale`.
    pub fn dissipation_floor(&self, k: f64) -> f64 {
        match self.max_length_scale {
            Some(l) => (self.c_mu.powf(0.75) * k.powf(1.5) / l).max(self.epsilon_min),
            None => self.epsilon_min,
        }
    }

    /// ε of the log-law equilibrium at wall distance y: C_µ^¾ k^{3/2}/(κ y).
    pub fn wall_dissipation(&self, k: f64, y: f64) -> f64 {
        self.c_mu.powf(0.75) * k.powf(1.5) / (self.kappa * y)
    }

    /// The friction velocity u_τ of a particle moving at `speed` along a wall at distance `y`
    /// in a fluid of kinematic viscosity `nu`: the linear law below the switch y⁺, else the log
    /// law solved by Newton's method (from the linear-law value, which lies below the root).
    pub fn friction_velocity(&self, speed: f64, y: f64, nu: f64) -> f64 {
        if !(speed > 0.0 && y > 0.0 && nu > 0.0) {
            return 0.0;
        }
        let linear = (nu * speed / y).sqrt();
        if linear * y / nu <= self.y_plus_switch {
            return linear;
        }
        let mut u = linear;
        for _ in 0..60 {
            let log = (self.log_law_e * y * u / nu).ln();
            let next = u - (u * log / self.kappa - speed) * self.kappa / (log + 1.0);
            let converged = (next - u).abs() <= 1e-13 * u;
            u = next;
            if converged {
                break;
            }
        }
        u
    }
}

/// Smallest wall distance, in dx, the wall function evaluates.
pub const MIN_WALL_DISTANCE_DX: f64 = 0.25;

/// Distance to the wall of a particle at `offset` from a wall particle's surface point (normal
/// `n` into the fluid): the normal distance where the particle lies over that particle's
/// dx-long patch of surface, else (beyond a convex corner, or behind) the distance to the point
/// itself, never a projection onto a line the particle is not over.
pub fn wall_distance<const D: usize>(offset: Vector<D>, n: Vector<D>, dx: f64) -> f64 {
    let normal = offset.dot(&n);
    let over_patch = normal > 0.0 && (offset - n * normal).norm() <= 0.5 * dx;
    if over_patch { normal } else { offset.norm() }
}

/// Whether particle i carries k-ε turbulence.
pub fn is_turbulent<const D: usize>(s: &State<D>, i: usize) -> bool {
    s.settings.turbulence.is_some()
        && s.particles.kind[i] == Kind::Fluid
        && s.materials[s.particles.phase[i] as usize].turbulent
}

/// What the wall function and the production give one particle, from the step-n values.
#[derive(Clone, Copy, Debug)]
struct Sources<const D: usize> {
    production: f64,
    /// ν_T from the step-n values, for this step's viscous term and diffusion.
    eddy_viscosity: f64,
    /// Wall-shear acceleration.
    shear: Vector<D>,
    y_plus: f64,
    /// Wall distance of a first-layer particle (its ε is the log-law value).
    first_layer: Option<f64>,
}

impl<const D: usize> Sources<D> {
    const LAMINAR: Self = Self {
        production: 0.0,
        eddy_viscosity: 0.0,
        shear: Vector([0.0; D]),
        y_plus: 0.0,
        first_layer: None,
    };
}

fn laminar_nu<const D: usize>(s: &State<D>, j: usize) -> f64 {
    s.particles.viscosity[j] / s.particles.smoothed_density[j]
}

fn sources_of<const D: usize>(
    s: &State<D>,
    m: &KEpsilon,
    pairs: &PairList<D>,
    i: usize,
) -> Sources<D> {
    if !is_turbulent(s, i) {
        return Sources::LAMINAR;
    }
    let p = &s.particles;
    let (k, epsilon) = (p.turbulent_energy[i], p.dissipation[i]);
    let nu = laminar_nu(s, i);
    // Σ V_w ∇_i W over log-law wall particles, and the nearest log-law wall: (y, normal, body).
    let mut wall_gradient = Vector::<D>::zero();
    let mut nearest: Option<(f64, Vector<D>, u16)> = None;
    for q in pairs.range(i) {
        let j = pairs.neighbour[q] as usize;
        if p.kind[j] == Kind::Fluid || walls::condition_for(s, i, j) != WallCondition::LogLaw {
            continue;
        }
        let r = pairs.rij(i, q);
        wall_gradient += r * (pairs.f(q) * p.volume[j]);
        if p.kind[j] == Kind::Wall {
            let n = p.wall_normal[j];
            let y = wall_distance(r + (p.position[j] - p.wall_point[j]), n, s.settings.dx);
            if nearest.is_none_or(|(best, _, _)| y < best) {
                nearest = Some((y, n, p.wall_body[j]));
            }
        }
    }
    // Splash (less than half a kernel support filled) has no resolved shear: its |D| is noise
    // that would grow k without bound there, so it neither produces k nor carries ν_T.
    if p.div_position[i] < 0.5 * D as f64 {
        return Sources::LAMINAR;
    }
    let mut out = Sources {
        production: m.production(k, epsilon, p.strain_rate[i], p.vorticity[i]),
        eddy_viscosity: m.eddy_viscosity(k, epsilon),
        ..Sources::LAMINAR
    };
    if let Some((y, n, body)) = nearest {
        // The first layer sits at dx/2; closer than dx/4 the wall law is not resolved, and the
        // production u_τ³/κy would grow without bound (it made ν_T ~ 10⁹ m²/s at a crest).
        let y = y.max(MIN_WALL_DISTANCE_DX * s.settings.dx);
        let relative = p.velocity[i] - s.wall_velocity(body);
        let along = relative - n * relative.dot(&n);
        let speed = along.norm();
        let u_tau = m.friction_velocity(speed, y, nu);
        if speed > 0.0 {
            out.shear = along * (-2.0 * wall_gradient.norm() * u_tau * u_tau / speed);
        }
        out.y_plus = u_tau * y / nu;
        if y < s.settings.dx {
            out.production = u_tau.powi(3) / (m.kappa * y);
            out.first_layer = Some(y);
        }
    }
    out
}

/// Scratch of the k and ε solves, kept between steps, with the step-n values they read, so
/// that they can run while the viscous step and the PPE change the particles.
#[derive(Debug, Default)]
pub struct Solve<const D: usize> {
    sources: Vec<Sources<D>>,
    /// Whether each particle carries k and ε.
    turbulent: Vec<bool>,
    /// Laminar ν of each particle (before ν_T joins µ̃).
    laminar_nu: Vec<f64>,
    volume: Vec<f64>,
    /// k and ε of step n.
    energy: Vec<f64>,
    dissipation: Vec<f64>,
    matrix: CsrMatrix,
    rhs: Vec<f64>,
    x: Vec<f64>,
    /// k at the end of the step, while ε is solved.
    k: Vec<f64>,
    solver: BiCgStab,
}

/// Which equation a solve is for.
#[derive(Clone, Copy, PartialEq)]
enum Field {
    Energy,
    Dissipation,
}

/// The first part of the k-ε update, on the step-n values: production, ν_T and the wall
/// function of every particle; adds ρ̃ν_T to µ̃, writes the wall-shear acceleration into
/// `wall_shear` (left empty without turbulence) and keeps what `Solve::advance` reads. Call
/// after `phases::smooth`, on the laminar µ̃ and the current |D|. Does nothing (but clear
/// `wall_shear`) when the case has no k-ε.
pub fn prepare<const D: usize>(
    s: &mut State<D>,
    pairs: &PairList<D>,
    wall_shear: &mut Vec<Vector<D>>,
    w: &mut Solve<D>,
) {
    wall_shear.clear();
    let Some(m) = s.settings.turbulence else {
        return;
    };
    let state = &*s;
    let n = state.particles.len();
    w.sources.clear();
    w.sources.par_extend(
        (0..n)
            .into_par_iter()
            .with_min_len(256)
            .map(|i| sources_of(state, &m, pairs, i)),
    );
    w.turbulent.clear();
    w.turbulent.extend((0..n).map(|i| is_turbulent(state, i)));
    w.laminar_nu.clear();
    w.laminar_nu.extend((0..n).map(|i| laminar_nu(state, i)));
    let p = &mut s.particles;
    w.volume.clone_from(&p.volume);
    w.energy.clone_from(&p.turbulent_energy);
    w.dissipation.clone_from(&p.dissipation);
    wall_shear.extend(w.sources.iter().map(|n| n.shear));
    for (i, src) in w.sources.iter().enumerate() {
        if p.kind[i] == Kind::Fluid {
            p.eddy_viscosity[i] = src.eddy_viscosity;
            p.wall_y_plus[i] = src.y_plus;
            p.viscosity[i] += p.smoothed_density[i] * src.eddy_viscosity;
        }
    }
}

/// What `Solve::advance` needs besides its own copies of the particles' values.
#[derive(Clone, Copy)]
pub struct Advance {
    pub model: KEpsilon,
    pub dt: f64,
    /// η² of the Laplacian's denominator.
    pub eta2: f64,
    pub tolerance: f64,
    pub max_iterations: usize,
}

impl<const D: usize> Solve<D> {
    /// Advances k and ε over the step from what `prepare` kept. Diffusion is backward Euler
    /// (with the sinks): (1 + Δt s_i) φ_i' − Δt Σ_j c_ij (φ_j' − φ_i') = φ_i + Δt q_i, an
    /// M-matrix, so φ' stays positive and an impact's eddy viscosity does not bound Δt. Returns
    /// the BiCGSTAB iterations of both solves; the result waits in the scratch for `finish`.
    pub fn advance(&mut self, pairs: &PairList<D>, a: &Advance) -> Result<usize, SolveError> {
        let (m, dt, eta2) = (&a.model, a.dt, a.eta2);
        let mut iterations = 0;
        for field in [Field::Energy, Field::Dissipation] {
            let (sigma, values) = match field {
                Field::Energy => (m.sigma_k, &self.energy),
                Field::Dissipation => (m.sigma_epsilon, &self.dissipation),
            };
            let (sources, k_solved, turbulent) = (&self.sources, &self.k, &self.turbulent);
            let (laminar_nu, volume) = (&self.laminar_nu, &self.volume);
            let (energy, dissipation) = (&self.energy, &self.dissipation);
            self.matrix
                .assemble(values.len(), &mut self.rhs, |i, entries| {
                    let src = &sources[i];
                    if !turbulent[i] {
                        entries.push((i as u32, 1.0));
                        return 0.0;
                    }
                    if let (Field::Dissipation, Some(y)) = (field, src.first_layer) {
                        entries.push((i as u32, 1.0));
                        return m.wall_dissipation(k_solved[i], y);
                    }
                    let rate = dissipation[i] / energy[i];
                    let (sink, source) = match field {
                        Field::Energy => (rate, src.production),
                        Field::Dissipation => {
                            (m.c_epsilon2 * rate, m.c_epsilon1 * rate * src.production)
                        }
                    };
                    let mut diagonal = 1.0 + dt * sink;
                    let nu = laminar_nu[i];
                    for q in pairs.range(i) {
                        let j = pairs.neighbour[q] as usize;
                        if !turbulent[j] {
                            continue;
                        }
                        let r2 = pairs.rij(i, q).norm_squared();
                        let shape = -pairs.f(q) * r2 / (r2 + eta2) * volume[j];
                        let gamma = nu
                            + laminar_nu[j]
                            + (src.eddy_viscosity + sources[j].eddy_viscosity) / sigma;
                        let c = dt * gamma * shape;
                        diagonal += c;
                        entries.push((j as u32, -c));
                    }
                    entries.push((i as u32, diagonal));
                    values[i] + dt * source
                });
            self.x.clear();
            self.x.extend_from_slice(values);
            let report = self.solver.solve(
                &self.matrix,
                &self.rhs,
                &mut self.x,
                a.tolerance,
                a.max_iterations,
            )?;
            iterations += report.iterations;
            for (i, v) in self.x.iter_mut().enumerate() {
                *v = if !self.turbulent[i] {
                    0.0
                } else if field == Field::Dissipation {
                    v.max(m.dissipation_floor(self.k[i]))
                } else {
                    v.max(m.k_min)
                };
            }
            if field == Field::Energy {
                std::mem::swap(&mut self.k, &mut self.x);
            }
        }
        Ok(iterations)
    }
}

/// Moves the k and ε of `Solve::advance` into the particles (the same particles, in the same
/// order, as at `prepare`).
pub fn finish<const D: usize>(s: &mut State<D>, w: &mut Solve<D>) {
    let p = &mut s.particles;
    std::mem::swap(&mut p.turbulent_energy, &mut w.k);
    std::mem::swap(&mut p.dissipation, &mut w.x);
}

/// Taylor-corrects k and ε after shifting by `shifts` (φ ← φ + δr·∇φ, limited as the velocity
/// is with `shifting.limit_taylor`), with gradients over turbulent fluid neighbours from
/// `pairs` and `correction` of the unshifted positions.
pub fn shift<const D: usize>(
    s: &mut State<D>,
    pairs: &PairList<D>,
    correction: &[Matrix<D>],
    shifts: &[Vector<D>],
) {
    let Some(model) = s.settings.turbulence else {
        return;
    };
    let state = &*s;
    let p = &state.particles;
    let corrected: Vec<(f64, f64)> = (0..p.len())
        .into_par_iter()
        .with_min_len(256)
        .map(|i| {
            if !is_turbulent(state, i) {
                return (p.turbulent_energy[i], p.dissipation[i]);
            }
            // ∇k, ∇ε and the ranges of the values they are taken from, in one pass.
            let own = [p.turbulent_energy[i], p.dissipation[i]];
            let mut ranges = own.map(|v| shifting::ValueRange::of(Vector([v])));
            let gradients = gradient::scalar_gradients_at(
                p,
                pairs,
                correction,
                |j| is_turbulent(state, j).then(|| [p.turbulent_energy[j], p.dissipation[j]]),
                i,
                |values| {
                    for (range, &v) in ranges.iter_mut().zip(values) {
                        range.include(&Vector([v]));
                    }
                },
            );
            let [k, epsilon] = std::array::from_fn(|f| {
                let increment = gradients[f].dot(&shifts[i]);
                if !state.settings.shifting_limit_taylor {
                    return own[f] + increment;
                }
                own[f]
                    + shifting::limit_increment(Vector([own[f]]), Vector([increment]), &ranges[f])
                        [0]
            });
            (k.max(model.k_min), epsilon.max(model.epsilon_min))
        })
        .collect();
    let p = &mut s.particles;
    for (i, (k, e)) in corrected.into_iter().enumerate() {
        p.turbulent_energy[i] = k;
        p.dissipation[i] = e;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn friction_velocity_inverts_both_wall_laws() {
        let m = KEpsilon::default();
        let nu = 1e-3;
        // Log region: pick u_τ and y, form u_t from the log law, recover u_τ.
        for (u_tau, y) in [(1.0, 0.05), (0.2, 0.9), (3.0, 0.01)] {
            let y_plus: f64 = u_tau * y / nu;
            assert!(y_plus > m.y_plus_switch);
            let speed = u_tau * (m.log_law_e * y_plus).ln() / m.kappa;
            let got = m.friction_velocity(speed, y, nu);
            assert!((got - u_tau).abs() < 1e-10 * u_tau, "{got} vs {u_tau}");
        }
        // Viscous sublayer: u_t = u_τ² y/ν.
        let (u_tau, y) = (0.01, 0.5);
        let got = m.friction_velocity(u_tau * u_tau * y / nu, y, nu);
        assert!((got - u_tau).abs() < 1e-12);
        assert_eq!(m.friction_velocity(0.0, y, nu), 0.0);
    }

    #[test]
    fn wall_distance_is_normal_over_the_patch_and_to_the_point_beyond_it() {
        let (n, dx) = (Vector([0.0, 1.0]), 0.1);
        // Over the patch: the height above the surface.
        assert!((wall_distance(Vector([0.04, 0.05]), n, dx) - 0.05).abs() < 1e-15);
        // Beside the patch, past a convex corner: the distance to the surface point, not the
        // projected 0.001 that made the wall function diverge.
        let d = wall_distance(Vector([0.3, 0.001]), n, dx);
        assert!((d - 0.3f64.hypot(0.001)).abs() < 1e-15);
        // Behind the surface line: never a negative or zero distance.
        assert!(wall_distance(Vector([0.0, -0.02]), n, dx) > 0.0);
    }

    #[test]
    fn the_dissipation_floor_keeps_the_length_scale_bound() {
        let m = KEpsilon {
            max_length_scale: Some(0.2),
            ..KEpsilon::default()
        };
        for k in [1e-6, 0.3, 240.0] {
            let epsilon = m.dissipation_floor(k);
            let length = m.c_mu.powf(0.75) * k.powf(1.5) / epsilon;
            assert!(length <= 0.2 * (1.0 + 1e-12), "ℓ = {length} at k = {k}");
        }
        assert_eq!(KEpsilon::default().dissipation_floor(240.0), 1e-12);
    }

    #[test]
    fn kato_launder_production_vanishes_in_pure_strain_only() {
        let m = KEpsilon {
            production: Production::KatoLaunder,
            ..KEpsilon::default()
        };
        let (k, epsilon, rate) = (1.0, 10.0, 5.0);
        assert_eq!(m.production(k, epsilon, rate, 0.0), 0.0);
        let shear = m.production(k, epsilon, rate, rate);
        assert_eq!(shear, KEpsilon::default().production(k, epsilon, rate, 0.0));
        assert!(shear > 0.0);
    }

    #[test]
    fn production_limit_is_inactive_in_the_equilibrium_log_layer() {
        let m = KEpsilon::default();
        let (u_tau, y) = (1.0, 0.1);
        let k = u_tau * u_tau / m.c_mu.sqrt();
        let epsilon = u_tau.powi(3) / (m.kappa * y);
        let rate = u_tau / (m.kappa * y);
        let p = m.production(k, epsilon, rate, rate);
        assert!((p - epsilon).abs() < 1e-9 * epsilon, "P {p} vs ε {epsilon}");
        assert!((m.wall_dissipation(k, y) - epsilon).abs() < 1e-9 * epsilon);
        assert!((m.eddy_viscosity(k, epsilon) - m.kappa * u_tau * y).abs() < 1e-12);
    }
}
