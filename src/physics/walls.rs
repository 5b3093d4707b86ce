//! Dummy-particle walls (Koshizuka et al. 1998): one wall layer of PPE unknowns plus dummy layers
//! behind it. This module holds the wall-side values the other stages read: the extrapolated
//! no-slip velocity, the dummy pressures, and the prescribed motion of wall bodies.

use crate::particles::{Kind, Particles};
use crate::physics::turbulence;
use crate::state::{State, WallCondition};
use crate::vector::Vector;
use rayon::prelude::*;

/// Cap on the Morris et al. (1997) extrapolation factor β = 1 + d_wall/d_fluid.
pub const NO_SLIP_BETA_MAX: f64 = 8.0;

/// Morris et al. (1997) factor β = 1 + d_wall/d_fluid (capped) with which fluid particle i sees
/// no-slip wall/dummy particle j: the velocity difference is β (u_i − u_wall), the wall velocity
/// being extrapolated through the wall surface so that the no-slip point lies on the surface,
/// not at the wall particle.
#[inline]
pub fn no_slip_factor<const D: usize>(p: &Particles<D>, j: usize, rij: Vector<D>) -> f64 {
    let n = p.wall_normal[j];
    // Distances from the surface, measured with the minimum-image displacement rij.
    let d_wall = (p.wall_point[j] - p.position[j]).dot(&n).max(0.0);
    let d_fluid = (rij + (p.position[j] - p.wall_point[j])).dot(&n);
    if d_fluid > 1e-12 {
        (1.0 + d_wall / d_fluid).min(NO_SLIP_BETA_MAX)
    } else {
        NO_SLIP_BETA_MAX
    }
}

/// The condition between fluid particle i and wall/dummy particle j: the wall's own, unless i's
/// material saturates, whose particles switch from its dry to its wet condition at t0 (§2.5).
/// A log-law wall is no-slip for a laminar particle.
pub fn condition_for<const D: usize>(s: &State<D>, i: usize, j: usize) -> WallCondition {
    let p = &s.particles;
    let condition = match &s.materials[p.phase[i] as usize].saturation {
        Some(sat) if s.time >= p.saturation_time[i] => sat.wet_wall,
        Some(sat) => sat.dry_wall,
        None => s.walls[p.wall_body[j] as usize].condition,
    };
    if condition == WallCondition::LogLaw && !turbulence::is_turbulent(s, i) {
        WallCondition::NoSlip
    } else {
        condition
    }
}

/// Pressure of dummy particle d relative to its wall particle: p_d − p_w = ∇p_w·(r_d − r_w),
/// with `gradient[w]` = ρ (g_t + a_n n) at the wall particle: the tangential body force and the
/// normal Neumann condition a_n = (ũ* − u_wall)·n/Δt. At rest this is the hydrostatic ρ g.
pub fn dummy_pressure_offset<const D: usize>(
    p: &Particles<D>,
    d: usize,
    gradient: &[Vector<D>],
) -> f64 {
    let w = p.wall_owner[d] as usize;
    gradient[w].dot(&(p.position[d] - p.position[w]))
}

/// Velocity of particle j as fluid particle i sees it in a gradient: its own for fluid; the wall
/// velocity for a no-slip wall; for a free-slip or log-law wall, i's velocity with the normal
/// component taken from the wall (the log-law shear acts through the wall function instead).
pub fn velocity_seen_by<const D: usize>(s: &State<D>, i: usize, j: usize) -> Vector<D> {
    let p = &s.particles;
    if p.kind[j] == Kind::Fluid {
        return p.velocity[j];
    }
    let wall = s.wall_velocity(p.wall_body[j]);
    match condition_for(s, i, j) {
        WallCondition::NoSlip => wall,
        WallCondition::FreeSlip | WallCondition::LogLaw => {
            let n = p.wall_normal[j];
            p.velocity[i] - n * (p.velocity[i] - wall).dot(&n)
        }
    }
}

/// Moves wall bodies by the exact displacement of their prescribed motion over the step.
pub fn move_bodies<const D: usize>(s: &mut State<D>, dt: f64) {
    let (t0, t1) = (s.time, s.time + dt);
    let steps: Vec<Vector<D>> = s
        .walls
        .iter()
        .map(|w| {
            let d = w.motion.displacement(t0, t1);
            Vector::from_fn(|k| if k < 2 { d[k] } else { 0.0 })
        })
        .collect();
    let domain = s.domain;
    let p = &mut s.particles;
    let (kind, body) = (&p.kind, &p.wall_body);
    p.position
        .par_iter_mut()
        .zip(p.wall_point.par_iter_mut())
        .enumerate()
        .for_each(|(i, (x, q))| {
            if kind[i] != Kind::Fluid {
                let d = steps[body[i] as usize];
                if d.norm_squared() > 0.0 {
                    // The surface point keeps its offset when x wraps across a periodic side.
                    let offset = *q - *x;
                    *x += d;
                    domain.wrap(x);
                    *q = *x + offset;
                }
            }
        });
}

/// Sets wall and dummy velocities to their body's velocity.
pub fn impose_velocity<const D: usize>(s: &mut State<D>) {
    let velocities: Vec<Vector<D>> = (0..s.walls.len())
        .map(|b| s.wall_velocity(b as u16))
        .collect();
    let p = &mut s.particles;
    let (kind, body) = (&p.kind, &p.wall_body);
    p.velocity.par_iter_mut().enumerate().for_each(|(i, u)| {
        if kind[i] != Kind::Fluid {
            *u = velocities[body[i] as usize];
        }
    });
}

/// Closest approach to a wall surface, in units of dx, below which a fluid particle may not
/// move further toward the wall (method-notes §1.6 item 24).
pub const MIN_WALL_DISTANCE_DX: f64 = 0.5;

/// Removes from `v` (a velocity or a shift of fluid particle i) its component into any wall
/// whose surface is closer than `MIN_WALL_DISTANCE_DX`·dx. `relative_to_wall` subtracts the wall
/// velocity first (for velocities; not for shifts).
pub fn block_penetration<const D: usize>(
    s: &State<D>,
    pairs: &crate::neighbours::PairList<D>,
    i: usize,
    mut v: Vector<D>,
    relative_to_wall: bool,
) -> Vector<D> {
    let p = &s.particles;
    let limit = MIN_WALL_DISTANCE_DX * s.settings.dx;
    for k in pairs.range(i) {
        let j = pairs.neighbour[k] as usize;
        if p.kind[j] != Kind::Wall {
            continue;
        }
        let n = p.wall_normal[j];
        // Distance of i from the wall surface through j's surface point.
        let d = (pairs.rij(i, k) + (p.position[j] - p.wall_point[j])).dot(&n);
        if d < limit {
            let wall = if relative_to_wall {
                s.wall_velocity(p.wall_body[j])
            } else {
                Vector::zero()
            };
            let approach = (v - wall).dot(&n);
            if approach < 0.0 {
                v -= n * approach;
            }
        }
    }
    v
}

/// Applies `block_penetration` to the velocity of every fluid particle.
pub fn block_penetrating_velocities<const D: usize>(
    s: &mut State<D>,
    pairs: &crate::neighbours::PairList<D>,
) {
    let new: Vec<Vector<D>> = (0..s.particles.len())
        .into_par_iter()
        .with_min_len(256)
        .map(|i| {
            let u = s.particles.velocity[i];
            if s.particles.kind[i] == Kind::Fluid {
                block_penetration(s, pairs, i, u, true)
            } else {
                u
            }
        })
        .collect();
    s.particles.velocity = new;
}
