//! Adaptive time step (method-notes §1.4 item 10): the smallest of the CFL, viscous and
//! body-force limits, and a cap. The limiting constraint is reported.

use crate::neighbours::PairList;
use crate::particles::{Kind, Particles};
use crate::physics::viscosity::Scheme;
use crate::state::State;

/// The constraint that set Δt (its number is the `dt_limit` column of `steps.csv`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, serde::Serialize)]
#[serde(rename_all = "snake_case")]
#[repr(u8)]
pub enum Limit {
    Cfl = 0,
    Viscous = 1,
    BodyForce = 2,
    Cap = 3,
}

impl Limit {
    pub const ALL: [Limit; 4] = [Limit::Cfl, Limit::Viscous, Limit::BodyForce, Limit::Cap];
    pub fn name(self) -> &'static str {
        match self {
            Limit::Cfl => "cfl",
            Limit::Viscous => "viscous",
            Limit::BodyForce => "body_force",
            Limit::Cap => "cap",
        }
    }
}

/// The fastest fluid particle's speed |u|, in m/s.
pub fn max_fluid_speed<const D: usize>(p: &Particles<D>) -> f64 {
    (0..p.len())
        .filter(|&i| p.kind[i] == Kind::Fluid)
        .map(|i| p.velocity[i].norm())
        .fold(0.0, f64::max)
}

/// The chosen Δt, the constraint that set it, and the speed the CFL limit saw.
#[derive(Clone, Copy, Debug)]
pub struct TimeStep {
    pub dt: f64,
    pub limit: Limit,
    /// The fastest fluid particle's speed, m/s (droplets included).
    pub max_speed: f64,
}

/// The speed the CFL limit holds to C_CFL h per step: the fastest fluid particle, except that
/// a droplet in free flight (a fluid particle with no neighbour of any kind within the kernel
/// support, by `pairs`, the list of the last step) only has to keep to C_drop h: it is at least
/// 3h from everything, so moving C_drop h ≤ h while the rest move 0.2h leaves it 1.8h clear,
/// and its flight under gravity alone is integrated exactly at any step. Without a list that
/// matches the particles (the first step, or after particles were removed), every particle
/// counts as connected.
fn cfl_speed<const D: usize>(s: &State<D>, pairs: Option<&PairList<D>>) -> f64 {
    let p = &s.particles;
    let pairs = pairs.filter(|l| l.offsets.len() == p.len() + 1);
    let droplet_share = s.settings.cfl / s.settings.droplet_cfl;
    (0..p.len())
        .filter(|&i| p.kind[i] == Kind::Fluid)
        .map(|i| {
            let speed = p.velocity[i].norm();
            match pairs {
                Some(l) if l.range(i).is_empty() => speed * droplet_share,
                _ => speed,
            }
        })
        .fold(0.0, f64::max)
}

/// Δt = min(C_CFL h/U, C_ν h²/ν_max, C_f √(h/|g|), Δt_max), U from `cfl_speed`.
pub fn choose<const D: usize>(s: &State<D>, pairs: Option<&PairList<D>>) -> TimeStep {
    let p = &s.particles;
    let h = s.h();
    let u_max = cfl_speed(s, pairs);
    // An implicit viscous step is unconditionally stable; explicit, µ̃/ρ̃ of the last step
    // (initially the value at rest) bounds Δt.
    let nu_max = if s.settings.viscous_scheme == Scheme::Implicit {
        0.0
    } else {
        (0..p.len())
            .filter(|&i| p.kind[i] == Kind::Fluid)
            .map(|i| p.viscosity[i] / p.smoothed_density[i])
            .fold(0.0, f64::max)
    };
    let g = s.gravity.norm();
    let st = &s.settings;
    let candidates = [
        (
            if u_max > 0.0 {
                st.cfl * h / u_max
            } else {
                f64::INFINITY
            },
            Limit::Cfl,
        ),
        (
            if nu_max > 0.0 {
                st.viscous_number * h * h / nu_max
            } else {
                f64::INFINITY
            },
            Limit::Viscous,
        ),
        (
            if g > 0.0 {
                st.force_number * (h / g).sqrt()
            } else {
                f64::INFINITY
            },
            Limit::BodyForce,
        ),
        (st.dt_max, Limit::Cap),
    ];
    let (dt, limit) = candidates
        .into_iter()
        .fold((f64::INFINITY, Limit::Cap), |best, c| {
            if c.0 < best.0 { c } else { best }
        });
    TimeStep {
        dt,
        limit,
        max_speed: max_fluid_speed(p),
    }
}
