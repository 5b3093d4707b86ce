//! The pairs within the kernel support, in CSR form, with their displacement and kernel values.

use crate::vector::Vector;
use rayon::prelude::*;

/// Pairs (i, j) with |r_ij| < support, in CSR form: the neighbours of i are
/// `offsets[i]..offsets[i + 1]`. i itself is not in its own list.
#[derive(Default, Debug)]
pub struct PairList<const D: usize> {
    pub offsets: Vec<u32>,
    pub neighbour: Vec<u32>,
    /// r_ij = r_i − r_j (minimum image).
    pub rij: Vec<Vector<D>>,
    /// W(r_ij).
    pub w: Vec<f64>,
    /// F(r_ij) = (dW/dr)/r, so that ∇_i W_ij = F r_ij.
    pub f: Vec<f64>,
}

impl<const D: usize> PairList<D> {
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
                    .map(|k| self.rij[k].norm_squared())
                    .fold(f64::INFINITY, f64::min)
            })
            .reduce(|| f64::INFINITY, f64::min)
            .sqrt()
    }
}
