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
//! - the update keeps the sources of eq. 12 explicit and the sinks implicit,
//!   k ← (k + Δt(P + D_k))/(1 + Δt ε/k), ε ← (ε + Δt(C_ε1 εP/k + D_ε))/(1 + Δt C_ε2 ε/k),
//!   which is eq. 12 to first order and keeps k and ε positive at any Δt (method-notes (38)).
//!
//! Wall function, for a turbulent particle with log-law wall particles in its support: its
//! friction velocity u_τ solves u_t/u_τ = ln(E y⁺)/κ (y⁺ = u_τ y/ν) above the switch y⁺, or the
//! linear law u_t/u_τ = y⁺ below, with y its distance from the nearest wall surface and u_t its
//! velocity along the wall. The wall shear ρu_τ² acts against u_t as −2|Σ_w V_w ∇W| u_τ² per
//! unit mass, Σ over the wall and dummy particles: on a plane wall these weights sum over the
//! fluid to half the kernel, so the fluid feels exactly ρu_τ² per unit wall area. In the first
//! layer (y < dx) production is u_τ³/κy and ε = C_µ^¾ k^{3/2}/κy (the log-law equilibrium).

use crate::neighbours::PairList;
use crate::particles::Kind;
use crate::physics::{gradient, walls};
use crate::state::{State, WallCondition};
use crate::vector::{Matrix, Vector};
use rayon::prelude::*;

/// Constants of the model (paper Table 1) and of the wall function.
#[derive(Clone, Copy, Debug, PartialEq)]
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
    /// Floors of k (m²/s²) and ε (m²/s³).
    pub k_min: f64,
    pub epsilon_min: f64,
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
            k_min: 1e-12,
            epsilon_min: 1e-12,
        }
    }
}

impl KEpsilon {
    /// ν_T = C_µ k²/ε (eq. 14 over ρ).
    pub fn eddy_viscosity(&self, k: f64, epsilon: f64) -> f64 {
        self.c_mu * k * k / epsilon
    }

    /// Eq. 13: P = min(c_P, C_µ|D|k/ε)·k|D|.
    pub fn production(&self, k: f64, epsilon: f64, rate: f64) -> f64 {
        self.production_limit.min(self.c_mu * rate * k / epsilon) * k * rate
    }

    /// One step of eq. 12 at a particle, sources explicit and sinks implicit; `diffusion` holds
    /// D_k and D_ε. Returns k and ε at the end of the step, floored.
    pub fn advance(
        &self,
        k: f64,
        epsilon: f64,
        production: f64,
        diffusion: (f64, f64),
        dt: f64,
    ) -> (f64, f64) {
        let rate = epsilon / k;
        let k_new = (k + dt * (production + diffusion.0)) / (1.0 + dt * rate);
        let e_new = (epsilon + dt * (self.c_epsilon1 * rate * production + diffusion.1))
            / (1.0 + dt * self.c_epsilon2 * rate);
        (k_new.max(self.k_min), e_new.max(self.epsilon_min))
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

/// Whether particle i carries k-ε turbulence.
pub fn is_turbulent<const D: usize>(s: &State<D>, i: usize) -> bool {
    s.settings.turbulence.is_some()
        && s.particles.kind[i] == Kind::Fluid
        && s.materials[s.particles.phase[i] as usize].turbulent
}

/// What one particle's update produced.
#[derive(Clone, Copy)]
struct Next<const D: usize> {
    k: f64,
    epsilon: f64,
    /// ν_T from the step-n values, for this step's viscous term.
    eddy_viscosity: f64,
    /// Wall-shear acceleration.
    shear: Vector<D>,
    y_plus: f64,
}

impl<const D: usize> Next<D> {
    const LAMINAR: Self = Self {
        k: 0.0,
        epsilon: 0.0,
        eddy_viscosity: 0.0,
        shear: Vector([0.0; D]),
        y_plus: 0.0,
    };
}

fn laminar_nu<const D: usize>(s: &State<D>, j: usize) -> f64 {
    s.particles.viscosity[j] / s.particles.smoothed_density[j]
}

fn next_of<const D: usize>(
    s: &State<D>,
    m: &KEpsilon,
    pairs: &PairList<D>,
    i: usize,
    dt: f64,
) -> Next<D> {
    if !is_turbulent(s, i) {
        return Next::LAMINAR;
    }
    let p = &s.particles;
    let eta2 = s.eta2();
    let (k, epsilon) = (p.turbulent_energy[i], p.dissipation[i]);
    let nu = laminar_nu(s, i);
    let nu_t = m.eddy_viscosity(k, epsilon);
    let (mut diffusion_k, mut diffusion_e) = (0.0, 0.0);
    // Σ V_w ∇_i W over log-law wall particles, and the nearest log-law wall: (y, normal, body).
    let mut wall_gradient = Vector::<D>::zero();
    let mut nearest: Option<(f64, Vector<D>, u16)> = None;
    for q in pairs.range(i) {
        let j = pairs.neighbour[q] as usize;
        let r = pairs.rij[q];
        if p.kind[j] == Kind::Fluid {
            if !is_turbulent(s, j) {
                continue;
            }
            let r2 = r.norm_squared();
            let shape = -pairs.f[q] * r2 / (r2 + eta2) * p.volume[j];
            let nu_sum = nu + laminar_nu(s, j);
            let nu_t_sum = nu_t + m.eddy_viscosity(p.turbulent_energy[j], p.dissipation[j]);
            diffusion_k += (nu_sum + nu_t_sum / m.sigma_k) * shape * (p.turbulent_energy[j] - k);
            diffusion_e +=
                (nu_sum + nu_t_sum / m.sigma_epsilon) * shape * (p.dissipation[j] - epsilon);
        } else if walls::condition_for(s, i, j) == WallCondition::LogLaw {
            wall_gradient += r * (pairs.f[q] * p.volume[j]);
            if p.kind[j] == Kind::Wall {
                let n = p.wall_normal[j];
                let y = (r + (p.position[j] - p.wall_point[j])).dot(&n);
                if nearest.is_none_or(|(best, _, _)| y < best) {
                    nearest = Some((y, n, p.wall_body[j]));
                }
            }
        }
    }
    let mut production = m.production(k, epsilon, p.strain_rate[i]);
    let (mut shear, mut y_plus, mut first_layer) = (Vector::zero(), 0.0, None);
    if let Some((y, n, body)) = nearest {
        let y = y.max(1e-3 * s.settings.dx);
        let relative = p.velocity[i] - s.wall_velocity(body);
        let along = relative - n * relative.dot(&n);
        let speed = along.norm();
        let u_tau = m.friction_velocity(speed, y, nu);
        if speed > 0.0 {
            shear = along * (-2.0 * wall_gradient.norm() * u_tau * u_tau / speed);
        }
        y_plus = u_tau * y / nu;
        if y < s.settings.dx {
            production = u_tau.powi(3) / (m.kappa * y);
            first_layer = Some(y);
        }
    }
    let (k_new, mut e_new) = m.advance(k, epsilon, production, (diffusion_k, diffusion_e), dt);
    if let Some(y) = first_layer {
        e_new = m.wall_dissipation(k_new, y).max(m.epsilon_min);
    }
    Next {
        k: k_new,
        epsilon: e_new,
        eddy_viscosity: nu_t,
        shear,
        y_plus,
    }
}

/// Advances k and ε over the step, adds ρ̃ν_T (from the step-n values) to µ̃, and writes the
/// wall-shear acceleration of every particle into `wall_shear` (left empty without turbulence).
/// Call after `phases::smooth`, on the laminar µ̃ and the current |D|.
pub fn update<const D: usize>(
    s: &mut State<D>,
    pairs: &PairList<D>,
    dt: f64,
    wall_shear: &mut Vec<Vector<D>>,
) {
    wall_shear.clear();
    let Some(model) = s.settings.turbulence else {
        return;
    };
    let state = &*s;
    let next: Vec<Next<D>> = (0..state.particles.len())
        .into_par_iter()
        .with_min_len(256)
        .map(|i| next_of(state, &model, pairs, i, dt))
        .collect();
    let p = &mut s.particles;
    wall_shear.extend(next.iter().map(|n| n.shear));
    for (i, n) in next.iter().enumerate() {
        if p.kind[i] != Kind::Fluid {
            continue;
        }
        p.turbulent_energy[i] = n.k;
        p.dissipation[i] = n.epsilon;
        p.eddy_viscosity[i] = n.eddy_viscosity;
        p.wall_y_plus[i] = n.y_plus;
        p.viscosity[i] += p.smoothed_density[i] * n.eddy_viscosity;
    }
}

/// Largest diffusivity ν + ν_T/σ of the k and ε equations (0 without turbulence), for the
/// explicit-diffusion limit of the time step.
pub fn max_diffusivity<const D: usize>(s: &State<D>) -> f64 {
    let Some(m) = s.settings.turbulence else {
        return 0.0;
    };
    let sigma = m.sigma_k.min(m.sigma_epsilon);
    let p = &s.particles;
    (0..p.len())
        .filter(|&i| is_turbulent(s, i))
        .map(|i| laminar_nu(s, i) + p.eddy_viscosity[i] / sigma)
        .fold(0.0, f64::max)
}

/// Taylor-corrects k and ε after shifting by `shifts` (φ ← φ + δr·∇φ), with gradients over
/// turbulent fluid neighbours from `pairs` and `correction` of the unshifted positions.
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
            let field = |values: &[f64]| {
                let g = gradient::scalar_gradient(
                    p,
                    pairs,
                    correction,
                    |j| is_turbulent(state, j).then(|| values[j]),
                    i,
                );
                values[i] + g.dot(&shifts[i])
            };
            (
                field(&p.turbulent_energy).max(model.k_min),
                field(&p.dissipation).max(model.epsilon_min),
            )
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
    fn decaying_turbulence_follows_the_exact_solution() {
        // No production or diffusion: dk/dt = −ε, dε/dt = −C_ε2 ε²/k, so
        // k(t) = k0 (1 + (C_ε2 − 1) ε0 t/k0)^(−1/(C_ε2 − 1)).
        let m = KEpsilon::default();
        let (k0, e0) = (1.0, 0.5);
        let (mut k, mut e) = (k0, e0);
        let dt = 1e-4;
        let steps = 50_000;
        for _ in 0..steps {
            (k, e) = m.advance(k, e, 0.0, (0.0, 0.0), dt);
        }
        let t = dt * steps as f64;
        let c = m.c_epsilon2 - 1.0;
        let exact = k0 * (1.0 + c * e0 * t / k0).powf(-1.0 / c);
        assert!((k - exact).abs() < 1e-3 * exact, "k {k} vs {exact}");
        // Positivity at a step far beyond the explicit limit.
        let (k, e) = m.advance(1.0, 100.0, 0.0, (0.0, 0.0), 10.0);
        assert!(k > 0.0 && e > 0.0);
    }

    #[test]
    fn production_limit_is_inactive_in_the_equilibrium_log_layer() {
        let m = KEpsilon::default();
        let (u_tau, y) = (1.0, 0.1);
        let k = u_tau * u_tau / m.c_mu.sqrt();
        let epsilon = u_tau.powi(3) / (m.kappa * y);
        let rate = u_tau / (m.kappa * y);
        let p = m.production(k, epsilon, rate);
        assert!((p - epsilon).abs() < 1e-9 * epsilon, "P {p} vs ε {epsilon}");
        assert!((m.wall_dissipation(k, y) - epsilon).abs() < 1e-9 * epsilon);
        assert!((m.eddy_viscosity(k, epsilon) - m.kappa * u_tau * y).abs() < 1e-12);
    }
}
