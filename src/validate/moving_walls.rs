//! Walls in motion and frictionless walls (issue 4, validations 3 and 4): a piston wave maker
//! driven by the paper's eq. 30, and a block sliding down a free-slip 45° slope.

use super::{Report, load_case, prepare, volume_fraction};
use crate::output::write_table;
use crate::particles::Kind;
use crate::plot::{Figure, Style, save_png};
use crate::probes::surface_elevation;
use crate::simulation::Simulation;
use crate::vector::Vector;
use anyhow::Result;
use std::path::Path;

pub fn piston(out: &Path, fast: bool) -> Result<Report> {
    let sets: Vec<String> = if fast {
        vec!["particles.dx=0.01".into(), "time.end=1.5".into()]
    } else {
        vec![]
    };
    let case = load_case("piston.toml", &sets)?;
    let (depth, g) = (0.1, case.physics.gravity[1].abs());
    let mut sim = prepare(&case)?;
    let p = &sim.state.particles;
    let piston_particle = (0..p.len())
        .find(|&i| p.kind[i] == Kind::Wall && p.wall_body[i] == 0)
        .expect("the piston has wall particles");
    let id = p.id[piston_particle];
    let start = p.position[piston_particle];
    let fraction0 = volume_fraction(&sim);
    let motion = sim.state.walls[0].motion.clone();
    let gauge_x = match &case.probe[0] {
        crate::case::schema::ProbeSpec::Elevation { x, .. } => *x,
        _ => 1.0,
    };
    let (mut position_error, mut velocity_error, mut gauge, mut peak): (f64, f64, Vec<_>, f64) =
        (0.0, 0.0, Vec::new(), 0.0);
    let mut t = 0.0;
    while t < case.time.end - 1e-12 {
        t = (t + 0.01).min(case.time.end);
        sim.advance_to(t)?;
        let p = &sim.state.particles;
        let i = (0..p.len())
            .find(|&i| p.id[i] == id)
            .expect("piston particle");
        let expected = start + Vector(motion.displacement(0.0, sim.state.time));
        position_error = position_error.max((p.position[i] - expected).norm());
        let v = Vector(motion.velocity(sim.state.time));
        velocity_error = velocity_error.max((p.velocity[i] - v).norm());
        let eta = surface_elevation(&sim.state, gauge_x).unwrap_or(f64::NAN) - depth;
        peak = peak.max(eta);
        gauge.push((sim.state.time, eta));
    }
    let mut r = Report::new("piston", fast);
    let dx = case.particles.dx;
    r.below(
        "piston position error / dx (against the integral of eq. 30)",
        position_error / dx,
        1e-9,
    );
    r.below(
        "piston particle velocity error / peak speed",
        velocity_error / 0.2,
        1e-12,
    );
    r.below(
        "relative change of the interior kernel volume fraction",
        (volume_fraction(&sim) - fraction0).abs() / fraction0,
        0.02,
    );
    // A piston pushing at U into still water of depth d makes a simple wave whose height follows
    // from the Riemann invariant: √(g(d + η)) = √(gd) + U/2.
    let c0 = (g * depth).sqrt();
    let simple_wave = (c0 + 0.1).powi(2) / g - depth;
    r.below(
        format!(
            "gauge peak elevation against the simple-wave height {simple_wave:.4} m, relative error"
        ),
        (peak - simple_wave).abs() / simple_wave,
        0.1,
    );
    r.notes.push(format!(
        "gauge peak elevation {peak:.4} m at x = {gauge_x} m"
    ));
    if !fast {
        let rows: Vec<Vec<f64>> = gauge.iter().map(|(t, e)| vec![*t, *e]).collect();
        write_table(&out.join("gauge.csv"), &["time_s", "elevation_m"], &rows)?;
        r.files.push("gauge.csv".into());
        let fig = Figure::new("piston wave at the gauge", "t (s)", "eta (m)")
            .add("ISPH", gauge, Style::Line)
            .add(
                "simple-wave height",
                vec![(0.0, simple_wave), (case.time.end, simple_wave)],
                Style::Line,
            );
        save_png(&fig, &out.join("piston_gauge.png"))?;
        r.files.push("piston_gauge.png".into());
    }
    Ok(r)
}

pub fn free_slip_slope(out: &Path, fast: bool) -> Result<Report> {
    let sets: Vec<String> = if fast {
        vec!["particles.dx=0.01".into()]
    } else {
        vec![]
    };
    let case = load_case("free_slip_slope.toml", &sets)?;
    let g = case.physics.gravity[1].abs();
    let along = Vector([1.0, -1.0]) * std::f64::consts::FRAC_1_SQRT_2;
    let mut sim = prepare(&case)?;
    let centroid = |sim: &Simulation<2>| {
        let p = &sim.state.particles;
        let fluid: Vec<usize> = (0..p.len()).filter(|&i| p.kind[i] == Kind::Fluid).collect();
        let sum = fluid
            .iter()
            .fold(Vector::<2>::zero(), |s, &i| s + p.position[i]);
        sum / fluid.len() as f64
    };
    let c0 = centroid(&sim);
    let mut travel = Vec::new();
    let mut t = 0.0;
    while t < case.time.end - 1e-12 {
        t = (t + 0.01).min(case.time.end);
        sim.advance_to(t)?;
        travel.push((sim.state.time, (centroid(&sim) - c0).dot(&along)));
    }
    // Least squares for s = a t²/2.
    let (num, den) = travel.iter().fold((0.0, 0.0), |(n, d), (t, s)| {
        let x = 0.5 * t * t;
        (n + x * s, d + x * x)
    });
    let a = num / den;
    let exact = g * std::f64::consts::FRAC_1_SQRT_2;
    let mut r = Report::new("free_slip_slope", fast);
    r.below(
        format!("centroid acceleration {a:.4} m/s² against g sin 45° = {exact:.4}, relative error"),
        (a - exact).abs() / exact,
        0.02,
    );
    if !fast {
        let rows: Vec<Vec<f64>> = travel.iter().map(|(t, s)| vec![*t, *s]).collect();
        write_table(&out.join("travel.csv"), &["time_s", "travel_m"], &rows)?;
        r.files.push("travel.csv".into());
        let exact_line: Vec<(f64, f64)> = travel
            .iter()
            .map(|(t, _)| (*t, 0.5 * exact * t * t))
            .collect();
        let fig = Figure::new("block on a free-slip 45° slope", "t (s)", "travel (m)")
            .add("ISPH centroid", travel, Style::Points)
            .add("g sin 45° t²/2", exact_line, Style::Line);
        save_png(&fig, &out.join("slope_travel.png"))?;
        r.files.push("slope_travel.png".into());
    }
    Ok(r)
}
