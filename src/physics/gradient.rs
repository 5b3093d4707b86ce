//! Kernel-gradient correction and gradients of particle fields.
//!
//! L_i = (Σ_j V_j r_ji ⊗ ∇_i W_ij)⁻¹ makes the difference-form gradient
//! Σ_j V_j (f_j − f_i) L_i ∇_i W_ij exact for linear fields (Bonet & Lok 1999). Sums run over
//! filled neighbours only (fluid and wet walls; see `free_surface::fills`).

use crate::neighbours::PairList;
use crate::particles::{Kind, Particles};
use crate::physics::free_surface::{self, fills};
use crate::vector::{Matrix, Vector};
use rayon::prelude::*;

/// Below this determinant of the uncorrected moment matrix (1 in the bulk) the correction is
/// ill-conditioned (splash, corners) and the identity is used instead.
pub const MIN_MOMENT_DETERMINANT: f64 = 0.1;

/// L_i for every particle; the identity everywhere when `enabled` is false.
pub fn correction_matrices<const D: usize>(
    p: &Particles<D>,
    pairs: &PairList<D>,
    enabled: bool,
    out: &mut Vec<Matrix<D>>,
) {
    out.resize(p.len(), Matrix::identity());
    out.par_iter_mut()
        .enumerate()
        .for_each(|(i, l)| *l = correction_matrix_at(p, pairs, enabled, i));
}

/// ∇·r (`free_surface::divergence_of_position`, into `p.div_position`) and L_i
/// (`correction_matrices`) of every particle in one pass: both sum over the same filled
/// neighbours, so the second sum reads the particle's pairs from cache instead of streaming the
/// pair list again. Each keeps its own order and arithmetic, so the results are those of the
/// two passes to the bit.
pub fn position_sums<const D: usize>(
    p: &mut Particles<D>,
    pairs: &PairList<D>,
    enabled: bool,
    correction: &mut Vec<Matrix<D>>,
) {
    let mut div_position = std::mem::take(&mut p.div_position);
    div_position.resize(p.len(), 0.0);
    correction.resize(p.len(), Matrix::identity());
    let q = &*p;
    div_position
        .par_iter_mut()
        .zip(correction.par_iter_mut())
        .enumerate()
        .for_each(|(i, (div, l))| {
            *div = free_surface::divergence_of_position_at(q, pairs, i);
            *l = correction_matrix_at(q, pairs, enabled, i);
        });
    p.div_position = div_position;
}

/// L_i of particle i (the identity at a dummy, or when `enabled` is false).
#[inline(always)]
fn correction_matrix_at<const D: usize>(
    p: &Particles<D>,
    pairs: &PairList<D>,
    enabled: bool,
    i: usize,
) -> Matrix<D> {
    if p.kind[i] == Kind::Dummy || !enabled {
        return Matrix::identity();
    }
    let mut m = Matrix::zero();
    for k in pairs.range(i) {
        let j = pairs.neighbour[k] as usize;
        if !fills(p, j) {
            continue;
        }
        let r = pairs.rij(i, k);
        // r_ji ⊗ ∇_i W_ij = −F r_ij ⊗ r_ij
        m = m.add(&r.outer(&r).scale(-p.volume[j] * pairs.f(k)));
    }
    if m.determinant() > MIN_MOMENT_DETERMINANT {
        m.inverse().unwrap_or_else(Matrix::identity)
    } else {
        Matrix::identity()
    }
}

/// Corrected kernel gradient L_i ∇_i W_ij for pair slot k of particle i.
#[inline(always)]
pub fn corrected_grad<const D: usize>(
    l: &Matrix<D>,
    pairs: &PairList<D>,
    i: usize,
    k: usize,
) -> Vector<D> {
    l.mul_vec(&(pairs.rij(i, k) * pairs.f(k)))
}

/// ∇v of a vector field at particle i: [a][b] = ∂v_a/∂x_b, over filled neighbours, using
/// `value_of(i, j)` for the value j has as i sees it; zero except at fluid particles. `visit`
/// sees each neighbour value summed (a limiter takes their range).
#[inline(always)]
pub fn vector_gradient_at<const D: usize>(
    p: &Particles<D>,
    pairs: &PairList<D>,
    correction: &[Matrix<D>],
    value_of: impl Fn(usize, usize) -> Vector<D>,
    i: usize,
    mut visit: impl FnMut(&Vector<D>),
) -> Matrix<D> {
    let mut g = Matrix::zero();
    if p.kind[i] != Kind::Fluid {
        return g;
    }
    let vi = value_of(i, i);
    for k in pairs.range(i) {
        let j = pairs.neighbour[k] as usize;
        if !fills(p, j) {
            continue;
        }
        let vj = value_of(i, j);
        let gw = corrected_grad(&correction[i], pairs, i, k);
        g = g.add(&(vj - vi).outer(&gw).scale(p.volume[j]));
        visit(&vj);
    }
    g
}

/// Corrected gradient of a scalar field at particle i, using `value_of(j)`; neighbours whose
/// value is `None` are left out.
pub fn scalar_gradient<const D: usize>(
    p: &Particles<D>,
    pairs: &PairList<D>,
    correction: &[Matrix<D>],
    value_of: impl Fn(usize) -> Option<f64>,
    i: usize,
) -> Vector<D> {
    let [g] = scalar_gradients_at(
        p,
        pairs,
        correction,
        |j| value_of(j).map(|v| [v]),
        i,
        |_| {},
    );
    g
}

/// Corrected gradients of K scalar fields at particle i in one pass over its pairs, using
/// `value_of(j)` for particle j's K values; neighbours whose values are `None` are left out.
/// `visit` sees the values of every neighbour summed (a limiter takes their range), and each
/// field's sum runs in pair order, as alone.
#[inline(always)]
pub fn scalar_gradients_at<const D: usize, const K: usize>(
    p: &Particles<D>,
    pairs: &PairList<D>,
    correction: &[Matrix<D>],
    value_of: impl Fn(usize) -> Option<[f64; K]>,
    i: usize,
    mut visit: impl FnMut(&[f64; K]),
) -> [Vector<D>; K] {
    let mut g = [Vector::zero(); K];
    let Some(fi) = value_of(i) else {
        return g;
    };
    for k in pairs.range(i) {
        let j = pairs.neighbour[k] as usize;
        if let Some(fj) = value_of(j).filter(|_| fills(p, j)) {
            let gw = corrected_grad(&correction[i], pairs, i, k);
            for (g, (a, b)) in g.iter_mut().zip(fj.iter().zip(&fi)) {
                *g += gw * (p.volume[j] * (a - b));
            }
            visit(&fj);
        }
    }
    g
}
