//! Yield-stress checks (method-notes §3.3 and §3.8): a Bingham block that must stand at
//! ρgH/τ_y = 1 and slump at 8, and a viscoplastic dam break that must come to rest in a
//! monotone deposit whose runout falls as τ_y rises.

use super::{Report, load_case, prepare};
use crate::output::write_table;
use crate::particles::Kind;
use crate::plot::{Figure, Style, save_png};
use crate::probes::{front, surface_elevation};
use anyhow::Result;
use std::path::Path;

const H: f64 = 0.1;

struct Block {
    corner_displacement: f64,
    height_drop: f64,
}

fn block(yield_stress: f64, dx: f64) -> Result<Block> {
    let case = load_case(
        "bingham_block.toml",
        &[
            format!("materials.block.yield_stress={yield_stress}"),
            format!("particles.dx={dx}"),
        ],
    )?;
    let mut sim = prepare(&case)?;
    let p = &sim.state.particles;
    let fluid = (0..p.len()).filter(|&i| p.kind[i] == Kind::Fluid);
    // The top right corner particle, by identity.
    let corner = fluid
        .max_by(|&a, &b| {
            let s = |i: usize| p.position[i][0] + p.position[i][1];
            s(a).total_cmp(&s(b))
        })
        .expect("the block has particles");
    let (corner_id, corner0) = (p.id[corner], p.position[corner]);
    let top = |sim: &crate::simulation::Simulation<2>| {
        let p = &sim.state.particles;
        (0..p.len())
            .filter(|&i| p.kind[i] == Kind::Fluid)
            .map(|i| p.position[i][1])
            .fold(f64::MIN, f64::max)
    };
    let top0 = top(&sim);
    sim.advance_to(case.time.end)?;
    let p = &sim.state.particles;
    let now = (0..p.len())
        .find(|&i| p.id[i] == corner_id)
        .map(|i| p.position[i])
        .expect("the corner particle is still there");
    Ok(Block {
        corner_displacement: (now - corner0).norm() / H,
        height_drop: (top0 - top(&sim)) / H,
    })
}

struct Slump {
    runout: f64,
    speed_ratio: f64,
    deposit: Vec<(f64, f64)>,
    rise: f64,
    history: Vec<(f64, f64)>,
}

fn slump(yield_stress: f64, dx: f64, end: f64) -> Result<Slump> {
    let case = load_case(
        "bingham_slump.toml",
        &[
            format!("materials.slurry.yield_stress={yield_stress}"),
            format!("particles.dx={dx}"),
            format!("time.end={end}"),
        ],
    )?;
    let mut sim = prepare(&case)?;
    let speed = |sim: &crate::simulation::Simulation<2>| {
        let p = &sim.state.particles;
        (0..p.len())
            .filter(|&i| p.kind[i] == Kind::Fluid)
            .map(|i| p.velocity[i].norm())
            .fold(0.0, f64::max)
    };
    let (mut peak, mut history, mut t) = (0.0f64, Vec::new(), 0.0);
    while t < end - 1e-12 {
        t = (t + 0.05).min(end);
        sim.advance_to(t)?;
        peak = peak.max(speed(&sim));
        history.push((t, front(&sim.state, 0).unwrap_or(f64::NAN)));
    }
    let runout = front(&sim.state, 0).unwrap_or(f64::NAN);
    // The deposit from two columns off the back wall to the front, on the lattice columns.
    let mut deposit = Vec::new();
    let mut x = 2.5 * dx;
    while x < runout {
        if let Some(z) = surface_elevation(&sim.state, x) {
            deposit.push((x, z));
        }
        x += dx;
    }
    let rise = deposit
        .windows(2)
        .map(|w| w[1].1 - w[0].1)
        .fold(0.0, f64::max);
    Ok(Slump {
        runout,
        speed_ratio: speed(&sim) / peak,
        deposit,
        rise: rise / dx,
        history,
    })
}

pub fn run(out: &Path, fast: bool) -> Result<Report> {
    let mut r = Report::new("bingham", fast);
    let (rho, g) = (1000.0, 9.81);
    // H/20: at H/10 the slump is under-resolved (its runout doubles).
    let dx = 0.005;
    let standing = block(rho * g * H, dx)?;
    r.below(
        "block rho g H / tau_y = 1: top-corner displacement / H over 2 s",
        standing.corner_displacement,
        0.05,
    );
    if !fast {
        // Halving dx must not let it creep more: without the case's density-invariant source
        // the block lost volume at the floor and yielded at H/40 (docs/validation.md).
        let finer = block(rho * g * H, dx / 2.0)?;
        r.below(
            "block rho g H / tau_y = 1 at H/40: top-corner displacement / H over 2 s",
            finer.corner_displacement,
            0.05,
        );
    }
    let slumping = block(rho * g * H / 8.0, dx)?;
    r.above(
        "block rho g H / tau_y = 8: height drop / H over 2 s",
        slumping.height_drop,
        0.3,
    );

    let (yields, end): (&[f64], f64) = if fast {
        (&[50.0, 100.0], 3.0)
    } else {
        (&[25.0, 50.0, 100.0], 3.0)
    };
    let mut runouts = Vec::new();
    let mut fig = Figure::new("Bingham slump: final deposit", "x (m)", "z (m)");
    let mut front_fig = Figure::new("Bingham slump: front", "t (s)", "x_front (m)");
    for &tau in yields {
        let s = slump(tau, dx, end)?;
        r.below(
            format!("slump tau_y = {tau} Pa: final / peak max |u|"),
            s.speed_ratio,
            0.02,
        );
        // Each column's top is within dx/2 of the surface, so a monotone deposit can still
        // show a rise of up to one dx between neighbouring columns.
        r.below(
            format!("slump tau_y = {tau} Pa: largest rise of the deposit / dx"),
            s.rise,
            1.0,
        );
        r.notes.push(format!(
            "slump tau_y = {tau} Pa: runout {:.4} m at t = {end} s",
            s.runout
        ));
        if !fast {
            let name = format!("slump_deposit_tau{tau}.csv");
            let rows: Vec<Vec<f64>> = s.deposit.iter().map(|(x, z)| vec![*x, *z]).collect();
            write_table(&out.join(&name), &["x_m", "elevation_m"], &rows)?;
            r.files.push(name);
            fig = fig.add(format!("tau_y = {tau} Pa"), s.deposit, Style::Line);
            front_fig = front_fig.add(format!("tau_y = {tau} Pa"), s.history, Style::Line);
        }
        runouts.push(s.runout);
    }
    r.holds(
        format!("slump runout falls as tau_y rises: {runouts:.4?} m"),
        runouts.windows(2).all(|w| w[1] < w[0]),
        "strictly decreasing",
    );
    if !fast {
        for (png, f) in [("slump_deposit.png", fig), ("slump_front.png", front_fig)] {
            save_png(&f, &out.join(png))?;
            r.files.push(png.into());
        }
    }
    Ok(r)
}
