//! Analytic reference solutions.

use crate::physics::rheology::ViscosityLaw;
use std::f64::consts::PI;

/// Poiseuille start-up between plates at 0 and L, body force F, from rest (Morris et al. 1997).
pub fn poiseuille(y: f64, t: f64, force: f64, nu: f64, l: f64) -> f64 {
    let mut u = force / (2.0 * nu) * y * (l - y);
    for n in 0..500 {
        let k = (2 * n + 1) as f64;
        u -= 4.0 * force * l * l / (nu * PI.powi(3) * k.powi(3))
            * (k * PI * y / l).sin()
            * (-k * k * PI * PI * nu * t / (l * l)).exp();
    }
    u
}

/// Couette start-up: top plate at y = L moving at V0 from t = 0.
pub fn couette(y: f64, t: f64, v0: f64, nu: f64, l: f64) -> f64 {
    let mut u = v0 * y / l;
    for n in 1..2000 {
        let k = n as f64;
        let sign = if n % 2 == 0 { 1.0 } else { -1.0 };
        u += 2.0 * v0 / (k * PI)
            * sign
            * (k * PI * y / l).sin()
            * (-k * k * PI * PI * nu * t / (l * l)).exp();
    }
    u
}

/// Taylor–Green velocity in the unit-wavelength periodic square.
pub fn taylor_green(x: f64, y: f64, t: f64, amplitude: f64, nu: f64) -> [f64; 2] {
    let decay = (-8.0 * PI * PI * nu * t).exp();
    let (k, a) = (2.0 * PI, amplitude * decay);
    [
        -a * (k * x).cos() * (k * y).sin(),
        a * (k * x).sin() * (k * y).cos(),
    ]
}

/// Shear rate γ̇ ≥ 0 at which `law` carries the shear stress τ ≥ 0: the smallest γ̇ with
/// µ(γ̇)γ̇ ≥ τ (the stress is non-decreasing in γ̇ for every model; where a bilinear law jumps,
/// this is the switch rate). Bisection, so any law works without a formula.
pub fn shear_rate_for_stress(law: &ViscosityLaw, tau: f64) -> f64 {
    let stress = |g: f64| law.viscosity(g) * g;
    if tau <= 0.0 {
        return 0.0;
    }
    let mut hi = 1.0;
    while stress(hi) < tau {
        hi *= 2.0;
    }
    let mut lo = 0.0;
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if stress(mid) < tau {
            lo = mid
        } else {
            hi = mid
        }
    }
    hi
}

/// Steady channel flow between walls at ±H driven by G = ρ g_x (method-notes §3.3): the shear
/// stress is G|y|, so u(y) = ∫_|y|^H γ̇(G s) ds. Returns u at `samples` + 1 equally spaced |y|
/// from 0 to H, by the trapezoidal rule on a fine grid.
pub fn steady_channel(law: &ViscosityLaw, g: f64, half_width: f64, samples: usize) -> Vec<f64> {
    const FINE: usize = 20_000;
    let ds = half_width / FINE as f64;
    let rate: Vec<f64> = (0..=FINE)
        .map(|k| shear_rate_for_stress(law, g * ds * k as f64))
        .collect();
    // u at fine node k, integrating inward from the wall (u = 0 at k = FINE).
    let mut u = vec![0.0; FINE + 1];
    for k in (0..FINE).rev() {
        u[k] = u[k + 1] + 0.5 * (rate[k] + rate[k + 1]) * ds;
    }
    (0..=samples)
        .map(|m| {
            let x = m as f64 * FINE as f64 / samples as f64;
            let k = (x.floor() as usize).min(FINE - 1);
            let f = x - k as f64;
            u[k] * (1.0 - f) + u[k + 1] * f
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Reference values from method-notes §3.1–3.2 (in 1e-5 m/s).
    #[test]
    fn series_match_the_tabulated_values() {
        let (l, nu) = (1e-3, 1e-6);
        let p = |y: f64, t: f64| poiseuille(y * l, t, 2e-4, nu, l) * 1e5;
        assert!((p(0.5, 0.0225) - 0.4465).abs() < 1e-4);
        assert!((p(0.25, 0.1125) - 1.2739).abs() < 1e-4);
        assert!((p(0.1, 1.0) - 0.9000).abs() < 1e-4);
        let c = |y: f64, t: f64| couette(y * l, t, 1.25e-5, nu, l) * 1e5;
        assert!((c(0.75, 0.0225) - 0.2982).abs() < 1e-4);
        assert!((c(0.5, 0.225) - 0.5386).abs() < 1e-4);
    }
    use crate::physics::rheology::Rheology;

    fn law(rheology: Rheology) -> ViscosityLaw {
        ViscosityLaw {
            rheology,
            viscosity_max: f64::INFINITY,
        }
    }

    /// Rows of the method-notes §3.3 table (G = K = H = 1) at y = 0, 0.25, 0.5, 0.75, 0.9.
    fn check(l: ViscosityLaw, expected: [f64; 5], tolerance: f64) {
        let u = steady_channel(&l, 1.0, 1.0, 100);
        for (y, e) in [0.0, 0.25, 0.5, 0.75, 0.9].iter().zip(expected) {
            let got = u[(y * 100.0_f64).round() as usize];
            assert!((got - e).abs() < tolerance, "y = {y}: {got} against {e}");
        }
    }

    #[test]
    fn steady_channel_matches_the_reference_table() {
        check(
            law(Rheology::Newtonian { viscosity: 1.0 }),
            [0.5, 0.46875, 0.375, 0.21875, 0.095],
            2e-5,
        );
        check(
            law(Rheology::PowerLaw {
                consistency: 1.0,
                exponent: 0.5,
            }),
            [0.33333, 0.32812, 0.29167, 0.19271, 0.09033],
            2e-5,
        );
        check(
            law(Rheology::PowerLaw {
                consistency: 1.0,
                exponent: 1.5,
            }),
            [0.6, 0.54047, 0.41101, 0.22853, 0.09663],
            2e-5,
        );
        // The bilinear laws approach the ideal Bingham and Herschel–Bulkley rows as α grows.
        check(
            law(Rheology::Bingham {
                viscosity: 1.0,
                yield_stress: 0.2,
                alpha: 1000.0,
            }),
            [0.32, 0.31875, 0.275, 0.16875, 0.075],
            1e-4,
        );
        check(
            law(Rheology::HerschelBulkley {
                consistency: 1.0,
                exponent: 0.5,
                yield_stress: 0.2,
                alpha: 1e5,
            }),
            [0.17067, 0.17063, 0.16167, 0.11521, 0.05633],
            1e-4,
        );
        check(
            law(Rheology::Papanastasiou {
                consistency: 1.0,
                exponent: 1.0,
                yield_stress: 0.2,
                growth: 1000.0,
            }),
            [0.3202, 0.31875, 0.275, 0.16875, 0.075],
            1e-4,
        );
    }
}
