//! Particle motion: the predictor r* = rⁿ + Δt uⁿ (paper eq. 5) and the centred update
//! rⁿ⁺¹ = rⁿ + Δt (uⁿ + uⁿ⁺¹)/2 (eq. 10). Only fluid particles move here.

use crate::neighbours::Domain;
use crate::particles::{Kind, Particles};
use crate::vector::Vector;
use rayon::prelude::*;

/// Sets each fluid particle's position to `new(i, position, velocity)`, wrapped into the domain.
fn move_fluid<const D: usize>(
    p: &mut Particles<D>,
    domain: &Domain<D>,
    new: impl Fn(usize, Vector<D>, Vector<D>) -> Vector<D> + Sync,
) {
    let kind = &p.kind;
    p.position
        .par_iter_mut()
        .zip(&p.velocity)
        .enumerate()
        .for_each(|(i, (x, u))| {
            if kind[i] == Kind::Fluid {
                *x = new(i, *x, *u);
                domain.wrap(x);
            }
        });
}

pub fn predictor<const D: usize>(p: &mut Particles<D>, domain: &Domain<D>, dt: f64) {
    move_fluid(p, domain, |_, x, u| x + u * dt);
}

/// Centred update from the start-of-step positions and velocities.
pub fn centred<const D: usize>(
    p: &mut Particles<D>,
    domain: &Domain<D>,
    position_old: &[Vector<D>],
    velocity_old: &[Vector<D>],
    dt: f64,
) {
    move_fluid(p, domain, |i, _, u| {
        position_old[i] + (velocity_old[i] + u) * (0.5 * dt)
    });
}
