//! Strain rate (paper eqs. 17–19). Eq. 19 writes each derivative as a finite difference along
//! a particle pair, (u_i − u_j)(x_i − x_j)/r_ij²; here the pairs' differences are combined by a
//! kernel-weighted least-squares fit, G_i = A_i M_i⁻¹ with A_i = Σ_j V_j W_ij u_ij ⊗ r_ij / r_ij²
//! and M_i = Σ_j V_j W_ij r_ij ⊗ r_ij / r_ij², which is exact for linear velocity fields at any
//! particle arrangement (on a regular lattice M = I/d and it is the plain average of eq. 19).
//! Then D = G + Gᵀ and |D| = √(½ D:D).
//!
//! At a yield surface the fit straddles the plug and the sheared fluid beside it, and lends the
//! plug's edge rows the shear of their neighbours: their bilinear viscosity leaves its plateau,
//! they shear, and the plug comes out about 3 dx too narrow (docs/validation.md). With
//! `viscous.yield_surface = "one_sided"` a particle whose law has a plateau is fitted also on
//! each half of its support, split across the direction in which u varies most; where one half
//! is unyielded (|D| at most the law's plateau rate) that half's fit is taken, as the side the
//! smoothing did not smear. Elsewhere the central fit stands.

use crate::neighbours::PairList;
use crate::particles::Kind;
use crate::physics::free_surface::fills;
use crate::physics::{saturation, walls};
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

/// Where the strain rate is fitted at a particle whose rheology has a yield plateau.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Deserialize, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum YieldSurface {
    /// Over the whole support (eq. 19), everywhere.
    #[default]
    Central,
    /// Over the unyielded half of the support where there is one (module notes).
    OneSided,
}

/// The least-squares velocity gradient of eq. 19 at fluid particle i, with walls seen through
/// their boundary condition; zero for a particle with too few pairs to fit (not sheared).
fn velocity_gradient<const D: usize>(s: &State<D>, pairs: &PairList<D>, i: usize) -> Matrix<D> {
    fit(s, pairs, i, None).unwrap_or_else(Matrix::zero)
}

/// The gradient of `velocity_gradient`, or the fit of an unyielded half of the support when
/// `unyielded_rate` is given and one half's |D| is at most it.
fn gradient_at_yield_surface<const D: usize>(
    s: &State<D>,
    pairs: &PairList<D>,
    i: usize,
    unyielded_rate: Option<f64>,
) -> Matrix<D> {
    let central = velocity_gradient(s, pairs, i);
    let Some(rate) = unyielded_rate else {
        return central;
    };
    let Some(direction) = steepest_direction(&central) else {
        return central;
    };
    let mut best = (invariant(&symmetric_part(&central)), central);
    for side in [direction, -direction] {
        // A half with too few pairs to fit (a free surface) is no evidence of a plug.
        if let Some(g) = fit(s, pairs, i, Some(side)) {
            let half_rate = invariant(&symmetric_part(&g));
            if half_rate <= rate && half_rate < best.0 {
                best = (half_rate, g);
            }
        }
    }
    best.1
}

/// The unit vector n along which u changes fastest, |G n| largest: the leading eigenvector of
/// GᵀG, by power iteration from its largest column. `None` for a uniform flow.
fn steepest_direction<const D: usize>(g: &Matrix<D>) -> Option<Vector<D>> {
    let gtg: Matrix<D> = Matrix(std::array::from_fn(|r| {
        std::array::from_fn(|c| (0..D).map(|q| g.0[q][r] * g.0[q][c]).sum())
    }));
    let start = (0..D).max_by(|&a, &b| gtg.0[a][a].total_cmp(&gtg.0[b][b]))?;
    let mut n = Vector(std::array::from_fn(|r| gtg.0[r][start]));
    for _ in 0..16 {
        let length = n.norm();
        if !length.is_finite() || length <= 0.0 {
            return None;
        }
        n = gtg.mul_vec(&(n * (1.0 / length)));
    }
    let length = n.norm();
    (length > 0.0).then(|| n * (1.0 / length))
}

/// The least-squares fit G_i = A_i M_i⁻¹ over the support, or over its half on the side of
/// `half` (the neighbours j with (r_j − r_i)·n ≥ 0); `None` where M_i is near singular.
fn fit<const D: usize>(
    s: &State<D>,
    pairs: &PairList<D>,
    i: usize,
    half: Option<Vector<D>>,
) -> Option<Matrix<D>> {
    let p = &s.particles;
    let (mut a, mut m) = (Matrix::<D>::zero(), Matrix::<D>::zero());
    let ui = p.velocity[i];
    for k in pairs.range(i) {
        let j = pairs.neighbour[k] as usize;
        if !fills(p, j) {
            continue;
        }
        let r: Vector<D> = pairs.rij(i, k);
        // r_ij = r_i − r_j; the neighbours level with i belong to both halves.
        if half.is_some_and(|n| r.dot(&n) > 1e-9 * r.norm()) {
            continue;
        }
        let condition = (p.kind[j] != Kind::Fluid).then(|| walls::condition_for(s, i, j));
        // The log-law profile is not linear down to the wall: fit the fluid alone.
        if condition == Some(WallCondition::LogLaw) {
            continue;
        }
        let weight = p.volume[j] * pairs.w(k) / r.norm_squared();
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
    // An isolated particle has no usable pairs.
    let trace: f64 = (0..D).map(|c| m.0[c][c]).sum::<f64>() / D as f64;
    if trace <= 0.0 || m.determinant() < 1e-3 * trace.powi(D as i32) {
        return None;
    }
    let inverse = m.inverse()?;
    Some(Matrix(std::array::from_fn(|r| {
        std::array::from_fn(|c| (0..D).map(|q| a.0[r][q] * inverse.0[q][c]).sum())
    })))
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
    let one_sided = state.settings.yield_surface == YieldSurface::OneSided;
    tensor
        .par_iter_mut()
        .zip(vorticity.par_iter_mut())
        .enumerate()
        .with_min_len(256)
        .for_each(|(i, (d, w))| {
            (*d, *w) = if state.particles.kind[i] == Kind::Fluid {
                let unyielded_rate = one_sided
                    .then(|| {
                        let material = &state.materials[state.particles.phase[i] as usize];
                        let fraction = saturation::fraction_of(state, i);
                        material.law_at(fraction).rheology.unyielded_rate()
                    })
                    .flatten();
                let g = gradient_at_yield_surface(state, pairs, i, unyielded_rate);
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

    #[test]
    fn the_steepest_direction_is_across_the_shear() {
        // u = (γ y, 0) changes along y only.
        let n = steepest_direction(&Matrix([[0.0, 3.0], [0.0, 0.0]])).expect("sheared");
        assert!((n.0[1].abs() - 1.0).abs() < 1e-12 && n.0[0].abs() < 1e-12);
        // u = (0, γ (x + y)) changes fastest along (1, 1)/√2.
        let n = steepest_direction(&Matrix([[0.0, 0.0], [2.0, 2.0]])).expect("sheared");
        assert!((n.0[0].abs() - 0.5f64.sqrt()).abs() < 1e-12);
        assert!((n.0[0] - n.0[1]).abs() < 1e-12);
        assert!(steepest_direction(&Matrix::<2>::zero()).is_none());
    }
}
