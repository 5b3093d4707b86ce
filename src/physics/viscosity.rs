//! Intermediate velocity u* = uⁿ + Δt (∇·τ/ρ + g) (paper eq. 6), with the Morris et al. (1997)
//! viscous term for a Newtonian fluid:
//! (∇·τ/ρ)_i = Σ_j m_j (µ_i + µ_j)/(ρ_i ρ_j) · (r_ij·∇_i W_ij)/(r_ij² + η²) · u_ij.

use crate::neighbours::PairList;
use crate::particles::{Kind, Particles};
use crate::physics::walls;
use crate::state::{State, WallCondition};
use crate::vector::Vector;
use rayon::prelude::*;

/// Viscous acceleration of fluid particle i.
fn viscous_acceleration<const D: usize>(s: &State<D>, pairs: &PairList<D>, i: usize) -> Vector<D> {
    let p: &Particles<D> = &s.particles;
    let eta2 = s.eta2();
    let mu_i = s.materials[p.phase[i] as usize].viscosity_pa_s;
    let rho_i = p.density[i];
    let mut a = Vector::zero();
    for k in pairs.range(i) {
        let j = pairs.neighbour[k] as usize;
        let r = pairs.rij[k];
        let r2 = r.norm_squared();
        let shape = pairs.f[k] * r2 / (r2 + eta2);
        let (mu_sum, du) = match p.kind[j] {
            Kind::Fluid => (
                mu_i + s.materials[p.phase[j] as usize].viscosity_pa_s,
                p.velocity[i] - p.velocity[j],
            ),
            Kind::Wall | Kind::Dummy => {
                let body = p.wall_body[j];
                match s.walls[body as usize].condition {
                    WallCondition::FreeSlip => continue,
                    WallCondition::NoSlip => (
                        2.0 * mu_i,
                        walls::no_slip_difference(p, i, j, s.wall_velocity(body), r),
                    ),
                }
            }
        };
        // m_j/(ρ_i ρ_j) = V_j/ρ_i
        a += du * (p.volume[j] * mu_sum / rho_i * shape);
    }
    a
}

/// Writes u* for every particle: fluid from eq. (6), walls their prescribed velocity.
pub fn predict<const D: usize>(
    s: &State<D>,
    pairs: &PairList<D>,
    dt: f64,
    u_star: &mut Vec<Vector<D>>,
) {
    let p = &s.particles;
    u_star.resize(p.len(), Vector::zero());
    u_star
        .par_iter_mut()
        .enumerate()
        .with_min_len(256)
        .for_each(|(i, u)| {
            *u = if p.kind[i] == Kind::Fluid {
                p.velocity[i] + (viscous_acceleration(s, pairs, i) + s.gravity) * dt
            } else {
                p.velocity[i]
            };
        });
}
