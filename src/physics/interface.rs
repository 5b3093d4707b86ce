//! Where a particle stands relative to the interface with another phase, and the density of a
//! path across it, for the pressure terms' pair densities (`pressure`).
//!
//! A fluid at rest in layers is in discrete equilibrium only if every pair's pressure difference
//! is g times the same density profile integrated along the pair's path: the pair densities
//! must be secants of one hydrostatic pressure. With the colour-smoothed ρ̃ (paper eq. 28) the
//! profile between two particles is only known at their ends, and its cubic estimate misses the
//! integral by up to 0.5 % of g at the interface rows of a two-layer tank, which nothing in the
//! divergence-free projection resists (docs/validation.md, two-phase hydrostatic). `sharp`
//! instead joins the particles' own densities where the path crosses the interface, located
//! from the share of each particle's own phase in its support: exact for a flat interface on
//! the lattice, whatever the path.

use crate::kernel::Quintic;
use crate::neighbours::PairList;
use crate::particles::{Kind, Particles};
use crate::state::State;
use rayon::prelude::*;

/// Which density the pressure terms' pairs see across an interface between phases.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Deserialize, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum InterfaceDensity {
    /// The mean of the colour-smoothed ρ̃ along the path, from its values and gradients at
    /// both ends (a cubic).
    #[default]
    Smoothed,
    /// The particles' own densities, joined where the path crosses the interface.
    Sharp,
}

/// The share of its own phase in the kernel support of a lattice particle at (k + ½) dx from a
/// flat interface midway between two lattice rows, k = 0, 1, …, with that distance: (share,
/// distance) pairs rising from (½, 0) to (1, 3h), where the support stops reaching the
/// interface.
pub fn flat_interface_shares<const D: usize>(kernel: &Quintic<D>, dx: f64) -> Vec<(f64, f64)> {
    let reach = (kernel.support() / dx).ceil() as i64;
    let offsets = || -reach..=reach;
    // Kernel weight of lattice row (2D) or plane (3D) n, counted from the particle's.
    let row_weight = |n: i64| -> f64 {
        let w = |m2: i64| kernel.w(dx * ((m2 + n * n) as f64).sqrt());
        match D {
            1 => w(0),
            2 => offsets().map(|m| w(m * m)).sum(),
            _ => offsets()
                .flat_map(|m| offsets().map(move |l| m * m + l * l))
                .map(w)
                .sum(),
        }
    };
    let rows: Vec<f64> = offsets().map(row_weight).collect();
    let total: f64 = rows.iter().sum();
    let mut table = vec![(0.5, 0.0)];
    for k in 0..reach {
        // Own rows: from k rows beyond the particle's row (toward the interface) outward.
        let share = rows[(reach - k) as usize..].iter().sum::<f64>() / total;
        let distance = (k as f64 + 0.5) * dx;
        if share >= 1.0 - 1e-12 || distance >= kernel.support() {
            break;
        }
        table.push((share, distance));
    }
    table.push((1.0, kernel.support()));
    table
}

/// The distance to the interface for a share `own` of the particle's phase in its support,
/// interpolated in `flat_interface_shares`: 0 at a share of ½ or less, infinite at 1 (no other
/// phase in the support).
pub fn distance(table: &[(f64, f64)], own: f64) -> f64 {
    if own >= 1.0 {
        return f64::INFINITY;
    }
    let upper = table.partition_point(|&(share, _)| share < own);
    if upper == 0 {
        return 0.0;
    }
    let ((c0, d0), (c1, d1)) = (table[upper - 1], table[upper.min(table.len() - 1)]);
    if c1 <= c0 {
        return d1;
    }
    d0 + (d1 - d0) * (own - c0) / (c1 - c0)
}

/// The fluid beside a wall particle: the majority phase among its fluid neighbours and the mean
/// own density of that phase's particles there.
#[derive(Clone, Copy)]
struct WallSide {
    phase: u16,
    density: f64,
}

/// Writes where every fluid and wall particle stands relative to an interface (for `Sharp`):
/// `interface_distance` from the share of the particle's phase in its support, and for walls
/// `side_density`. A wall takes the phase and density of the fluid beside it, and walls and
/// dummies count as that fluid in every share, so that a support cut by a wall reads the same
/// share as a full one (the wall and dummy layers continue the lattice).
///
/// Each particle's distance then follows that estimate over `solver.interface_relaxation_time`:
/// the interface is a material surface, so a particle's distance to it changes only as the
/// fluid strains, while the estimate also answers the particle's own jitter. Taken at once,
/// that answer feeds back: a heavy particle that sinks a little reads a larger distance, its
/// pairs a heavier path, and less support, and it sinks further (the interface pairs of a
/// layered tank at rest part at an e-folding time of 0.15 s; docs/validation.md).
pub fn locate<const D: usize>(s: &mut State<D>, pairs: &PairList<D>, dt: f64) {
    let shares = flat_interface_shares(&s.kernel, s.settings.dx);
    let (p, phases) = (&s.particles, s.materials.len());
    let w0 = s.kernel.w(0.0);
    let walls: Vec<Option<WallSide>> = (0..p.len())
        .into_par_iter()
        .with_min_len(256)
        // Per-phase sums in buffers kept per task, not allocated per particle.
        .map_init(
            || (vec![0.0; phases], vec![0.0; phases]),
            |(weight, mass), w| {
                if p.kind[w] != Kind::Wall {
                    return None;
                }
                weight.fill(0.0);
                mass.fill(0.0);
                for k in pairs.range(w) {
                    let j = pairs.neighbour[k] as usize;
                    if p.kind[j] == Kind::Fluid {
                        let wj = p.volume[j] * pairs.w(k);
                        weight[p.phase[j] as usize] += wj;
                        mass[p.phase[j] as usize] += wj * p.density[j];
                    }
                }
                let side = (0..phases).max_by(|&a, &b| weight[a].total_cmp(&weight[b]))?;
                (weight[side] > 0.0).then(|| WallSide {
                    phase: side as u16,
                    density: mass[side] / weight[side],
                })
            },
        )
        .collect();
    // The phase a particle counts as in a share: its own, or for a wall or dummy that of the
    // fluid beside its wall (none: no fluid near).
    let phase_of = |j: usize| -> Option<u16> {
        match p.kind[j] {
            Kind::Fluid => Some(p.phase[j]),
            Kind::Wall => walls[j].map(|side| side.phase),
            Kind::Dummy => walls[p.wall_owner[j] as usize].map(|side| side.phase),
        }
    };
    let located: Vec<(f64, f64)> = (0..p.len())
        .into_par_iter()
        .with_min_len(256)
        .map(|i| {
            let (Some(phase), false) = (phase_of(i), p.kind[i] == Kind::Dummy) else {
                return (f64::INFINITY, p.density[i]);
            };
            let self_weight = p.volume[i] * w0;
            let (mut own, mut total) = (self_weight, self_weight);
            for k in pairs.range(i) {
                let j = pairs.neighbour[k] as usize;
                let Some(phase_j) = phase_of(j) else { continue };
                let wj = p.volume[j] * pairs.w(k);
                total += wj;
                if phase_j == phase {
                    own += wj;
                }
            }
            let side_density = walls[i].map_or(p.density[i], |side| side.density);
            (distance(&shares, own / total), side_density)
        })
        .collect();
    let time = s.settings.interface_relaxation_time;
    // The first step, or no relaxation: the estimate itself.
    let follow = if s.step == 0 || time == 0.0 {
        1.0
    } else {
        (dt / time).min(1.0)
    };
    let p = &mut s.particles;
    for (i, (d, side_density)) in located.into_iter().enumerate() {
        let (old, same_phase) = (
            p.interface_distance[i],
            walls[i].is_none_or(|side| side.phase == p.phase[i]),
        );
        // A particle that enters or leaves the interface's reach, or a wall whose fluid
        // changed phase, takes the estimate at once.
        p.interface_distance[i] = if old.is_finite() && d.is_finite() && same_phase {
            old + follow * (d - old)
        } else {
            d
        };
        p.side_density[i] = side_density;
        if let Some(side) = walls[i] {
            p.phase[i] = side.phase;
        }
    }
}

/// The sharp path density from fluid particle i to neighbour j. Two particles of one phase:
/// the mean of their own densities; of two phases: the share d_i/(d_i + d_j) of the path on
/// i's side. A wall stands for the fluid beside it (`locate`), a dummy for its wall's.
pub fn sharp_path_density<const D: usize>(p: &Particles<D>, i: usize, j: usize) -> f64 {
    let own_i = p.density[i];
    let (j, own_j) = match p.kind[j] {
        Kind::Fluid => (j, p.density[j]),
        Kind::Wall => (j, p.side_density[j]),
        Kind::Dummy => {
            let w = p.wall_owner[j] as usize;
            (w, p.side_density[w])
        }
    };
    if p.phase[i] == p.phase[j] {
        return 0.5 * (own_i + own_j);
    }
    let (d_i, d_j) = (p.interface_distance[i], p.interface_distance[j]);
    let span = d_i + d_j;
    let t = if span > 0.0 && span.is_finite() {
        d_i / span
    } else {
        0.5
    };
    t * own_i + (1.0 - t) * own_j
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_share_table_rises_from_half_at_the_interface_to_one_at_the_support() {
        let kernel = Quintic::<2>::new(1.3);
        let table = flat_interface_shares(&kernel, 1.0);
        assert_eq!(table.first(), Some(&(0.5, 0.0)));
        assert_eq!(table.last(), Some(&(1.0, kernel.support())));
        assert!(table.windows(2).all(|w| w[1].0 > w[0].0 && w[1].1 > w[0].1));
        // The nearest row: the rows beyond the interface carry under half the weight.
        assert!(table[1].0 > 0.6 && table[1].0 < 0.9, "{table:?}");
        for &(share, d) in &table[1..table.len() - 1] {
            assert!((distance(&table, share) - d).abs() < 1e-12);
        }
        assert_eq!(distance(&table, 0.3), 0.0);
        assert_eq!(distance(&table, 1.0), f64::INFINITY);
        let between = distance(&table, 0.5 * (table[1].0 + table[2].0));
        assert!(between > 0.5 && between < 1.5);
    }
}
