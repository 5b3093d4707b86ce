//! Free-surface detection by the divergence of position (paper §2.2; Lee et al. 2008):
//! (∇·r)_i = −Σ_j V_j r_ij·∇_i W_ij, which is ≈ D inside the fluid and drops at the surface.
//!
//! Walls count as filled space only where they are wet: a wall particle above the water line
//! (dry) is empty space for the fluid beside it, so the fluid's corner at a wall is detected as
//! surface and the dry wall takes p = 0 like the surface it borders.

use crate::neighbours::PairList;
use crate::particles::{Kind, Particles};
use crate::vector::Vector;
use rayon::prelude::*;

/// Particles with fewer neighbours than this are free-surface (splash) whatever ∇·r says.
pub const MIN_NEIGHBOURS: usize = 8;

/// A wall particle is wet when a fluid particle lies within this many dx of the place the
/// first fluid layer would occupy in front of it (dx/2 off the wall surface).
pub const WET_DISTANCE_DX: f64 = 0.75;

/// Whether neighbour j counts as filled space: fluid, or a wet wall or dummy. Every corrected
/// kernel sum (∇·r, L_i, gradients, the PPE) runs over this set, so that they stay exact for
/// linear fields at a contact line.
#[inline]
pub fn fills<const D: usize>(p: &Particles<D>, j: usize) -> bool {
    p.kind[j] == Kind::Fluid || !p.free_surface[j]
}

/// ∇·r for every non-dummy particle, over fluid and wet-wall neighbours (wall flags must be
/// current).
pub fn divergence_of_position<const D: usize>(
    p: &Particles<D>,
    pairs: &PairList<D>,
    out: &mut [f64],
) {
    out.par_iter_mut()
        .enumerate()
        .for_each(|(i, div)| *div = divergence_of_position_at(p, pairs, i));
}

/// ∇·r of particle i (D at a dummy, which has no neighbours of its own).
#[inline(always)]
pub fn divergence_of_position_at<const D: usize>(
    p: &Particles<D>,
    pairs: &PairList<D>,
    i: usize,
) -> f64 {
    if p.kind[i] == Kind::Dummy {
        return D as f64;
    }
    let mut s = 0.0;
    for k in pairs.range(i) {
        let j = pairs.neighbour[k] as usize;
        if fills(p, j) {
            s -= p.volume[j] * pairs.f(k) * pairs.rij(i, k).norm_squared();
        }
    }
    s
}

/// Flags dry walls (and their dummies), then computes ∇·r and flags fluid particles below
/// `threshold` or with too few neighbours.
pub fn detect<const D: usize>(p: &mut Particles<D>, pairs: &PairList<D>, threshold: f64, dx: f64) {
    flag_dry_walls(p, pairs, dx);
    let mut div = std::mem::take(&mut p.div_position);
    divergence_of_position(p, pairs, &mut div);
    p.div_position = div;
    flag_fluid_surface(p, pairs, threshold);
}

/// The first part of `detect`: a wall particle (and its dummies) is dry, so free surface, when
/// no fluid particle lies near the place the first fluid layer would take in front of it.
pub fn flag_dry_walls<const D: usize>(p: &mut Particles<D>, pairs: &PairList<D>, dx: f64) {
    let wet_distance2 = (WET_DISTANCE_DX * dx).powi(2);
    let Particles {
        kind,
        position,
        wall_point,
        wall_normal,
        wall_owner,
        free_surface,
        ..
    } = p;
    free_surface
        .par_iter_mut()
        .enumerate()
        .for_each(|(i, flag)| {
            if kind[i] != Kind::Wall {
                *flag = false;
                return;
            }
            // Front point relative to the wall particle: on the surface, then dx/2 out.
            let front = wall_point[i] - position[i] + wall_normal[i] * (0.5 * dx);
            *flag = !pairs.range(i).any(|k| {
                kind[pairs.neighbour[k] as usize] == Kind::Fluid
                    && (-pairs.rij(i, k) - front).norm_squared() < wet_distance2
            });
        });
    // A dummy takes its wall particle's flag, set above.
    for i in 0..kind.len() {
        if kind[i] == Kind::Dummy {
            free_surface[i] = free_surface[wall_owner[i] as usize];
        }
    }
}

/// The last part of `detect`, once ∇·r is current: fluid particles below `threshold`, or with
/// fewer than `MIN_NEIGHBOURS` neighbours, are free surface.
pub fn flag_fluid_surface<const D: usize>(
    p: &mut Particles<D>,
    pairs: &PairList<D>,
    threshold: f64,
) {
    let Particles {
        kind,
        div_position,
        free_surface,
        ..
    } = p;
    free_surface
        .par_iter_mut()
        .enumerate()
        .filter(|(i, _)| kind[*i] == Kind::Fluid)
        .for_each(|(i, flag)| {
            *flag = pairs.range(i).len() < MIN_NEIGHBOURS || div_position[i] < threshold;
        });
}

/// Unit outward normal −Σ_j V_j ∇_i W_ij / |…| (zero where the sum vanishes).
pub fn outward_normal<const D: usize>(
    p: &Particles<D>,
    pairs: &PairList<D>,
    i: usize,
) -> Vector<D> {
    let mut n = Vector::zero();
    for k in pairs.range(i) {
        let j = pairs.neighbour[k] as usize;
        n -= pairs.rij(i, k) * (p.volume[j] * pairs.f(k));
    }
    n.normalized_or_zero()
}
