//! Two-phase checks (paper §2.6): layered Couette flow with a viscosity ratio of 100 against the
//! piecewise-linear steady profile, and a heavy layer at rest under water against the layered
//! hydrostatic pressure. Both count the particles whose neighbourhood is mostly of the other
//! phase, which must not grow: shifting must not mix the phases.

use super::{Report, load_case, prepare};
use crate::neighbours::PairList;
use crate::particles::{Kind, Particles};
use crate::plot::{Figure, Style, save_png};
use crate::simulation::Simulation;
use anyhow::Result;
use std::path::Path;

/// Fluid particles whose kernel-weighted fluid neighbourhood is more than half of another phase.
pub fn mixed_count<const D: usize>(p: &Particles<D>, pairs: &PairList<D>) -> usize {
    (0..p.len())
        .filter(|&i| p.kind[i] == Kind::Fluid)
        .filter(|&i| {
            let (mut own, mut other) = (0.0, 0.0);
            for k in pairs.range(i) {
                let j = pairs.neighbour[k] as usize;
                if p.kind[j] == Kind::Fluid {
                    if p.phase[j] == p.phase[i] {
                        own += pairs.w(k);
                    } else {
                        other += pairs.w(k);
                    }
                }
            }
            other > own
        })
        .count()
}

fn mixed(sim: &Simulation<2>) -> usize {
    mixed_count(&sim.state.particles, &sim.ws.neighbours.pairs)
}

/// Steady two-layer Couette profile: constant stress τ = V/(h₁/µ₁ + h₂/µ₂).
fn couette_exact(y: f64, v: f64, split: f64, height: f64, mu_lower: f64, mu_upper: f64) -> f64 {
    let tau = v / (split / mu_lower + (height - split) / mu_upper);
    if y < split {
        tau * y / mu_lower
    } else {
        tau * split / mu_lower + tau * (y - split) / mu_upper
    }
}

struct Layered {
    error: f64,
    mixed0: usize,
    mixed1: usize,
    points: Vec<(f64, f64)>,
}

fn two_layer_couette(sets: &[String]) -> Result<Layered> {
    let case = load_case("two_layer_couette.toml", sets)?;
    let (height, split) = (1e-3, 5e-4);
    let (mu_lower, mu_upper) = (
        case.materials["lower"].viscosity,
        case.materials["upper"].viscosity,
    );
    let v = case.wall[1].velocity[0];
    let mut sim = prepare(&case)?;
    let mixed0 = mixed(&sim);
    sim.advance_to(case.time.end)?;
    let p = &sim.state.particles;
    let (mut num, mut den, mut points) = (0.0, 0.0, Vec::new());
    for i in (0..p.len()).filter(|&i| p.kind[i] == Kind::Fluid) {
        let (y, u) = (p.position[i][1], p.velocity[i][0]);
        let e = couette_exact(y, v, split, height, mu_lower, mu_upper);
        num += (u - e).powi(2);
        den += e * e;
        points.push((u, y));
    }
    Ok(Layered {
        error: (num / den).sqrt(),
        mixed0,
        mixed1: mixed(&sim),
        points,
    })
}

pub fn run(out: &Path, fast: bool) -> Result<Report> {
    let mut r = Report::new("two_phase", fast);

    // 1. Two-layer Couette with the harmonic blend (the case's) and with each particle's own
    // viscosity (`own`, what the Lituya slide uses), then the paper's arithmetic blend.
    let spacings: &[f64] = if fast { &[5e-5] } else { &[5e-5, 2.5e-5] };
    let mut fig = Figure::new(
        "two-layer Couette (viscosity ratio 100): steady u(y)",
        "u_x (m/s)",
        "y (m)",
    );
    for &dx in spacings {
        let tag = format!("dx = L/{:.0}", 1e-3 / dx);
        for blend in ["harmonic", "own"] {
            let c = two_layer_couette(&[
                format!("particles.dx={dx}"),
                format!("viscous.blend={blend}"),
            ])?;
            r.below(
                format!("two-layer Couette L2 error, {blend} blend, {tag}"),
                c.error,
                0.03,
            );
            r.holds(
                format!(
                    "two-layer Couette mixed particles do not grow ({} → {}), {blend} blend, {tag}",
                    c.mixed0, c.mixed1
                ),
                c.mixed1 <= c.mixed0,
                "no growth",
            );
            fig = fig.add(format!("ISPH, {blend}, {tag}"), c.points, Style::Points);
        }
    }
    let arithmetic = two_layer_couette(&["viscous.blend=arithmetic".into()])?;
    r.notes.push(format!(
        "two-layer Couette with the paper's arithmetic blend (eq. 28), L/20: L2 error {:.3} (not a criterion: the blend stiffens the weak layer)",
        arithmetic.error
    ));
    if !fast {
        // The solve over the stiff rows only, at a Δt where the weak layer's explicit viscous
        // number is about 0.2 (`tests/viscous_step.rs` compares its start-up with the whole
        // solve's at two steps).
        let stiff_rows = two_layer_couette(&[
            "time.dt_max=2.5e-4".into(),
            "viscous.implicit_above=0.4".into(),
        ])?;
        r.below(
            "two-layer Couette L2 error, the weak layer stepped explicitly (viscous.implicit_above = 0.4, Δt = 0.25 ms), L/20",
            stiff_rows.error,
            0.03,
        );
        fig = fig.add(
            "ISPH, arithmetic (eq. 28), L/20",
            arithmetic.points,
            Style::Points,
        );
        let exact: Vec<(f64, f64)> = (0..=100)
            .map(|k| {
                let y = 1e-3 * k as f64 / 100.0;
                (couette_exact(y, 1e-4, 5e-4, 1e-3, 0.1, 1e-3), y)
            })
            .collect();
        fig = fig.add("exact", exact, Style::Line);
        let png = "two_layer_couette.png".to_string();
        save_png(&fig, &out.join(&png))?;
        r.files.push(png);
    }

    // 2. Heavy layer under water at rest.
    let sets: Vec<String> = if fast {
        // Past 2 s: without `solver.interface_relaxation_time` the interface pairs part by then.
        vec!["particles.dx=0.02".into(), "time.end=3".into()]
    } else {
        vec![]
    };
    let case = load_case("two_phase_hydrostatic.toml", &sets)?;
    let (rho_h, rho_l) = (
        case.materials["heavy"].density,
        case.materials["water"].density,
    );
    let g = case.physics.gravity[1].abs();
    let dx = case.particles.dx;
    let depth = 0.5;
    let mut sim = prepare(&case)?;
    let mixed0 = mixed(&sim);
    let p0 = &sim.state.particles;
    // The interface lies between the top heavy row and the bottom water row.
    let heavy = sim.state.phase_of("heavy").unwrap_or(0);
    let rows_of = |light: bool| {
        (0..p0.len())
            .filter(move |&i| p0.kind[i] == Kind::Fluid && (p0.phase[i] != heavy) == light)
            .map(|i| p0.position[i][1])
    };
    let split =
        0.5 * (rows_of(false).fold(f64::MIN, f64::max) + rows_of(true).fold(f64::MAX, f64::min));
    // Within 3h of the interface the colour function smooths the density by design (eq. 27),
    // so the pressure there follows ∫ρ̃g dz, not the sharp layered value; it is reported apart.
    let band = 3.0 * sim.state.h();
    let mut in_band = 0.0f64;
    // The interface rows: the top heavy row and the bottom water row.
    let rows: Vec<(u32, f64)> = (0..p0.len())
        .filter(|&i| p0.kind[i] == Kind::Fluid && (p0.position[i][1] - split).abs() < dx)
        .map(|i| (p0.id[i], p0.position[i][1]))
        .collect();
    let (mut bulk, mut speed, mut interface) = (0.0f64, 0.0f64, 0.0f64);
    let bottom = rho_l * g * (depth - split) + rho_h * g * split;
    let samples = 10;
    let mut profile = Vec::new();
    let mut stopped = None;
    for k in 1..=samples {
        let t = case.time.end * k as f64 / samples as f64;
        if let Err(e) = sim.advance_to(t) {
            stopped = Some(e.to_string());
            break;
        }
        let p = &sim.state.particles;
        // The free surface (p = 0) sits on the top row.
        let z_s = (0..p.len())
            .filter(|&i| p.kind[i] == Kind::Fluid)
            .map(|i| p.position[i][1])
            .fold(f64::MIN, f64::max);
        profile.clear();
        for i in (0..p.len()).filter(|&i| p.kind[i] == Kind::Fluid) {
            let z = p.position[i][1];
            let exact = if z > split {
                rho_l * g * (z_s - z)
            } else {
                rho_l * g * (z_s - split) + rho_h * g * (split - z)
            };
            speed = speed.max(p.velocity[i].norm());
            let error = (p.pressure[i] - exact).abs() / bottom;
            if (z - split).abs() < band {
                in_band = in_band.max(error);
            } else if z < z_s - 1.5 * dx {
                bulk = bulk.max(error);
            }
            profile.push((p.pressure[i], z));
            if let Some((_, z0)) = rows.iter().find(|(id, _)| *id == p.id[i]) {
                interface = interface.max((z - z0).abs() / dx);
            }
        }
    }
    let mixed1 = mixed(&sim);
    r.holds(
        "two-phase hydrostatic: runs to the end",
        stopped.is_none(),
        "no instability",
    );
    if let Some(e) = stopped {
        r.notes.push(format!("two-phase hydrostatic stopped: {e}"));
    }
    r.notes.push(format!(
        "two-phase hydrostatic: largest pressure error within 3h of the interface (colour smoothing) {in_band:.4} of the bottom pressure"
    ));
    r.below(
        "two-phase hydrostatic: bulk pressure error / bottom pressure (beyond 3h of the interface)",
        bulk,
        0.01,
    );
    r.below(
        "two-phase hydrostatic: max |u| / sqrt(g H)",
        speed / (g * depth).sqrt(),
        1e-3,
    );
    r.below(
        "two-phase hydrostatic: interface-row displacement / dx",
        interface,
        0.5,
    );
    r.holds(
        format!("two-phase hydrostatic mixed particles do not grow ({mixed0} → {mixed1})"),
        mixed1 <= mixed0,
        "no growth",
    );
    if !fast {
        let exact: Vec<(f64, f64)> = (0..=50)
            .map(|k| {
                let z = depth * k as f64 / 50.0;
                let p = if z > split {
                    rho_l * g * (depth - z)
                } else {
                    rho_l * g * (depth - split) + rho_h * g * (split - z)
                };
                (p, z)
            })
            .collect();
        let fig = Figure::new("two-phase hydrostatic pressure", "p (Pa)", "z (m)")
            .add("ISPH", profile, Style::Points)
            .add("layered hydrostatic", exact, Style::Line);
        let png = "two_phase_hydrostatic.png".to_string();
        save_png(&fig, &out.join(&png))?;
        r.files.push(png);
    }
    Ok(r)
}
