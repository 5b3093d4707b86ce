//! Saturation of a landslide material (paper §2.5, eqs. 24–25). A particle's clock starts at t0,
//! the first time it reaches the initial water level; its density and rheological parameters then
//! move linearly to their saturated values over the period T, and its wall condition switches at
//! once (see `walls::condition_for`). With `conserve_momentum` the water the voids take up comes
//! in at rest, so the particle's velocity falls as its density rises.

use crate::particles::Kind;
use crate::state::State;

/// Eq. 25: 0 before t0, (t − t0)/T during the transition, 1 after it.
pub fn fraction(time: f64, t0: f64, period: f64) -> f64 {
    if time < t0 {
        0.0
    } else {
        ((time - t0) / period).min(1.0)
    }
}

/// Saturation fraction of particle i now (0 for materials that do not saturate).
pub fn fraction_of<const D: usize>(s: &State<D>, i: usize) -> f64 {
    match &s.materials[s.particles.phase[i] as usize].saturation {
        Some(sat) => fraction(s.time, s.particles.saturation_time[i], sat.period),
        None => 0.0,
    }
}

/// Starts the clock of particles that have reached the water level and moves their density
/// along eq. 25. Called at the start of a step, on rⁿ and tⁿ.
pub fn update<const D: usize>(s: &mut State<D>) {
    let time = s.time;
    let p = &mut s.particles;
    for i in 0..p.len() {
        if p.kind[i] != Kind::Fluid {
            continue;
        }
        let material = &s.materials[p.phase[i] as usize];
        let Some(sat) = &material.saturation else {
            continue;
        };
        if p.saturation_time[i].is_infinite() && p.position[i][D - 1] <= sat.water_level {
            p.saturation_time[i] = time;
        }
        let density = material.density_at(fraction(time, p.saturation_time[i], sat.period));
        if sat.conserve_momentum {
            p.velocity[i] = p.velocity[i] * (p.density[i] / density);
        }
        p.density[i] = density;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fraction_follows_eq_25() {
        let (t0, period) = (2.0, 1.95);
        assert_eq!(fraction(1.0, t0, period), 0.0);
        assert_eq!(fraction(2.0, t0, period), 0.0);
        assert!((fraction(2.0 + 0.975, t0, period) - 0.5).abs() < 1e-15);
        assert_eq!(fraction(2.0 + 1.95, t0, period), 1.0);
        assert_eq!(fraction(10.0, t0, period), 1.0);
        assert_eq!(fraction(5.0, f64::INFINITY, period), 0.0);
    }
}
