//! k-ε turbulence: the channel at Re_τ = 587.19 against the DNS of Moser, Kim & Mansour (1999)
//! (method-notes §3.7), and the laminar limit (Poiseuille start-up unchanged with k-ε on).

use super::{Report, load_case, prepare};
use crate::particles::Kind;
use crate::plot::{Figure, Style, save_png};
use crate::probes::velocity_at;
use crate::simulation::Simulation;
use crate::vector::Vector;
use anyhow::Result;
use std::path::Path;
use std::time::Instant;

const RE_TAU: f64 = 587.19;
/// U⁺(y⁺) of the DNS, chan590 profile as tabulated in method-notes §3.7 (table and raw nodes).
const DNS: [(f64, f64); 15] = [
    (1.0, 1.0),
    (5.0, 4.827),
    (10.0, 8.460),
    (20.0, 12.022),
    (30.0, 13.526),
    (39.35, 14.313),
    (50.0, 14.913),
    (100.0, 16.543),
    (107.12, 16.713),
    (200.0, 18.388),
    (260.96, 19.199),
    (300.0, 19.627),
    (389.37, 20.415),
    (400.0, 20.491),
    (587.19, 21.263),
];
const DNS_CENTRE: f64 = 21.263;
/// Trapezoidal bulk velocity of the 129-point DNS profile (method-notes §3.7).
const DNS_BULK: f64 = 18.65;

/// The DNS U⁺ at y⁺, linear in ln y⁺ between nodes (the log layer is straight there).
fn dns(y_plus: f64) -> f64 {
    let i = DNS
        .windows(2)
        .position(|w| y_plus <= w[1].0)
        .unwrap_or(DNS.len() - 2);
    let ((y0, u0), (y1, u1)) = (DNS[i], DNS[i + 1]);
    u0 + (u1 - u0) * (y_plus / y0).ln() / (y1 / y0).ln()
}

/// Layer means over the half channel (folded about the centreline), in wall units (u_τ = h =
/// 1): layer b holds the particles with wall distance in [b dx, (b + 1) dx).
#[derive(Default)]
struct Layers {
    y: Vec<f64>,
    u: Vec<f64>,
    k: Vec<f64>,
    nu_t: Vec<f64>,
    y_plus_first: f64,
    samples: usize,
}

impl Layers {
    fn add(&mut self, sim: &Simulation<2>) {
        let p = &sim.state.particles;
        let dx = sim.state.settings.dx;
        let n = (1.0 / dx).round() as usize;
        if self.y.is_empty() {
            self.y = (0..n).map(|b| (b as f64 + 0.5) * dx).collect();
            self.u = vec![0.0; n];
            self.k = vec![0.0; n];
            self.nu_t = vec![0.0; n];
        }
        let (mut sum, mut count) = (vec![[0.0; 3]; n], vec![0usize; n]);
        let (mut y_plus, mut first) = (0.0, 0);
        for i in 0..p.len() {
            if p.kind[i] != Kind::Fluid {
                continue;
            }
            let y = p.position[i][1].min(2.0 - p.position[i][1]).max(0.0);
            let b = ((y / dx) as usize).min(n - 1);
            sum[b][0] += p.velocity[i][0];
            sum[b][1] += p.turbulent_energy[i];
            sum[b][2] += p.eddy_viscosity[i];
            count[b] += 1;
            if b == 0 {
                y_plus += p.wall_y_plus[i];
                first += 1;
            }
        }
        for b in 0..n {
            let c = count[b].max(1) as f64;
            self.u[b] += sum[b][0] / c;
            self.k[b] += sum[b][1] / c;
            self.nu_t[b] += sum[b][2] / c;
        }
        self.y_plus_first += y_plus / first.max(1) as f64;
        self.samples += 1;
    }

    fn mean(values: &[f64], samples: usize) -> Vec<f64> {
        values.iter().map(|v| v / samples as f64).collect()
    }
}

/// The log-law start of method-notes §3.7: u⁺ = ln(y⁺)/κ + 5.2 (u⁺ = y⁺ below y⁺ = 11.225),
/// k = 1/√C_µ, ε = 1/(κy).
fn start_from_log_law(sim: &mut Simulation<2>) {
    let model = sim
        .state
        .settings
        .turbulence
        .expect("the case is turbulent");
    let p = &mut sim.state.particles;
    for i in 0..p.len() {
        if p.kind[i] != Kind::Fluid {
            continue;
        }
        let y = p.position[i][1].min(2.0 - p.position[i][1]);
        let y_plus = y * RE_TAU;
        let u_plus = if y_plus < model.y_plus_switch {
            y_plus
        } else {
            y_plus.ln() / model.kappa + 5.2
        };
        p.velocity[i] = Vector([u_plus, 0.0]);
        p.turbulent_energy[i] = 1.0 / model.c_mu.sqrt();
        p.dissipation[i] = 1.0 / (model.kappa * y);
    }
}

pub fn run(out: &Path, fast: bool) -> Result<Report> {
    let mut r = Report::new("turbulent_channel", fast);
    // Fast: dx = h/10, first layer at y⁺ = 29; full: h/20, y⁺ = 14.7.
    let (dx, settle, average) = if fast {
        (0.1, 15.0, 5.0)
    } else {
        (0.05, 25.0, 10.0)
    };
    let case = load_case(
        "turbulent_channel.toml",
        &[format!("particles.dx={dx}"), "output.frames=false".into()],
    )?;
    let mut sim = prepare(&case)?;
    start_from_log_law(&mut sim);
    let started = Instant::now();
    sim.advance_to(settle)?;
    let centreline = |sim: &Simulation<2>| {
        let x = 0.5 * (sim.state.domain.min[0] + sim.state.domain.max[0]);
        velocity_at(&sim.state, Vector([x, 1.0])).map_or(f64::NAN, |v| v[0])
    };
    let centre_before = centreline(&sim);
    let mut layers = Layers::default();
    let samples = 10;
    for s in 1..=samples {
        sim.advance_to(settle + average * s as f64 / samples as f64)?;
        layers.add(&sim);
    }
    let centre = centreline(&sim);
    r.below(
        "|U_c+ change| / U_c+ over the averaging window (steady state)",
        ((centre - centre_before) / centre).abs(),
        0.01,
    );
    let (y, u) = (&layers.y, Layers::mean(&layers.u, layers.samples));
    let (k, nu_t) = (
        Layers::mean(&layers.k, layers.samples),
        Layers::mean(&layers.nu_t, layers.samples),
    );
    r.notes.push(format!(
        "dx = h/{:.0}, {} steps to t = {} h/u_τ in {:.1} s; profile averaged over the last {average} h/u_τ; mean y⁺ of the first layer {:.1}",
        1.0 / dx,
        sim.state.step,
        settle + average,
        started.elapsed().as_secs_f64(),
        layers.y_plus_first / layers.samples as f64
    ));

    // U⁺ against the DNS in 30 ≤ y⁺ ≤ 0.3 Re_τ.
    let mut worst: f64 = 0.0;
    for (yb, ub) in y.iter().zip(&u) {
        let y_plus = yb * RE_TAU;
        if (30.0..=0.3 * RE_TAU).contains(&y_plus) {
            worst = worst.max((ub / dns(y_plus) - 1.0).abs());
        }
    }
    r.below(
        "max |U+/U+_DNS - 1| for 30 <= y+ <= 0.3 Re_tau",
        worst,
        0.05,
    );
    r.below("|U_c+/21.263 - 1|", (centre / DNS_CENTRE - 1.0).abs(), 0.05);
    // Bulk: trapezoid over the layer means with u = 0 at the wall and the centre value.
    let mut nodes: Vec<(f64, f64)> = vec![(0.0, 0.0)];
    nodes.extend(y.iter().copied().zip(u.iter().copied()));
    nodes.push((1.0, centre));
    let bulk: f64 = nodes
        .windows(2)
        .map(|w| 0.5 * (w[0].1 + w[1].1) * (w[1].0 - w[0].0))
        .sum();
    r.below("|U_b+/18.65 - 1|", (bulk / DNS_BULK - 1.0).abs(), 0.05);
    r.below(
        "|k+ of the first layer / 3.33 - 1|",
        (k[0] * case.turbulence.c_mu.sqrt() - 1.0).abs(),
        0.3,
    );
    // Total shear (ν + ν_T) dU/dy = 1 − y between layers, beyond the reach of the wall
    // function's shear (one kernel support from the wall).
    let nu = 1.0 / RE_TAU;
    let reach = sim.state.kernel.support();
    let mut shear_error: f64 = 0.0;
    for b in 0..y.len() - 1 {
        let ym = 0.5 * (y[b] + y[b + 1]);
        if ym < reach || ym > 0.9 {
            continue;
        }
        let stress = (nu + 0.5 * (nu_t[b] + nu_t[b + 1])) * (u[b + 1] - u[b]) / (y[b + 1] - y[b]);
        shear_error = shear_error.max((stress - (1.0 - ym)).abs());
    }
    r.below(
        "max |total shear - (1 - y/h)| / u_tau^2, y > one support",
        shear_error,
        0.05,
    );

    if !fast {
        let mut csv = String::from("y_plus,u_plus,u_plus_dns,k_plus,nu_t_plus\n");
        for b in 0..y.len() {
            csv += &format!(
                "{},{},{},{},{}\n",
                y[b] * RE_TAU,
                u[b],
                dns(y[b] * RE_TAU),
                k[b],
                nu_t[b] * RE_TAU
            );
        }
        crate::output::write_atomic(&out.join("turbulent_channel_profile.csv"), csv.as_bytes())?;
        r.files.push("turbulent_channel_profile.csv".into());
        let kappa = case.turbulence.kappa;
        let log_law: Vec<(f64, f64)> = (0..=40)
            .map(|i| {
                let y_plus = 10f64.powf(1.0 + 1.77 * i as f64 / 40.0);
                (y_plus, y_plus.ln() / kappa + 5.2)
            })
            .collect();
        let fig = Figure::new("Turbulent channel, Re_tau = 587: U+ against y+", "y+", "U+")
            .log_x()
            .add(
                "ISPH k-epsilon (layer means)",
                y.iter()
                    .map(|v| v * RE_TAU)
                    .zip(u.iter().copied())
                    .collect(),
                Style::Points,
            )
            .add("DNS (Moser, Kim & Mansour 1999)", DNS.to_vec(), Style::Line)
            .add("log law, kappa = 0.41, B = 5.2", log_law, Style::Line);
        save_png(&fig, &out.join("turbulent_channel_u_plus.png"))?;
        r.files.push("turbulent_channel_u_plus.png".into());
    }
    Ok(r)
}

/// The Poiseuille start-up of `cases/poiseuille.toml` with and without k-ε on: at this Reynolds
/// number (≈ 0.01) turbulence must decay and leave the laminar profile unchanged within 1 %.
pub fn laminar_limit(out: &Path, fast: bool) -> Result<Report> {
    let mut r = Report::new("laminar_limit", fast);
    let (dx, end) = if fast { (1e-4, 0.225) } else { (5e-5, 1.0) };
    let base = [format!("particles.dx={dx}"), format!("time.end={end}")];
    let profile = |turbulent: bool| -> Result<(Vec<(f64, f64)>, f64)> {
        let mut sets = base.to_vec();
        if turbulent {
            sets.push("materials.water.turbulent=true".into());
        }
        let mut sim = prepare(&load_case("poiseuille.toml", &sets)?)?;
        sim.advance_to(end)?;
        let x = 0.5 * (sim.state.domain.min[0] + sim.state.domain.max[0]);
        let points = (1..40)
            .map(|k| {
                let y = 1e-3 * k as f64 / 40.0;
                let u = velocity_at(&sim.state, Vector([x, y])).map_or(f64::NAN, |v| v[0]);
                (u, y)
            })
            .collect();
        let p = &sim.state.particles;
        let nu_t = (0..p.len())
            .filter(|&i| p.kind[i] == Kind::Fluid)
            .map(|i| p.eddy_viscosity[i])
            .fold(0.0, f64::max);
        Ok((points, nu_t))
    };
    let (laminar, _) = profile(false)?;
    let (turbulent, nu_t) = profile(true)?;
    let peak = laminar.iter().map(|p| p.0.abs()).fold(0.0, f64::max);
    let difference = laminar
        .iter()
        .zip(&turbulent)
        .map(|(a, b)| (a.0 - b.0).abs())
        .fold(0.0, f64::max)
        / peak;
    r.below(
        "max |u_k-eps - u_laminar| / u_max at the end",
        difference,
        0.01,
    );
    r.below("largest nu_T / nu at the end", nu_t / 1e-6, 0.01);
    if !fast {
        let fig = Figure::new(
            "Poiseuille start-up with and without k-epsilon",
            "u_x (m/s)",
            "y (m)",
        )
        .add("laminar", laminar, Style::Line)
        .add("k-epsilon on", turbulent, Style::Points);
        save_png(&fig, &out.join("laminar_limit.png"))?;
        r.files.push("laminar_limit.png".into());
    }
    Ok(r)
}
