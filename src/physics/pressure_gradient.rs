//! The velocity correction uⁿ⁺¹ = u* − Δt ∇p/ρ (paper eq. 9) and its pressure gradient, in
//! the difference form with the kernel-gradient correction, and the pair density that it and
//! the PPE share.

use crate::neighbours::PairList;
use crate::particles::{Kind, Particles};
use crate::physics::free_surface::fills;
use crate::physics::gradient::corrected_grad;
use crate::physics::interface::{self, InterfaceDensity};
use crate::vector::{Matrix, Vector};
use rayon::prelude::*;

/// The p_i that the difference-form pressure gradient Σ_j V_j (p_j − p_i) L_i∇W_ij subtracts.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Deserialize, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum GradientReference {
    /// The particle's own pressure (paper eq. 9).
    Own,
    /// Its pressure clipped to the range of its neighbours' pressures. Where the support is
    /// cut (a cavity's edge), the own-pressure form has a part −p_i L_i Σ_j V_j ∇W_ij that
    /// pushes a particle at a pressure peak toward its neighbours: it compresses them further,
    /// its peak grows and it runs away (docs/validation.md, dam break). Clipped, a peak above
    /// every neighbour pushes no further than the highest of them would; a linear field is
    /// unchanged wherever a particle lies within the range of its neighbours.
    #[default]
    Clipped,
}

/// The density averaged along the segment from i to j, from the cubic through ρ̃ and ∇ρ̃ at both
/// ends: (ρ̃_i + ρ̃_j)/2 + (∇ρ̃_i − ∇ρ̃_j)·(r_j − r_i)/12, kept between the two end values. The
/// pressure difference of a fluid at rest is exactly g times this integral, so using it in the
/// PPE and the pressure gradient keeps a layered fluid at rest where the endpoint mean would
/// not. One phase: ρ̃ is uniform and this is ρ. With `InterfaceDensity::Sharp`, the sharp
/// layered density's path mean instead (`interface::sharp_path_density`).
#[inline(always)]
pub(crate) fn pair_density<const D: usize>(
    p: &Particles<D>,
    pairs: &PairList<D>,
    mode: InterfaceDensity,
    i: usize,
    k: usize,
) -> f64 {
    let j = pairs.neighbour[k] as usize;
    if mode == InterfaceDensity::Sharp {
        return interface::sharp_path_density(p, i, j);
    }
    let rho_i = p.smoothed_density[i];
    if p.one_fluid {
        // What the path means below give when ρ̃ is uniform and ∇ρ̃ = 0.
        return rho_i;
    }
    if p.kind[j] != Kind::Fluid {
        // A wall stands in for the fluid beside i: the density halfway along the path, from
        // i's ρ̃ and ∇ρ̃ (ρ̃_i itself inside one phase).
        let path = rho_i - 0.5 * p.density_gradient[i].dot(&pairs.rij(i, k));
        return path.clamp(0.5 * rho_i, 2.0 * rho_i);
    }
    let rho_j = p.smoothed_density[j];
    let path = 0.5 * (rho_i + rho_j)
        - (p.density_gradient[i] - p.density_gradient[j]).dot(&pairs.rij(i, k)) / 12.0;
    path.clamp(rho_i.min(rho_j), rho_i.max(rho_j))
}

/// uⁿ⁺¹ = u* − Δt/ρ_i Σ_j V_j (p_j − p_i) L_i ∇_i W_ij (eq. 9 with the difference form).
pub(crate) fn correct_velocity<const D: usize>(
    p: &mut Particles<D>,
    pairs: &PairList<D>,
    l: &[Matrix<D>],
    forms: (InterfaceDensity, GradientReference),
    u_star: &[Vector<D>],
    dt: f64,
) {
    // In place: the pressure gradient reads no velocity.
    let mut velocity = std::mem::take(&mut p.velocity);
    let rest = &*p;
    velocity
        .par_iter_mut()
        .with_min_len(256)
        .enumerate()
        .filter(|(i, _)| rest.kind[*i] == Kind::Fluid)
        .for_each(|(i, u)| *u = u_star[i] - pressure_gradient(rest, pairs, l, forms, i) * dt);
    p.velocity = velocity;
}

/// Pressure gradient ∇p/ρ of fluid particle i over its filled neighbours:
/// Σ_j V_j (p_j − p_i) · 2/(ρ̃_i + ρ̃_j) · L_i ∇_i W_ij, p_i as `GradientReference` says. The pair density is the one the PPE's
/// Shao & Lo coefficients use, so across a density interface the projection stays consistent
/// (with ρ̃_i alone, a layer of water on a heavier fluid is pushed up); walls take the density halfway to them.
pub fn pressure_gradient<const D: usize>(
    p: &Particles<D>,
    pairs: &PairList<D>,
    l: &[Matrix<D>],
    (mode, reference): (InterfaceDensity, GradientReference),
    i: usize,
) -> Vector<D> {
    let filled = || {
        pairs
            .range(i)
            .map(|k| pairs.neighbour[k] as usize)
            .filter(|&j| j != i && fills(p, j))
    };
    let pi = match reference {
        GradientReference::Own => p.pressure[i],
        GradientReference::Clipped => {
            let (low, high) = filled().fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), j| {
                (lo.min(p.pressure[j]), hi.max(p.pressure[j]))
            });
            if low <= high {
                p.pressure[i].clamp(low, high)
            } else {
                p.pressure[i]
            }
        }
    };
    let mut g = Vector::zero();
    for k in pairs.range(i) {
        let j = pairs.neighbour[k] as usize;
        if !fills(p, j) {
            continue;
        }
        g += corrected_grad(&l[i], pairs, i, k)
            * (p.volume[j] * (p.pressure[j] - pi) / pair_density(p, pairs, mode, i, k));
    }
    g
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::kernel::Quintic;
    use crate::neighbours::{Domain, Neighbours};
    use crate::particles::NewParticle;
    use crate::physics::gradient;

    /// A 21 × 21 lattice (dx = 1) with a cavity of radius 2.5 cut out of its centre, carrying
    /// the linear pressure p = 30 − y; returns it with its pairs, the correction matrices and
    /// the particle on the cavity's upper edge.
    fn lattice_with_cavity() -> (Particles<2>, Neighbours<2>, Vec<Matrix<2>>, usize) {
        let kernel = Quintic::<2>::new(1.3);
        let mut p = Particles::<2>::default();
        for k in 0..21 * 21 {
            let position = Vector([(k % 21) as f64, (k / 21) as f64]);
            if (position - Vector([10.0, 10.0])).norm() < 2.5 {
                continue;
            }
            p.push(NewParticle::unit_fluid(position));
        }
        for i in 0..p.len() {
            p.pressure[i] = 30.0 - p.position[i][1];
        }
        let domain = Domain {
            min: Vector::splat(-1.0),
            max: Vector::splat(21.0),
            periodic: [false; 2],
        };
        let mut nb = Neighbours::new(domain, kernel.support()).expect("grid");
        nb.rebuild(&p.position, &p.kind, &kernel).expect("inside");
        let mut l = Vec::new();
        gradient::correction_matrices(&p, &nb.pairs, true, &mut l);
        let edge = (0..p.len())
            .find(|&i| p.position[i] == Vector([10.0, 13.0]))
            .expect("edge particle");
        (p, nb, l, edge)
    }

    #[test]
    fn clipping_keeps_a_linear_pressure_exact_and_stops_a_peak_pushing_its_own_particle() {
        let (mut p, nb, l, edge) = lattice_with_cavity();
        let gradient = |p: &Particles<2>, reference| {
            pressure_gradient(
                p,
                &nb.pairs,
                &l,
                (InterfaceDensity::Smoothed, reference),
                edge,
            )
        };
        // Beside the cavity the corrected gradient of the linear field is exact, in both forms.
        let exact = Vector([0.0, -1.0]);
        for reference in [GradientReference::Own, GradientReference::Clipped] {
            let g = gradient(&p, reference);
            assert!((g - exact).norm() < 1e-9, "{reference:?}: {g:?}");
        }
        // A pressure peak of 50 on the edge particle. Its own form pushes it away from the
        // cavity, into the fluid it already compresses; clipped to its highest neighbour's
        // pressure, the peak hardly moves its gradient.
        p.pressure[edge] += 50.0;
        let own = gradient(&p, GradientReference::Own) - exact;
        let clipped = gradient(&p, GradientReference::Clipped) - exact;
        let acceleration = own * -1.0;
        assert!(acceleration[1] > 20.0, "own form: {own:?}");
        assert!(clipped.norm() < 0.05 * own.norm(), "{clipped:?} vs {own:?}");
    }
}
