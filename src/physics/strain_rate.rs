//! Strain rate (paper eqs. 17–19). Eq. 19 writes each derivative as a finite difference along
//! a particle pair, (u_i − u_j)(x_i − x_j)/r_ij²; here the pairs' differences are combined by a
//! kernel-weighted least-squares fit, G_i = A_i M_i⁻¹ with A_i = Σ_j V_j W_ij u_ij ⊗ r_ij / r_ij²
//! and M_i = Σ_j V_j W_ij r_ij ⊗ r_ij / r_ij², which is exact for linear velocity fields at any
//! particle arrangement (on a regular lattice M = I/d and it is the plain average of eq. 19).
//! Then D = G + Gᵀ and |D| = √(½ D:D).

use crate::neighbours::PairList;
use crate::particles::Kind;
use crate::physics::free_surface::fills;
use crate::physics::walls;
use crate::state::{State, WallCondition};
use crate::vector::{Matrix, Vector};
use rayon::prelude::*;

/// |D| of a tensor D = ∇u + ∇uᵀ (eq. 17).
pub fn invariant<const D: usize>(d: &Matrix<D>) -> f64 {
    let mut sum = 0.0;
    for r in 0..D {
        for c in 0..D {
            sum += d.0[r][c] * d.0[r][c];
        }
    }
    (0.5 * sum).sqrt()
}

/// D = G + Gᵀ.
pub fn symmetric_part<const D: usize>(g: &Matrix<D>) -> Matrix<D> {
    Matrix(std::array::from_fn(|r| {
        std::array::from_fn(|c| g.0[r][c] + g.0[c][r])
    }))
}

/// The least-squares velocity gradient of eq. 19 at fluid particle i, with walls seen through
/// their boundary condition.
pub fn velocity_gradient<const D: usize>(s: &State<D>, pairs: &PairList<D>, i: usize) -> Matrix<D> {
    let p = &s.particles;
    let (mut a, mut m) = (Matrix::<D>::zero(), Matrix::<D>::zero());
    let ui = p.velocity[i];
    for k in pairs.range(i) {
        let j = pairs.neighbour[k] as usize;
        if !fills(p, j) {
            continue;
        }
        let condition = (p.kind[j] != Kind::Fluid).then(|| walls::condition_for(s, i, j));
        // The log-law profile is not linear down to the wall: fit the fluid alone.
        if condition == Some(WallCondition::LogLaw) {
            continue;
        }
        let r: Vector<D> = pairs.rij[k];
        let weight = p.volume[j] * pairs.w[k] / r.norm_squared();
        let du = if condition == Some(WallCondition::NoSlip) {
            // The velocity continued through the wall (Morris et al. 1997), as the viscous term
            // sees it: a plain wall velocity at the dummies would halve the shear at the wall.
            (ui - s.wall_velocity(p.wall_body[j])) * walls::no_slip_factor(p, j, r)
        } else {
            ui - walls::velocity_seen_by(s, i, j)
        };
        a = a.add(&du.outer(&r).scale(weight));
        m = m.add(&r.outer(&r).scale(weight));
    }
    // An isolated particle has no usable pairs: it is not sheared.
    let trace: f64 = (0..D).map(|c| m.0[c][c]).sum::<f64>() / D as f64;
    if trace <= 0.0 || m.determinant() < 1e-3 * trace.powi(D as i32) {
        return Matrix::zero();
    }
    let inverse = m.inverse().unwrap_or_else(Matrix::zero);
    Matrix(std::array::from_fn(|r| {
        std::array::from_fn(|c| (0..D).map(|q| a.0[r][q] * inverse.0[q][c]).sum())
    }))
}

/// Writes D (eq. 18) into `tensor`, and |D| and the vorticity |Ω| = √(½ W:W) with
/// W = G − Gᵀ (equal to |D| in simple shear, 0 in pure strain) into the particles, for every
/// fluid particle.
pub fn compute<const D: usize>(s: &mut State<D>, pairs: &PairList<D>, tensor: &mut Vec<Matrix<D>>) {
    let n = s.particles.len();
    tensor.resize(n, Matrix::zero());
    let mut vorticity = std::mem::take(&mut s.particles.vorticity);
    vorticity.resize(n, 0.0);
    let state = &*s;
    tensor
        .par_iter_mut()
        .zip(vorticity.par_iter_mut())
        .enumerate()
        .with_min_len(256)
        .for_each(|(i, (d, w))| {
            (*d, *w) = if state.particles.kind[i] == Kind::Fluid {
                let g = velocity_gradient(state, pairs, i);
                let spin: Matrix<D> = Matrix(std::array::from_fn(|r| {
                    std::array::from_fn(|c| g.0[r][c] - g.0[c][r])
                }));
                (symmetric_part(&g), invariant(&spin))
            } else {
                (Matrix::zero(), 0.0)
            };
        });
    s.particles.vorticity = vorticity;
    for (rate, d) in s.particles.strain_rate.iter_mut().zip(tensor.iter()) {
        *rate = invariant(d);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn simple_shear_has_unit_invariant_per_unit_rate() {
        // u = (γ y, 0): G = [[0, γ], [0, 0]], D = [[0, γ], [γ, 0]], |D| = γ.
        let g = Matrix([[0.0, 3.0], [0.0, 0.0]]);
        assert!((invariant(&symmetric_part(&g)) - 3.0).abs() < 1e-14);
        // Pure extension u = (εx, −εy): D = diag(2ε, −2ε), |D| = 2ε.
        let e = Matrix([[0.5, 0.0], [0.0, -0.5]]);
        assert!((invariant(&symmetric_part(&e)) - 1.0).abs() < 1e-14);
    }
}
