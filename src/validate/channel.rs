//! Start-up of Poiseuille and Couette flow between plates (method-notes §3.1–3.2), at two
//! resolutions: profile errors against the series solutions, and convergence.

use super::{Report, analytic, load_case, prepare};
use crate::plot::{Figure, Style, save_png};
use crate::probes::velocity_at;
use crate::simulation::Simulation;
use crate::vector::Vector;
use anyhow::Result;
use std::path::Path;

#[derive(Clone, Copy)]
pub enum Flow {
    Poiseuille,
    Couette,
}

const L: f64 = 1e-3;
const NU: f64 = 1e-6;

fn exact(flow: Flow, y: f64, t: f64) -> f64 {
    match flow {
        Flow::Poiseuille => analytic::poiseuille(y, t, 2e-4, NU, L),
        Flow::Couette => analytic::couette(y, t, 1.25e-5, NU, L),
    }
}

/// Relative L2 error of u_x over interior points of the mid-channel line, and the profile.
fn profile_error(sim: &Simulation<2>, flow: Flow) -> (f64, Vec<(f64, f64)>) {
    let x = 0.5 * (sim.state.domain.min[0] + sim.state.domain.max[0]);
    let (mut num, mut den, mut points) = (0.0, 0.0, Vec::new());
    for k in 1..40 {
        let y = L * k as f64 / 40.0;
        let u = velocity_at(&sim.state, Vector([x, y])).map_or(f64::NAN, |v| v[0]);
        let e = exact(flow, y, sim.state.time);
        num += (u - e).powi(2);
        den += e * e;
        points.push((u, y));
    }
    ((num / den).sqrt(), points)
}

pub fn run(flow: Flow, out: &Path, fast: bool) -> Result<Report> {
    let (name, file) = match flow {
        Flow::Poiseuille => ("poiseuille", "poiseuille.toml"),
        Flow::Couette => ("couette", "couette.toml"),
    };
    let mut r = Report::new(name, fast);
    // Fast: L/10 and L/20 up to 0.225 s; full: L/20 and L/40 up to 1 s.
    let (spacings, times): (&[f64], &[f64]) = if fast {
        (&[1e-4, 5e-5], &[0.045, 0.1125, 0.225])
    } else {
        (&[5e-5, 2.5e-5], &[0.045, 0.1125, 0.225, 1.0])
    };
    let mut final_errors = Vec::new();
    let mut fig = Figure::new(
        format!("{name} start-up: u(y) at several times"),
        "u_x (m/s)",
        "y (m)",
    );
    for (level, &dx) in spacings.iter().enumerate() {
        let case = load_case(
            file,
            &[format!("particles.dx={dx}"), "shifting.enabled=true".into()],
        )?;
        let mut sim = prepare(&case)?;
        let mut error = 0.0;
        for &t in times {
            sim.advance_to(t)?;
            let (e, points) = profile_error(&sim, flow);
            let finest = level + 1 == spacings.len();
            let limit = if t >= 1.0 { 0.02 } else { 0.05 };
            if finest {
                r.below(
                    format!("L2 error at t = {t} s, dx = L/{:.0}", L / dx),
                    e,
                    limit,
                );
                fig = fig.add(format!("ISPH t = {t}"), points, Style::Points);
                let reference: Vec<(f64, f64)> = (0..=50)
                    .map(|k| (exact(flow, L * k as f64 / 50.0, t), L * k as f64 / 50.0))
                    .collect();
                fig = fig.add(format!("exact t = {t}"), reference, Style::Line);
            }
            error = e;
        }
        final_errors.push(error);
    }
    r.above(
        "error ratio coarse/fine at the last time",
        final_errors[0] / final_errors[1],
        1.0,
    );
    let png = format!("{name}_profiles.png");
    save_png(&fig, &out.join(&png))?;
    r.files.push(png);
    Ok(r)
}
