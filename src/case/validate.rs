//! Physical and logical checks on a parsed case. Each problem names the key, the value and the
//! reason.

use super::geometry;
use super::schema::{Case, MotionSpec, ProbeSpec, Shape, VelocityField};
use crate::physics::interface::InterfaceDensity;
use crate::physics::viscosity::{Operator, Scheme};

pub fn check(c: &Case) -> Vec<String> {
    let mut p = Vec::new();
    let mut positive = |key: &str, v: f64| {
        if !(v.is_finite() && v > 0.0) {
            p.push(format!("{key} = {v}: must be a positive number"));
        }
    };
    positive("particles.dx", c.particles.dx);
    positive("particles.smoothing_ratio", c.particles.smoothing_ratio);
    positive("time.end", c.time.end);
    positive("time.cfl", c.time.cfl);
    positive("time.viscous_number", c.time.viscous_number);
    positive("time.force_number", c.time.force_number);
    positive("time.dt_max", c.time.dt_max);
    positive("time.dt_min", c.time.dt_min);
    positive("solver.tolerance", c.solver.tolerance);
    positive("viscous.tolerance", c.viscous.tolerance);
    positive("output.interval", c.output.interval);
    positive("free_surface.threshold", c.free_surface.threshold);
    positive("shifting.cap", c.shifting.cap);
    for (name, m) in &c.materials {
        positive(&format!("materials.{name}.density"), m.density);
    }
    let t = &c.turbulence;
    for (key, value) in [
        ("c_mu", t.c_mu),
        ("c_epsilon1", t.c_epsilon1),
        ("c_epsilon2", t.c_epsilon2),
        ("sigma_k", t.sigma_k),
        ("sigma_epsilon", t.sigma_epsilon),
        ("kappa", t.kappa),
        ("log_law_e", t.log_law_e),
        ("y_plus_switch", t.y_plus_switch),
        ("production_limit", t.production_limit),
        ("k_min", t.k_min),
        ("epsilon_min", t.epsilon_min),
        ("initial_k", t.initial_k),
        ("initial_epsilon", t.initial_epsilon),
    ] {
        positive(&format!("turbulence.{key}"), value);
    }
    if let Some(l) = t.max_length_scale {
        positive("turbulence.max_length_scale", l);
    }
    if c.time.dt_min >= c.time.dt_max {
        p.push(format!(
            "time.dt_min = {} is not below time.dt_max = {}: no time step can satisfy both",
            c.time.dt_min, c.time.dt_max
        ));
    }
    if c.free_surface.ramp.is_nan() || c.free_surface.ramp < 0.0 {
        p.push(format!(
            "free_surface.ramp = {}: must be ≥ 0",
            c.free_surface.ramp
        ));
    }
    if c.output.checkpoint_interval.is_nan() || c.output.checkpoint_interval < 0.0 {
        p.push(format!(
            "output.checkpoint_interval = {}: must be ≥ 0 (0: with every frame interval)",
            c.output.checkpoint_interval
        ));
    }
    if c.output.probe_interval < 0.0 {
        p.push(format!(
            "output.probe_interval = {}: must be ≥ 0",
            c.output.probe_interval
        ));
    }
    if let Some(d) = c.time.droplet_cfl
        && !(d >= c.time.cfl && d <= 1.0)
    {
        p.push(format!(
            "time.droplet_cfl = {d}: must be between time.cfl ({}) and 1 (a droplet may move at most h in a step)",
            c.time.cfl
        ));
    }
    if !(c.output.froude_scale > 0.0 && c.output.froude_scale.is_finite()) {
        p.push(format!(
            "output.froude_scale = {}: must be a positive length ratio (1: no scaling)",
            c.output.froude_scale
        ));
    }
    if !(0.0..=1.0).contains(&c.solver.density_relaxation) {
        p.push(format!(
            "solver.density_relaxation = {}: must be in [0, 1]",
            c.solver.density_relaxation
        ));
    }
    for (key, time) in [
        ("density_relaxation_time", c.solver.density_relaxation_time),
        (
            "divergence_relaxation_time",
            c.solver.divergence_relaxation_time,
        ),
    ] {
        if !(time >= 0.0 && time.is_finite()) {
            p.push(format!("solver.{key} = {time}: must be a time ≥ 0 s"));
        }
    }
    if c.solver.multigrid_reuse == 0 {
        p.push(
            "solver.multigrid_reuse = 0: must be at least 1 (the steps one hierarchy serves)"
                .into(),
        );
    }
    if !(c.solver.runaway_speed >= 0.0 && c.solver.runaway_speed.is_finite()) {
        p.push(format!(
            "solver.runaway_speed = {}: must be a speed ≥ 0 m/s (0: off)",
            c.solver.runaway_speed
        ));
    }
    if c.viscous.scheme == Scheme::Implicit && c.viscous.operator == Operator::StressDivergence {
        p.push(
            "viscous.operator = stress_divergence with viscous.scheme = implicit: the implicit step uses the Morris operator; choose one of them".into(),
        );
    }
    let relaxation = c.solver.interface_relaxation_time;
    if !(relaxation >= 0.0 && relaxation.is_finite()) {
        p.push(format!(
            "solver.interface_relaxation_time = {relaxation}: must be a time ≥ 0 s (0: at once)"
        ));
    } else if relaxation > 0.0 && c.solver.interface_density != InterfaceDensity::Sharp {
        p.push(format!(
            "solver.interface_relaxation_time = {relaxation} with solver.interface_density = smoothed: it relaxes the sharp densities' interface distances; set solver.interface_density = \"sharp\" or remove it"
        ));
    }
    let above = c.viscous.implicit_above;
    if !(0.0..=1.0).contains(&above) {
        // Above 1 an explicit row's new velocity is no longer a weighted mean of the old ones.
        p.push(format!(
            "viscous.implicit_above = {above}: must be between 0 (every row implicit) and 1 (the explicit step's stability limit)"
        ));
    } else if above > 0.0 && c.viscous.scheme != Scheme::Implicit {
        p.push(format!(
            "viscous.implicit_above = {above} with viscous.scheme = explicit: it chooses the rows of the implicit solve; set viscous.scheme = \"implicit\" or remove it"
        ));
    }
    if c.viscous.max_iterations == 0 {
        p.push("viscous.max_iterations = 0: must be at least 1".into());
    }
    if c.solver.max_iterations == 0 {
        p.push("solver.max_iterations = 0: must be at least 1".into());
    }
    if c.shifting.d0 < 0.0 || c.shifting.a < 0.0 {
        p.push(format!(
            "shifting.a = {}, shifting.d0 = {}: must be ≥ 0",
            c.shifting.a, c.shifting.d0
        ));
    }
    if !(c.particles.smoothing_ratio >= 1.0 && c.particles.smoothing_ratio <= 2.0) {
        p.push(format!(
            "particles.smoothing_ratio = {}: outside the range 1–2 this kernel is meant for",
            c.particles.smoothing_ratio
        ));
    }
    for (name, m) in &c.materials {
        if let Err(problems) = super::materials::material(name, m) {
            p.extend(problems);
        }
    }
    for (k, w) in c.wall.iter().enumerate() {
        let Some(motion) = &w.motion else { continue };
        if w.velocity != [0.0, 0.0] {
            p.push(format!(
                "wall.{k}: both velocity and motion are given; use one"
            ));
        }
        let direction = match motion {
            MotionSpec::DoubleSine { direction, .. } | MotionSpec::Table { direction, .. } => {
                direction
            }
        };
        let length = direction[0].hypot(direction[1]);
        if !length.is_finite() || length == 0.0 {
            p.push(format!(
                "wall.{k}.motion.direction = {direction:?}: must be a non-zero vector"
            ));
        }
        match motion {
            MotionSpec::DoubleSine {
                peak,
                period,
                start,
                ..
            } => {
                if !(period.is_finite() && *period > 0.0) {
                    p.push(format!(
                        "wall.{k}.motion.period = {period}: must be a positive time (s)"
                    ));
                }
                if !peak.is_finite() || !start.is_finite() {
                    p.push(format!(
                        "wall.{k}.motion: peak = {peak}, start = {start}: must be finite"
                    ));
                }
            }
            MotionSpec::Table {
                times,
                speeds,
                file,
                ..
            } => {
                if file.is_some() && times.is_empty() {
                    // Read by `case::load`, which checks again.
                } else if times.len() != speeds.len() || times.len() < 2 {
                    p.push(format!(
                        "wall.{k}.motion: {} times and {} speeds: a table needs at least 2 rows of each",
                        times.len(),
                        speeds.len()
                    ));
                } else {
                    if times.windows(2).any(|t| t[1] <= t[0]) {
                        p.push(format!("wall.{k}.motion.times: must increase strictly"));
                    }
                    if times.iter().chain(speeds).any(|v| !v.is_finite()) {
                        p.push(format!("wall.{k}.motion: times and speeds must be finite"));
                    }
                }
            }
        }
    }
    if let Some(name) = &c.shifting.interface_phase
        && !c.materials.contains_key(name)
    {
        p.push(format!(
            "shifting.interface_phase = '{name}': no such material (known: {})",
            names(c)
        ));
    }
    if c.materials.is_empty() {
        p.push("materials: at least one material is needed".into());
    }
    if c.fluid.is_empty() {
        p.push("fluid: at least one fluid block is needed".into());
    }
    for (k, f) in c.fluid.iter().enumerate() {
        if !c.materials.contains_key(&f.material) {
            p.push(format!(
                "fluid.{k}.material = '{}': no such material (known: {})",
                f.material,
                names(c)
            ));
        }
        let shape = match f.shape() {
            Ok(shape) => shape,
            Err(e) => {
                p.push(format!("fluid.{k}: {e}"));
                continue;
            }
        };
        match &shape {
            Shape::Rectangle { min, max } => {
                if !(min[0] < max[0] && min[1] < max[1]) {
                    p.push(format!(
                        "fluid.{k}: rectangle min {min:?} is not below max {max:?}"
                    ));
                }
            }
            Shape::Polygon { vertices } => {
                if vertices.len() < 3 {
                    p.push(format!(
                        "fluid.{k}.vertices: a polygon needs at least 3 vertices, got {}",
                        vertices.len()
                    ));
                }
            }
            Shape::CircularSegment {
                start,
                end,
                thickness,
            } => {
                let chord = ((end[0] - start[0]).powi(2) + (end[1] - start[1]).powi(2)).sqrt();
                if !(*thickness > 0.0 && *thickness <= chord / 2.0) {
                    p.push(format!(
                        "fluid.{k}.thickness = {thickness}: must be in (0, chord/2 = {})",
                        chord / 2.0
                    ));
                }
            }
        }
        if let Some(VelocityField::TaylorGreen { wavelength, .. }) = &f.velocity
            && (wavelength.is_nan() || *wavelength <= 0.0)
        {
            p.push(format!(
                "fluid.{k}.velocity.wavelength = {wavelength}: must be positive"
            ));
        }
    }
    for (k, w) in c.wall.iter().enumerate() {
        if w.layers == 0 {
            p.push(format!(
                "wall.{k}.layers = 0: a wall needs at least one layer (4 fill the kernel support)"
            ));
        }
        if w.layers > 64 {
            p.push(format!(
                "wall.{k}.layers = {}: more than 64 layers cannot be meant (4 fill the kernel support)",
                w.layers
            ));
        }
        if w.points.len() < 2 {
            p.push(format!(
                "wall.{k}.points: a wall needs at least 2 points, got {}",
                w.points.len()
            ));
        }
        for s in w.points.windows(2) {
            if s[0] == s[1] {
                p.push(format!(
                    "wall.{k}.points: repeated point {:?} makes a zero-length segment",
                    s[0]
                ));
            }
        }
    }
    let mut seen = std::collections::HashSet::new();
    for (k, probe) in c.probe.iter().enumerate() {
        if !seen.insert(probe.name().to_string()) {
            p.push(format!("probe.{k}.name = '{}': used twice", probe.name()));
        }
        if probe.name().is_empty() || probe.name().contains(['/', '\\']) {
            p.push(format!(
                "probe.{k}.name = '{}': must be a plain file name",
                probe.name()
            ));
        }
        if let Some(material) = probe.material()
            && !c.materials.contains_key(material)
        {
            p.push(format!(
                "probe.{k}.material = '{material}': no such material (known: {})",
                names(c)
            ));
        }
        match probe {
            ProbeSpec::LayerThickness { normal, .. }
                if !(normal[0].hypot(normal[1]) > 0.0 && normal.iter().all(|v| v.is_finite())) =>
            {
                p.push(format!(
                    "probe.{k}.normal = {normal:?}: must be a non-zero direction"
                ));
            }
            ProbeSpec::Highest { x_start, x_end, .. }
                if x_start.is_nan() || x_end.is_nan() || x_start > x_end =>
            {
                p.push(format!(
                    "probe.{k}.x_start = {x_start}: must not exceed x_end = {x_end}"
                ));
            }
            ProbeSpec::Runup { slope, .. }
                if !(slope.iter().flatten().all(|v| v.is_finite()) && slope[0] != slope[1]) =>
            {
                p.push(format!(
                    "probe.{k}.slope = {slope:?}: must be two different points, toe then top"
                ));
            }
            ProbeSpec::VelocityProfile { points, .. }
            | ProbeSpec::SurfaceProfile { points, .. }
                if *points < 2 =>
            {
                p.push(format!(
                    "probe.{k}.points = {points}: a profile needs at least 2 points"
                ));
            }
            _ => {}
        }
        if let Some(d) = &c.domain {
            let inside = |q: [f64; 2]| {
                q[0] >= d.min[0] && q[0] <= d.max[0] && q[1] >= d.min[1] && q[1] <= d.max[1]
            };
            let outside = match probe {
                ProbeSpec::Elevation { x, .. } => !(x >= &d.min[0] && x <= &d.max[0]),
                ProbeSpec::Pressure { point, .. } => !inside(*point),
                ProbeSpec::VelocityProfile { start, end, .. } => !inside(*start) || !inside(*end),
                ProbeSpec::SurfaceProfile { x_start, x_end, .. } => {
                    let within = |x: f64| x >= d.min[0] && x <= d.max[0];
                    !within(*x_start) || !within(*x_end)
                }
                ProbeSpec::LayerThickness { point, .. } => !inside(*point),
                ProbeSpec::Runup { slope, .. } => !inside(slope[0]) || !inside(slope[1]),
                ProbeSpec::Front { .. }
                | ProbeSpec::Highest { .. }
                | ProbeSpec::Motion { .. }
                | ProbeSpec::Energy { .. } => false,
            };
            if outside {
                p.push(format!(
                    "probe.{k} ('{}'): lies outside the domain {:?}–{:?}",
                    probe.name(),
                    d.min,
                    d.max
                ));
            }
        }
    }
    if let Some(d) = &c.domain {
        if !(d.min[0] < d.max[0] && d.min[1] < d.max[1]) {
            p.push(format!(
                "domain: min {:?} is not below max {:?}",
                d.min, d.max
            ));
        }
        for f in &c.fluid {
            let Ok(shape) = f.shape() else { continue };
            let (lo, hi) = geometry::bounds(&shape);
            if lo[0] < d.min[0] || lo[1] < d.min[1] || hi[0] > d.max[0] || hi[1] > d.max[1] {
                p.push(format!(
                    "fluid block of '{}' reaches outside the domain",
                    f.material
                ));
            }
        }
    }
    p
}

fn names(c: &Case) -> String {
    c.materials.keys().cloned().collect::<Vec<_>>().join(", ")
}
