//! Non-Newtonian channel flow (method-notes §3.3): steady profiles of power-law, Bingham and
//! Herschel–Bulkley fluids between plates, with the explicit and the implicit viscous step,
//! against the solution computed from the same viscosity law (`analytic::steady_channel`).

use super::{Report, analytic, load_case, prepare};
use crate::particles::Kind;
use crate::physics::rheology::ViscosityLaw;
use crate::plot::{Figure, Style, save_png};
use crate::simulation::Simulation;
use anyhow::Result;
use std::path::Path;
use std::time::Instant;

/// Half-width H of the channel in `cases/non_newtonian_channel.toml`.
const H: f64 = 0.01;
/// Samples of the reference across the half-width.
const FINE_SAMPLES: usize = 400;

struct Model {
    label: String,
    sets: Vec<String>,
    /// Stiff enough that its explicit runs take minutes (run in the full validation only).
    stiff: bool,
}

/// The four standard models of the issue (method-notes §3.3), or the case with the user's
/// overrides.
fn models(user: &[String]) -> Vec<Model> {
    let model = |label: &str, sets: &[&str], stiff: bool| Model {
        label: label.to_string(),
        sets: sets.iter().map(|s| s.to_string()).collect(),
        stiff,
    };
    if !user.is_empty() {
        return vec![Model {
            label: format!("the case with {}", user.join(", ")),
            sets: user.to_vec(),
            stiff: true,
        }];
    }
    vec![
        model(
            "power law n = 0.5",
            &[
                "materials.fluid.rheology=power_law",
                "materials.fluid.exponent=0.5",
                "materials.fluid.viscosity_max=100",
            ],
            true,
        ),
        model(
            "power law n = 1.5",
            &[
                "materials.fluid.rheology=power_law",
                "materials.fluid.exponent=1.5",
            ],
            false,
        ),
        model("Bingham tau_y = 0.2 GH", &[], true),
        model(
            "Herschel-Bulkley n = 0.5, tau_y = 0.2 GH",
            &[
                "materials.fluid.rheology=herschel_bulkley",
                "materials.fluid.exponent=0.5",
            ],
            true,
        ),
    ]
}

struct Outcome {
    error: f64,
    plug_width: f64,
    steps: u64,
    seconds: f64,
    dt_mean: f64,
    points: Vec<(f64, f64)>,
}

fn run_one(sets: &[String], until: f64) -> Result<(Outcome, ViscosityLaw, f64, f64)> {
    let case = load_case("non_newtonian_channel.toml", sets)?;
    let mut sim: Simulation<2> = prepare(&case)?;
    let law = sim.state.materials[0].law;
    let g = case.materials["fluid"].density * case.physics.gravity[0];
    let dx = case.particles.dx;
    let started = Instant::now();
    sim.advance_to(until)?;
    let seconds = started.elapsed().as_secs_f64();
    // Every fluid particle against the solution at its height (no interpolation).
    let fine = analytic::steady_channel(&law, g, H, FINE_SAMPLES);
    let exact_at = |y: f64| {
        let x = ((y - H).abs() / H).min(1.0) * FINE_SAMPLES as f64;
        let k = (x.floor() as usize).min(FINE_SAMPLES - 1);
        let f = x - k as f64;
        fine[k] * (1.0 - f) + fine[k + 1] * f
    };
    let p = &sim.state.particles;
    let (mut num, mut den, mut points) = (0.0, 0.0, Vec::new());
    let x_mid = 0.5 * (sim.state.domain.min[0] + sim.state.domain.max[0]);
    for i in (0..p.len()).filter(|&i| p.kind[i] == Kind::Fluid) {
        let (y, u) = (p.position[i][1], p.velocity[i][0]);
        let e = exact_at(y);
        num += (u - e).powi(2);
        den += e * e;
        if (p.position[i][0] - x_mid).abs() < dx {
            points.push((u, y));
        }
    }
    // Plug: gaps between lattice rows across which the mean velocity changes at under 1 % of
    // the wall shear rate (the kernel-smoothed |D| cannot resolve a plug narrower than 3h).
    let wall_rate = analytic::shear_rate_for_stress(&law, g * H);
    let rows = (2.0 * H / dx).round() as usize;
    let mut sum = vec![(0.0, 0usize); rows];
    for i in (0..p.len()).filter(|&i| p.kind[i] == Kind::Fluid) {
        let row = ((p.position[i][1] / dx).floor().max(0.0) as usize).min(rows - 1);
        sum[row].0 += p.velocity[i][0];
        sum[row].1 += 1;
    }
    let mean: Vec<f64> = sum.iter().map(|(u, n)| u / (*n).max(1) as f64).collect();
    let plug_gaps = mean
        .windows(2)
        .filter(|w| ((w[1] - w[0]) / dx).abs() < 0.01 * wall_rate)
        .count();
    let outcome = Outcome {
        error: (num / den).sqrt(),
        plug_width: plug_gaps as f64 * dx,
        steps: sim.state.step,
        seconds,
        dt_mean: until / sim.state.step as f64,
        points,
    };
    Ok((outcome, law, g, dx))
}

pub fn run(out: &Path, fast: bool, user_sets: &[String]) -> Result<Report> {
    let mut r = Report::new("non_newtonian_channel", fast);
    // Every model implicitly at 2H/20. Explicitly, the model that is not stiff, and in the full
    // run the stiff ones too: their Δt is bounded by the capped or plateau viscosity (3e4 to
    // 2.4e5 steps per 0.5 s, 3 to 21 minutes each here, 38 minutes in all). (At 2H/40 the periodic
    // channel's pressure system is too close to singular for Jacobi-BiCGSTAB to converge
    // reliably.)
    let until = 1.0;
    let mut timing = Vec::new();
    let mut fig = Figure::new("non-Newtonian channel: steady u(y)", "u_x (m/s)", "y (m)");
    let models = models(user_sets);
    for m in &models {
        for scheme in ["implicit", "explicit"] {
            let stiff = m.stiff;
            if scheme == "explicit" && stiff && fast {
                continue;
            }
            // The model's (or the user's) settings after the spacing, so that they may change
            // it; the scheme last, as the loop runs both.
            let mut sets = vec!["particles.dx=1e-3".to_string()];
            sets.extend_from_slice(&m.sets);
            sets.push(format!("viscous.scheme={scheme}"));
            // An explicit stiff run takes about 2e5 steps per 0.5 s; the implicit runs show the
            // profile steady to 0.1 % by then, so the explicit ones stop there.
            let end = if scheme == "explicit" && stiff {
                0.5
            } else {
                until
            };
            let (o, law, g, dx) = run_one(&sets, end)?;
            let tag = format!("{}, {scheme}, dx = 2H/{:.0}", m.label, 2.0 * H / dx);
            r.below(format!("profile L2 error: {tag}"), o.error, 0.03);
            // The ideal (unregularised) plug half-width y0 = τ_y/G, from the case's own law.
            let y0 = law.rheology.yield_stress() / g;
            if y0 > 0.0 {
                r.below(
                    format!(
                        "|plug width − 2 y0| / dx ({:.1} against {:.1} mm): {tag}",
                        1e3 * o.plug_width,
                        2e3 * y0
                    ),
                    (o.plug_width - 2.0 * y0).abs() / dx,
                    1.5,
                );
                // The plateau's own creep at the plug's edge against the plug's 1 % threshold:
                // near 1 the measured width turns on a small error in a tiny rate.
                if let Some(creep) = law.rheology.unyielded_rate() {
                    let threshold = 0.01 * analytic::shear_rate_for_stress(&law, g * H);
                    r.notes.push(format!(
                        "{tag}: the plateau creeps at {:.0} % of the plug threshold at the plug's edge",
                        100.0 * creep / threshold
                    ));
                }
            }
            timing.push(format!(
                "{tag}: {} steps, mean dt {:.3e} s, {:.1} s wall",
                o.steps, o.dt_mean, o.seconds
            ));
            if !fast {
                fig = fig.add(tag, o.points, Style::Points);
                if scheme == "implicit" {
                    let u = analytic::steady_channel(&law, g, H, 100);
                    let line: Vec<(f64, f64)> = (0..=200)
                        .map(|k| {
                            let y = 2.0 * H * k as f64 / 200.0;
                            (u[(100_i64 - k as i64).unsigned_abs() as usize], y)
                        })
                        .collect();
                    fig = fig.add(format!("exact: {}", m.label), line, Style::Line);
                }
            }
        }
    }
    // The stress-divergence operator of eq. 15, for comparison, on the standard model it can
    // run explicitly at an affordable step.
    if user_sets.is_empty() {
        let mut sets = models[1].sets.clone();
        sets.extend([
            "viscous.scheme=explicit".to_string(),
            "viscous.operator=stress_divergence".to_string(),
            "particles.dx=1e-3".to_string(),
        ]);
        let (o, _, _, _) = run_one(&sets, until)?;
        r.below(
            "profile L2 error: power law n = 1.5, stress divergence (eq. 15), explicit, dx = 2H/20",
            o.error,
            0.03,
        );
    }
    r.notes.extend(timing);
    if !fast {
        let png = "non_newtonian_profiles.png".to_string();
        save_png(&fig, &out.join(&png))?;
        r.files.push(png);
    }
    Ok(r)
}
