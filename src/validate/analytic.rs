//! Analytic reference solutions.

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
}
