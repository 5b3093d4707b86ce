//! The pairs within the kernel support, in CSR form, with their kernel values; the displacement
//! of a pair is recomputed from the positions the list was filled at.

use super::domain::Domain;
use crate::vector::Vector;
use rayon::prelude::*;

/// Pairs (i, j) with |r_ij| < support, in CSR form: the neighbours of i are
/// `offsets[i]..offsets[i + 1]`. i itself is not in its own list.
#[derive(Debug)]
pub struct PairList<const D: usize> {
    pub offsets: Vec<u32>,
    pub neighbour: Vec<u32>,
    /// The positions the pairs were found at, for r_ij: one vector a particle instead of one a
    /// pair (16 of the 36 bytes a pair took in 2D), and the positions may move on in the step.
    pub(super) filled_at: Vec<Vector<D>>,
    domain: Domain<D>,
    /// Whether any axis is periodic: else r_ij is a plain difference (the minimum image's
    /// checks, at every use of every pair, cost more than the difference itself).
    periodic: bool,
    /// W(r_ij) of every pair, in single precision (read as f64 by `w(k)`): 4 bytes a pair
    /// less to write at every fill and to read at every kernel sum, for a relative rounding of
    /// 6 × 10⁻⁸, far below the kernel sums' own error.
    pub(super) w: Vec<f32>,
    /// F(r_ij) = (dW/dr)/r, so that ∇_i W_ij = F r_ij, in single precision as `w`.
    pub(super) f: Vec<f32>,
}

impl<const D: usize> PairList<D> {
    pub fn new(domain: Domain<D>) -> Self {
        PairList {
            offsets: Vec::new(),
            neighbour: Vec::new(),
            filled_at: Vec::new(),
            domain,
            periodic: domain.periodic.iter().any(|&p| p),
            w: Vec::new(),
            f: Vec::new(),
        }
    }

    /// r_ij = r_i − r_j (minimum image) of pair slot k of particle i, at the positions the
    /// list was filled at: the value the fill computed, bit for bit.
    #[inline(always)]
    pub fn rij(&self, i: usize, k: usize) -> Vector<D> {
        let j = self.neighbour[k] as usize;
        let (a, b) = (&self.filled_at[i], &self.filled_at[j]);
        if self.periodic {
            self.domain.displacement(a, b)
        } else {
            *a - *b
        }
    }

    /// W(r_ij) of pair slot k.
    #[inline(always)]
    pub fn w(&self, k: usize) -> f64 {
        f64::from(self.w[k])
    }

    /// F(r_ij) = (dW/dr)/r of pair slot k: ∇_i W_ij = F r_ij.
    #[inline(always)]
    pub fn f(&self, k: usize) -> f64 {
        f64::from(self.f[k])
    }

    #[inline]
    pub fn range(&self, i: usize) -> std::ops::Range<usize> {
        self.offsets[i] as usize..self.offsets[i + 1] as usize
    }
    pub fn pair_count(&self) -> usize {
        self.neighbour.len()
    }

    /// The smallest |r_ij| over pairs whose both particles pass `keep` (∞ if none).
    pub fn closest(&self, keep: impl Fn(usize) -> bool + Sync) -> f64 {
        (0..self.offsets.len().saturating_sub(1))
            .into_par_iter()
            .with_min_len(1024)
            .filter(|&i| keep(i))
            .map(|i| {
                self.range(i)
                    .filter(|&k| keep(self.neighbour[k] as usize))
                    .map(|k| self.rij(i, k).norm_squared())
                    .fold(f64::INFINITY, f64::min)
            })
            .reduce(|| f64::INFINITY, f64::min)
            .sqrt()
    }
}
