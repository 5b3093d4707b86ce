//! Free-surface detection by the divergence of position (paper §2.2; Lee et al. 2008):
//! (∇·r)_i = −Σ_j V_j r_ij·∇_i W_ij, which is ≈ D inside the fluid and drops at the surface.

use crate::neighbours::PairList;
use crate::particles::{Kind, Particles};
use crate::vector::Vector;
use rayon::prelude::*;

/// Particles with fewer neighbours than this are free-surface (splash) whatever ∇·r says.
pub const MIN_NEIGHBOURS: usize = 8;

/// The usual threshold on ∇·r: 1.5 in 2D (a flat surface row gives 1.22, the row below 1.74),
/// 2.4 in 3D (1.94 / 2.72) for the quintic kernel with h = 1.3 dx.
pub fn default_threshold(dimension: usize) -> f64 {
    if dimension == 3 { 2.4 } else { 1.5 }
}

/// ∇·r for every non-dummy particle (sum over all neighbours, walls included).
pub fn divergence_of_position<const D: usize>(p: &Particles<D>, pairs: &PairList<D>, out: &mut [f64]) {
    out.par_iter_mut().enumerate().for_each(|(i, div)| {
        if p.kind[i] == Kind::Dummy {
            *div = D as f64;
            return;
        }
        let mut s = 0.0;
        for k in pairs.range(i) {
            let j = pairs.neighbour[k] as usize;
            s -= p.volume[j] * pairs.f[k] * pairs.rij[k].norm_squared();
        }
        *div = s;
    });
}

/// Computes ∇·r and flags fluid particles below `threshold` (or with too few neighbours).
pub fn detect<const D: usize>(p: &mut Particles<D>, pairs: &PairList<D>, threshold: f64) {
    let mut div = std::mem::take(&mut p.div_position);
    divergence_of_position(p, pairs, &mut div);
    p.div_position = div;
    let (kind, div, flag) = (&p.kind, &p.div_position, &mut p.free_surface);
    flag.par_iter_mut().enumerate().for_each(|(i, f)| {
        *f = kind[i] == Kind::Fluid && (div[i] < threshold || pairs.range(i).len() < MIN_NEIGHBOURS);
    });
}

/// Unit outward normal −Σ_j V_j ∇_i W_ij / |…| (zero where the sum vanishes).
pub fn outward_normal<const D: usize>(p: &Particles<D>, pairs: &PairList<D>, i: usize) -> Vector<D> {
    let mut n = Vector::zero();
    for k in pairs.range(i) {
        let j = pairs.neighbour[k] as usize;
        n -= pairs.rij[k] * (p.volume[j] * pairs.f[k]);
    }
    n.normalized_or_zero()
}
