//! Numerical runaways (beyond the paper, off by default): a fluid particle inside the fluid
//! that is faster than any speed the case can reach physically has been thrown by the
//! projection, whose discrete operators do not match near cavities and walls
//! (docs/validation.md, Lituya: its speed grows by a fixed factor every step, whatever Δt is,
//! and one such particle then holds Δt at 10⁻⁶ s). Its velocity is replaced by the
//! kernel-weighted mean of its fluid neighbours', and the reset is counted. Splash droplets,
//! with fewer than `MIN_FLUID_NEIGHBOURS`, move ballistically and are left alone.

use crate::neighbours::PairList;
use crate::particles::Kind;
use crate::state::State;
use crate::vector::Vector;
use rayon::prelude::*;

/// A particle with fewer fluid neighbours than this is splash, not a runaway inside the fluid.
pub const MIN_FLUID_NEIGHBOURS: usize = 5;

/// Resets every fluid particle faster than `settings.runaway_speed` (when > 0) that has at
/// least `MIN_FLUID_NEIGHBOURS` fluid neighbours in `pairs`; returns how many were reset.
pub fn reset<const D: usize>(s: &mut State<D>, pairs: &PairList<D>) -> usize {
    let limit = s.settings.runaway_speed;
    if limit <= 0.0 {
        return 0;
    }
    let p = &s.particles;
    let resets: Vec<(usize, Vector<D>)> = (0..p.len())
        .into_par_iter()
        .with_min_len(1024)
        .filter(|&i| p.kind[i] == Kind::Fluid && p.velocity[i].norm() > limit)
        .filter_map(|i| {
            let (mut sum, mut weight, mut count) = (Vector::<D>::zero(), 0.0, 0);
            for k in pairs.range(i) {
                let j = pairs.neighbour[k] as usize;
                if j != i && p.kind[j] == Kind::Fluid {
                    sum += p.velocity[j] * pairs.w(k);
                    weight += pairs.w(k);
                    count += 1;
                }
            }
            (count >= MIN_FLUID_NEIGHBOURS && weight > 0.0).then(|| (i, sum * (1.0 / weight)))
        })
        .collect();
    for &(i, u) in &resets {
        s.particles.velocity[i] = u;
    }
    resets.len()
}
