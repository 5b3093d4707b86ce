//! Prescribed motion of a rigid wall body: constant, the paper's double-sine piston (eq. 30), or
//! a tabulated speed, each along a fixed direction. Velocities and displacements are exact (the
//! displacement is the integral of the velocity), so a wall lands where its profile says.

use std::f64::consts::PI;

#[derive(Clone, Debug, PartialEq)]
pub enum WallMotion {
    /// A constant velocity (m/s).
    Constant { velocity: [f64; 2] },
    /// Eq. 30: u/U = sin(π t′/(2 · 0.75 T)) for 0 < t′ ≤ 0.75 T, sin(π (t′ − 0.5 T)/(2 · 0.25 T))
    /// for 0.75 T < t′ ≤ T, with t′ = t − start; at rest before `start` and after `start + T`.
    DoubleSine {
        /// Unit direction of motion.
        direction: [f64; 2],
        /// U, m/s.
        peak: f64,
        /// T, s.
        period: f64,
        start: f64,
    },
    /// Speed along `direction` interpolated linearly between (time, speed) rows; before the
    /// first row and after the last the wall is at rest.
    Table {
        direction: [f64; 2],
        times: Vec<f64>,
        speeds: Vec<f64>,
    },
}

impl WallMotion {
    /// Velocity at time t, m/s.
    pub fn velocity(&self, t: f64) -> [f64; 2] {
        match self {
            WallMotion::Constant { velocity } => *velocity,
            WallMotion::DoubleSine {
                direction,
                peak,
                period,
                start,
            } => scale(direction, peak * double_sine(t - start, *period)),
            WallMotion::Table {
                direction,
                times,
                speeds,
            } => scale(direction, table(times, speeds, t)),
        }
    }

    /// Displacement between t0 and t1 (the exact integral of the velocity), m.
    pub fn displacement(&self, t0: f64, t1: f64) -> [f64; 2] {
        match self {
            WallMotion::Constant { velocity } => scale(velocity, t1 - t0),
            WallMotion::DoubleSine {
                direction,
                peak,
                period,
                start,
            } => {
                let s = double_sine_integral(t1 - start, *period)
                    - double_sine_integral(t0 - start, *period);
                scale(direction, peak * s)
            }
            WallMotion::Table {
                direction,
                times,
                speeds,
            } => scale(
                direction,
                table_integral(times, speeds, t1) - table_integral(times, speeds, t0),
            ),
        }
    }
}

fn scale(d: &[f64; 2], s: f64) -> [f64; 2] {
    [d[0] * s, d[1] * s]
}

/// u/U of eq. 30 at time t since the start.
fn double_sine(t: f64, period: f64) -> f64 {
    if t <= 0.0 || t > period {
        0.0
    } else if t <= 0.75 * period {
        (PI * t / (1.5 * period)).sin()
    } else {
        (PI * (t - 0.5 * period) / (0.5 * period)).sin()
    }
}

/// ∫₀ᵗ u/U dt′ of eq. 30.
fn double_sine_integral(t: f64, period: f64) -> f64 {
    let t = t.clamp(0.0, period);
    let (a, b) = (1.5 * period / PI, 0.5 * period / PI);
    if t <= 0.75 * period {
        a * (1.0 - (PI * t / (1.5 * period)).cos())
    } else {
        // The first part in full (a), then from 0.75 T: cos(π/2) = 0.
        a - b * (PI * (t - 0.5 * period) / (0.5 * period)).cos()
    }
}

fn table(times: &[f64], speeds: &[f64], t: f64) -> f64 {
    if times.is_empty() || t < times[0] || t > times[times.len() - 1] {
        return 0.0;
    }
    let k = times.partition_point(|&x| x <= t).clamp(1, times.len() - 1);
    let (t0, t1) = (times[k - 1], times[k]);
    let f = if t1 > t0 { (t - t0) / (t1 - t0) } else { 1.0 };
    speeds[k - 1] + (speeds[k] - speeds[k - 1]) * f
}

/// ∫ of the tabulated speed from the first row to t (trapezoids, exact for linear pieces).
fn table_integral(times: &[f64], speeds: &[f64], t: f64) -> f64 {
    let mut sum = 0.0;
    for k in 1..times.len() {
        let (t0, t1) = (times[k - 1], times[k]);
        if t <= t0 {
            break;
        }
        let end = t.min(t1);
        let v_end = table(times, speeds, end);
        sum += 0.5 * (speeds[k - 1] + v_end) * (end - t0);
    }
    sum
}

#[cfg(test)]
mod tests {
    use super::*;

    fn piston() -> WallMotion {
        WallMotion::DoubleSine {
            direction: [1.0, 0.0],
            peak: 2.0,
            period: 0.4,
            start: 0.1,
        }
    }

    #[test]
    fn double_sine_follows_eq_30() {
        let m = piston();
        assert_eq!(m.velocity(0.05), [0.0, 0.0]);
        // Peak at 0.75 T after the start, zero again at T, and at rest after.
        assert!((m.velocity(0.1 + 0.3)[0] - 2.0).abs() < 1e-12);
        assert!(m.velocity(0.1 + 0.4)[0].abs() < 1e-12);
        assert_eq!(m.velocity(0.6), [0.0, 0.0]);
        // Halfway up the first branch: sin(π/4).
        let t = 0.1 + 0.15;
        assert!((m.velocity(t)[0] - 2.0 * (PI / 4.0).sin()).abs() < 1e-12);
    }

    #[test]
    fn displacements_integrate_the_velocity() {
        let motions = [
            piston(),
            WallMotion::Table {
                direction: [0.6, -0.8],
                times: vec![0.0, 0.1, 0.3, 0.35],
                speeds: vec![0.0, 1.0, 1.0, 0.0],
            },
            WallMotion::Constant {
                velocity: [0.5, 0.25],
            },
        ];
        for m in &motions {
            // Midpoint-rule integral on a fine grid against the closed form.
            let (t0, t1, n) = (0.0, 0.7, 70_000);
            let dt = (t1 - t0) / n as f64;
            let mut sum = [0.0, 0.0];
            for k in 0..n {
                let v = m.velocity(t0 + (k as f64 + 0.5) * dt);
                sum[0] += v[0] * dt;
                sum[1] += v[1] * dt;
            }
            let d = m.displacement(t0, t1);
            assert!(
                (d[0] - sum[0]).abs() < 1e-6 && (d[1] - sum[1]).abs() < 1e-6,
                "{m:?}"
            );
            // Additive over sub-intervals.
            let (a, b) = (m.displacement(t0, 0.33), m.displacement(0.33, t1));
            assert!((a[0] + b[0] - d[0]).abs() < 1e-12);
        }
        // The piston's stroke: U T (1.5/π + 0.5/π).
        let stroke = piston().displacement(0.0, 1.0)[0];
        assert!((stroke - 2.0 * 0.4 * 2.0 / PI).abs() < 1e-12);
    }
}
