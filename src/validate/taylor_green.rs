//! Taylor–Green vortex at Re = 100 (method-notes §3.4): decay rate, velocity error, and
//! convergence between two resolutions.

use super::{Report, analytic, load_case, prepare};
use crate::particles::Kind;
use crate::plot::{Figure, Style, save_png};
use anyhow::Result;
use std::path::Path;

const NU: f64 = 0.01;

struct Run {
    /// (t, amplitude of the Taylor–Green mode) samples.
    decay: Vec<(f64, f64)>,
    /// Largest L∞ error over U_max(t), and the L1 error (mean |u − u_exact|) at the end.
    linf: f64,
    l1_end: f64,
}

fn simulate(dx: f64, end: f64) -> Result<Run> {
    let case = load_case(
        "taylor_green.toml",
        &[format!("particles.dx={dx}"), format!("time.end={end}")],
    )?;
    let mut sim = prepare(&case)?;
    let mut run = Run {
        decay: Vec::new(),
        linf: 0.0,
        l1_end: 0.0,
    };
    let samples = 20;
    for k in 1..=samples {
        let t = end * k as f64 / samples as f64;
        sim.advance_to(t)?;
        let p = &sim.state.particles;
        let u_exact = (-8.0 * std::f64::consts::PI.powi(2) * NU * t).exp();
        let (mut err_max, mut err_sum, mut n) = (0.0f64, 0.0, 0usize);
        // Amplitude of the Taylor–Green mode in the particle velocities (least squares against
        // the unit-amplitude shape): the U_max of the fitted field, free of single-particle noise.
        let (mut projection, mut norm) = (0.0, 0.0);
        for i in (0..p.len()).filter(|&i| p.kind[i] == Kind::Fluid) {
            let e = analytic::taylor_green(p.position[i][0], p.position[i][1], t, 1.0, NU);
            let shape = analytic::taylor_green(p.position[i][0], p.position[i][1], 0.0, 1.0, NU);
            let du = ((p.velocity[i][0] - e[0]).powi(2) + (p.velocity[i][1] - e[1]).powi(2)).sqrt();
            projection += p.velocity[i][0] * shape[0] + p.velocity[i][1] * shape[1];
            norm += shape[0] * shape[0] + shape[1] * shape[1];
            err_max = err_max.max(du);
            err_sum += du;
            n += 1;
        }
        run.decay.push((t, projection / norm));
        run.linf = run.linf.max(err_max / u_exact);
        run.l1_end = err_sum / n as f64;
    }
    Ok(run)
}

/// Least-squares slope of ln U_max against t.
fn fitted_rate(samples: &[(f64, f64)]) -> f64 {
    let n = samples.len() as f64;
    let (sx, sy) = samples
        .iter()
        .fold((0.0, 0.0), |(a, b), (t, u)| (a + t, b + u.ln()));
    let (mx, my) = (sx / n, sy / n);
    let (num, den) = samples.iter().fold((0.0, 0.0), |(a, b), (t, u)| {
        (a + (t - mx) * (u.ln() - my), b + (t - mx).powi(2))
    });
    num / den
}

pub fn run(out: &Path, fast: bool) -> Result<Report> {
    let mut r = Report::new("taylor_green", fast);
    let (coarse_dx, fine_dx, end) = if fast {
        (1.0 / 25.0, 1.0 / 50.0, 1.0)
    } else {
        (1.0 / 50.0, 1.0 / 100.0, 2.0)
    };
    let coarse = simulate(coarse_dx, end)?;
    let b = -8.0 * std::f64::consts::PI.powi(2) * NU;
    let rate = fitted_rate(&coarse.decay);
    let fine = match simulate(fine_dx, end) {
        Ok(fine) => fine,
        Err(e) => {
            // An unstable fine run is a result to report, not a reason to hide the others.
            r.holds(
                format!("run at dx = 1/{:.0} reaches t = {end}: {e}", 1.0 / fine_dx),
                false,
                "completes",
            );
            Run {
                decay: Vec::new(),
                linf: f64::NAN,
                l1_end: f64::NAN,
            }
        }
    };
    let measured = if fast && fine.linf.is_finite() {
        &fine
    } else {
        &coarse
    };
    let rate = if fast && fine.linf.is_finite() {
        fitted_rate(&fine.decay)
    } else {
        rate
    };
    r.below(
        format!("decay rate of the mode amplitude {rate:.5} vs b = {b:.5}: relative error"),
        ((rate - b) / b).abs(),
        0.03,
    );
    r.below("L-infinity velocity error / U_max(t)", measured.linf, 0.05);
    r.above(
        "L1 error ratio coarse/fine at the end",
        coarse.l1_end / fine.l1_end,
        1.5,
    );
    let exact: Vec<(f64, f64)> = (0..=40)
        .map(|k| {
            let t = end * k as f64 / 40.0;
            (t, (b * t).exp())
        })
        .collect();
    let fig = Figure::new(
        "Taylor-Green vortex, Re = 100",
        "t (s)",
        "mode amplitude U(t) (m/s)",
    )
    .add(
        format!("ISPH dx = 1/{:.0}", 1.0 / coarse_dx),
        coarse.decay.clone(),
        Style::Points,
    )
    .add(
        format!("ISPH dx = 1/{:.0}", 1.0 / fine_dx),
        fine.decay.clone(),
        Style::Points,
    )
    .add("exact exp(bt)", exact, Style::Line);
    save_png(&fig, &out.join("taylor_green_decay.png"))?;
    r.files.push("taylor_green_decay.png".into());
    Ok(r)
}
