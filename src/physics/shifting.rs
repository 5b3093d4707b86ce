//! Compound particle shifting (paper eq. 11, Xenakis 2015): δr = −D ∇C with
//! D = A h |u| Δt where that exceeds D0 = 0.01 h², and D = D0 below, so shifting never stops
//! at rest; |u| is the particle's speed, or optionally the fastest fluid speed. ∇C carries the
//! anti-clumping term of Lind et al. (2012); near the free surface only the tangential part is
//! kept; particles of the case's `interface_phase` lose the component normal to an interface
//! with another phase (paper §2.6); the shift is capped; the velocity is then Taylor-corrected
//! (u ← u + δr·∇u) so shifting moves particles through the flow field, not the flow;
//! optionally limited so that it creates no new extremum (`limit_increment`), or left out
//! (`shifting.velocity_correction = false`).
//! With `shifting.floor_region = "interior"` the floor D0 leaves the cut supports beside walls
//! and under the free surface alone (`FloorRegion`), which keeps still water still.

use crate::neighbours::PairList;
use crate::particles::{Kind, Particles};
use crate::physics::{free_surface, gradient, timestep, walls};
use crate::state::State;
use crate::vector::{Matrix, Vector};
use rayon::prelude::*;

/// The speed in D = A h |u| Δt.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Deserialize, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum ShiftSpeed {
    /// The particle's own speed |u_i| (paper eq. 11): no shifting beyond D0 where the flow is
    /// slow, at stagnation points and in still corners.
    #[default]
    Particle,
    /// The fastest fluid particle's speed, the same D for every particle: shifts also where
    /// the flow is slow, where the particle's own speed lets the lattice pair up.
    Fastest,
}

/// Where the floor D0 shifts.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Deserialize, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum FloorRegion {
    /// Every fluid particle (paper eq. 11).
    #[default]
    Everywhere,
    /// At the floor, a particle with a wall or dummy particle in its support is not shifted and
    /// one with a free-surface particle in it only tangentially: there ∇C measures the cut
    /// support, not disorder, and shifting it moves still water (docs/validation.md).
    Interior,
}

#[derive(Clone, Copy, Debug, Default)]
pub struct ShiftStats {
    /// Largest shift this step, in units of dx.
    pub max_shift_dx: f64,
}

/// Unit normal of the interface at fluid particle i, pointing toward the other phases: the
/// direction of Σ_j V_j ∇_i W_ij over fluid neighbours of another phase (None if it has none).
pub fn interface_normal<const D: usize>(
    p: &Particles<D>,
    pairs: &PairList<D>,
    i: usize,
) -> Option<Vector<D>> {
    let mut g = Vector::zero();
    let mut any = false;
    for k in pairs.range(i) {
        let j = pairs.neighbour[k] as usize;
        if p.kind[j] == Kind::Fluid && p.phase[j] != p.phase[i] {
            g += pairs.rij(i, k) * (p.volume[j] * pairs.f(k));
            any = true;
        }
    }
    let n = g.normalized_or_zero();
    (any && n != Vector::zero()).then_some(n)
}

/// xⁿ by repeated squaring, the same products in the same order as `f64::powi`, whose exponent,
/// unknown at compile time here, made it a library call for every pair.
#[inline(always)]
fn power_by_squaring(mut x: f64, n: i32) -> f64 {
    let mut left = n.unsigned_abs();
    let mut product = 1.0;
    loop {
        if left & 1 == 1 {
            product *= x;
        }
        left >>= 1;
        if left == 0 {
            break;
        }
        x *= x;
    }
    if n < 0 { 1.0 / product } else { product }
}

/// Shift vector of fluid particle i (not yet applied); `fastest` is the fastest fluid speed.
fn shift_of<const D: usize>(
    s: &State<D>,
    pairs: &PairList<D>,
    i: usize,
    dt: f64,
    w_dx: f64,
    fastest: f64,
) -> Vector<D> {
    let p: &Particles<D> = &s.particles;
    let st = &s.settings;
    let h = s.h();
    let mut grad_c = Vector::zero();
    for k in pairs.range(i) {
        let j = pairs.neighbour[k] as usize;
        let tensile = 1.0
            + st.shifting_tensile_r * power_by_squaring(pairs.w(k) / w_dx, st.shifting_tensile_n);
        grad_c += pairs.rij(i, k) * (p.volume[j] * tensile * pairs.f(k));
    }
    let d0 = st.shifting_d0_h2 * h * h;
    let speed = match st.shifting_speed {
        ShiftSpeed::Particle => p.velocity[i].norm(),
        ShiftSpeed::Fastest => fastest,
    };
    let d = (st.shifting_a * h * speed * dt).max(d0);
    let mut shift = grad_c * (-d);
    let at_floor = d <= d0 && st.shifting_floor_region == FloorRegion::Interior;
    let in_support =
        |test: &dyn Fn(usize) -> bool| pairs.range(i).any(|k| test(pairs.neighbour[k] as usize));
    if at_floor && in_support(&|j| p.kind[j] != Kind::Fluid) {
        return Vector::zero();
    }
    let surface_in_support =
        at_floor && in_support(&|j| p.kind[j] == Kind::Fluid && p.free_surface[j]);
    if surface_in_support || p.div_position[i] < st.free_surface_threshold + st.shifting_band {
        let n = free_surface::outward_normal(p, pairs, i);
        if n == Vector::zero() {
            return Vector::zero();
        }
        shift -= n * shift.dot(&n);
    }
    if st.shifting_interface_phase == Some(p.phase[i])
        && let Some(n) = interface_normal(p, pairs, i)
    {
        shift -= n * shift.dot(&n);
    }
    let shift = walls::block_penetration(s, pairs, i, shift, false);
    let cap = st.shifting_cap_dx * st.dx;
    let len = shift.norm();
    if len > cap {
        shift * (cap / len)
    } else {
        shift
    }
}

/// The range, component by component, of a particle's value and of the neighbours' values its
/// Taylor increment was taken from.
#[derive(Clone, Copy, Debug)]
pub struct ValueRange<const N: usize> {
    low: Vector<N>,
    high: Vector<N>,
}

impl<const N: usize> ValueRange<N> {
    /// The range of the particle's own value alone.
    pub fn of(own: Vector<N>) -> Self {
        Self {
            low: own,
            high: own,
        }
    }

    /// Widens the range to a neighbour's value.
    #[inline(always)]
    pub fn include(&mut self, v: &Vector<N>) {
        for a in 0..N {
            self.low[a] = self.low[a].min(v[a]);
            self.high[a] = self.high[a].max(v[a]);
        }
    }
}

/// Scales the Taylor increment δf of a particle's value f so that f + δf stays, component by
/// component, within `range`, that of f and of the neighbours' values δf was taken from (the
/// limiter of Barth & Jespersen 1989). Without it, a particle faster than the cluster it is
/// shifted away from is extrapolated to a still higher speed, by a factor 1 + D|∇C|² a step
/// whatever Δt is: ×1.11 a step for a particle traced in the Lituya case.
pub fn limit_increment<const N: usize>(
    own: Vector<N>,
    increment: Vector<N>,
    range: &ValueRange<N>,
) -> Vector<N> {
    let mut scale: f64 = 1.0;
    for a in 0..N {
        let room = if increment[a] > 0.0 {
            range.high[a] - own[a]
        } else {
            own[a] - range.low[a]
        };
        if increment[a] != 0.0 {
            scale = scale.min(room / increment[a].abs());
        }
    }
    increment * scale
}

/// Shifts fluid particles and Taylor-corrects their velocity (limited with `limit_taylor`, not
/// at all without `velocity_correction`); the shifts are left in `shifts` for the other
/// corrected fields (`increments` is scratch for the velocity increments). `pairs` and
/// `correction` (L_i) are at the current, unshifted positions; `div_position` must be current
/// too.
pub fn apply<const D: usize>(
    s: &mut State<D>,
    pairs: &PairList<D>,
    correction: &[Matrix<D>],
    dt: f64,
    shifts: &mut Vec<Vector<D>>,
    increments: &mut Vec<Vector<D>>,
) -> ShiftStats {
    let w_dx = s.kernel.w(s.settings.dx);
    let fastest = match s.settings.shifting_speed {
        ShiftSpeed::Particle => 0.0,
        ShiftSpeed::Fastest => timestep::max_fluid_speed(&s.particles),
    };
    shifts.clear();
    shifts.par_extend((0..s.particles.len()).into_par_iter().map(|i| {
        if s.particles.kind[i] == Kind::Fluid {
            shift_of(s, pairs, i, dt, w_dx, fastest)
        } else {
            Vector::zero()
        }
    }));
    // The increments δr·∇u need the neighbours' unshifted velocities, hence a pass of their
    // own before the shift is applied; ∇u and the range of the velocities it is taken from
    // share it.
    let (correct, limit) = (
        s.settings.shifting_velocity_correction,
        s.settings.shifting_limit_taylor,
    );
    increments.clear();
    if correct {
        increments.par_extend((0..s.particles.len()).into_par_iter().map(|i| {
            let p = &s.particles;
            let velocity_seen = |i: usize, j: usize| walls::velocity_seen_by(s, i, j);
            if !limit {
                let grad_u =
                    gradient::vector_gradient_at(p, pairs, correction, velocity_seen, i, |_| {});
                return grad_u.mul_vec(&shifts[i]);
            }
            if p.kind[i] != Kind::Fluid {
                return Vector::zero();
            }
            let mut range = ValueRange::of(p.velocity[i]);
            let grad_u =
                gradient::vector_gradient_at(p, pairs, correction, velocity_seen, i, |v| {
                    range.include(v)
                });
            limit_increment(p.velocity[i], grad_u.mul_vec(&shifts[i]), &range)
        }));
    }
    let domain = s.domain;
    let p = &mut s.particles;
    p.position
        .par_iter_mut()
        .zip(p.velocity.par_iter_mut())
        .enumerate()
        .for_each(|(i, (x, u))| {
            *x += shifts[i];
            domain.wrap(x);
            if correct {
                *u += increments[i];
            }
        });
    let max = shifts.iter().map(|d| d.norm()).fold(0.0, f64::max);
    ShiftStats {
        max_shift_dx: max / s.settings.dx,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn power_by_squaring_is_powi_to_the_bit() {
        for x in [0.0, 0.37, 0.999_999, 1.0, 1.7, 12.5, -0.6] {
            for n in -6..=9 {
                assert_eq!(
                    power_by_squaring(x, n).to_bits(),
                    x.powi(std::hint::black_box(n)).to_bits(),
                    "{x}^{n}"
                );
            }
        }
    }

    #[test]
    fn the_taylor_limiter_keeps_a_value_within_its_neighbours_range() {
        let v = |x: f64, y: f64| Vector([x, y]);
        let limit_increment = |own: Vector<2>, increment, neighbours: &[Vector<2>]| {
            let mut range = ValueRange::of(own);
            neighbours.iter().for_each(|n| range.include(n));
            limit_increment(own, increment, &range)
        };
        // Within the range: unchanged.
        let inside = limit_increment(v(1.0, 1.0), v(0.5, -0.5), &[v(0.0, 0.0), v(2.0, 2.0)]);
        assert_eq!(inside, v(0.5, -0.5));
        // An outlier faster than all its neighbours is not extrapolated further.
        let outlier = limit_increment(v(10.0, 0.0), v(3.0, 0.0), &[v(0.0, 0.0), v(1.0, 0.0)]);
        assert_eq!(outlier, v(0.0, 0.0));
        // ...but may move back toward them.
        let back = limit_increment(v(10.0, 0.0), v(-3.0, 0.0), &[v(0.0, 0.0)]);
        assert_eq!(back, v(-3.0, 0.0));
        // The whole increment is scaled by the tightest component, keeping its direction.
        let scaled = limit_increment(v(1.0, 1.0), v(0.5, 0.5), &[v(1.2, 3.0), v(0.0, 0.0)]);
        assert!((scaled - v(0.2, 0.2)).norm() < 1e-12, "{scaled:?}");
    }
}
