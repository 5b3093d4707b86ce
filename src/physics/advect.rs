//! Particle motion: the predictor r* = rⁿ + Δt uⁿ (paper eq. 5) and the centred update
//! rⁿ⁺¹ = rⁿ + Δt (uⁿ + uⁿ⁺¹)/2 (eq. 10). Only fluid particles move here.

use crate::neighbours::Domain;
use crate::particles::{Kind, Particles};
use crate::vector::Vector;
use rayon::prelude::*;

pub fn predictor<const D: usize>(p: &mut Particles<D>, domain: &Domain<D>, dt: f64) {
    let kind = &p.kind;
    p.position
        .par_iter_mut()
        .zip(&p.velocity)
        .enumerate()
        .for_each(|(i, (x, u))| {
            if kind[i] == Kind::Fluid {
                *x += *u * dt;
                domain.wrap(x);
            }
        });
}

/// Centred update from the start-of-step positions and velocities.
pub fn centred<const D: usize>(
    p: &mut Particles<D>,
    domain: &Domain<D>,
    position_old: &[Vector<D>],
    velocity_old: &[Vector<D>],
    dt: f64,
) {
    let kind = &p.kind;
    p.position
        .par_iter_mut()
        .zip(&p.velocity)
        .enumerate()
        .for_each(|(i, (x, u))| {
            if kind[i] == Kind::Fluid {
                *x = position_old[i] + (velocity_old[i] + *u) * (0.5 * dt);
                domain.wrap(x);
            }
        });
}
