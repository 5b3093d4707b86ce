//! Hydrostatic tank (method-notes §3.5): pressure, stillness, surface and free-surface flags.

use super::{Report, load_case, prepare};
use crate::particles::Kind;
use crate::plot::{Figure, Style, save_png};
use anyhow::Result;
use std::path::Path;

pub fn run(out: &Path, fast: bool) -> Result<Report> {
    let sets: Vec<String> = if fast {
        vec!["particles.dx=0.05".into(), "time.end=1.5".into()]
    } else {
        vec![]
    };
    let case = load_case("hydrostatic.toml", &sets)?;
    let mut sim = prepare(&case)?;
    let (rho, g) = (
        case.materials["water"].density,
        case.physics.gravity[1].abs(),
    );
    let depth = 1.0;
    let dx = case.particles.dx;
    let p0 = &sim.state.particles;
    let fluid: Vec<usize> = (0..p0.len())
        .filter(|&i| p0.kind[i] == Kind::Fluid)
        .collect();
    let top0 = fluid
        .iter()
        .map(|&i| p0.position[i][1])
        .fold(f64::MIN, f64::max);
    let top_row_count = fluid
        .iter()
        .filter(|&&i| (p0.position[i][1] - top0).abs() < 1e-9)
        .count();
    let (mut bulk, mut wall, mut speed, mut surface, mut fs_count_error) =
        (0.0f64, 0.0f64, 0.0f64, 0.0f64, 0usize);
    let mut profile = Vec::new();
    let t_end = case.time.end;
    let samples = 10;
    for k in 1..=samples {
        let t = t_end * k as f64 / samples as f64;
        sim.advance_to(t)?;
        if t < 1.0 - 1e-9 {
            continue;
        }
        let p = &sim.state.particles;
        let z_s = (0..p.len())
            .filter(|&i| p.kind[i] == Kind::Fluid)
            .map(|i| p.position[i][1])
            .fold(f64::MIN, f64::max);
        surface = surface.max((z_s - top0).abs() / dx);
        let fs = (0..p.len())
            .filter(|&i| p.kind[i] == Kind::Fluid && p.free_surface[i])
            .count();
        fs_count_error = fs_count_error.max(fs.abs_diff(top_row_count));
        profile.clear();
        for i in 0..p.len() {
            let exact = rho * g * (z_s - p.position[i][1]);
            let error = (p.pressure[i] - exact).abs() / (rho * g * depth);
            match p.kind[i] {
                Kind::Fluid => {
                    speed = speed.max(p.velocity[i].norm());
                    if p.position[i][1] < z_s - 1.5 * dx {
                        bulk = bulk.max(error);
                    }
                    profile.push((p.pressure[i], p.position[i][1]));
                }
                Kind::Wall if !p.free_surface[i] => wall = wall.max(error),
                _ => {}
            }
        }
    }
    let mut r = Report::new("hydrostatic", fast);
    r.below("bulk pressure error / (rho g H), t in [1, end]", bulk, 0.01);
    r.below("wall pressure error / (rho g H)", wall, 0.02);
    r.below("max |u| / sqrt(g H)", speed / (g * depth).sqrt(), 1e-3);
    r.below("surface row displacement / dx", surface, 0.5);
    r.holds(
        format!("free-surface particles = top row ({top_row_count}), largest difference {fs_count_error}"),
        fs_count_error == 0,
        "= 0",
    );
    let exact: Vec<(f64, f64)> = (0..=20)
        .map(|k| {
            let z = top0 * k as f64 / 20.0;
            (rho * g * (top0 - z), z)
        })
        .collect();
    let fig = Figure::new(
        format!("Hydrostatic tank, t = {t_end} s"),
        "pressure (Pa)",
        "height z (m)",
    )
    .add("ISPH fluid particles", profile, Style::Points)
    .add("rho g (z_s - z)", exact, Style::Line);
    save_png(&fig, &out.join("hydrostatic_pressure.png"))?;
    r.files.push("hydrostatic_pressure.png".into());
    Ok(r)
}
