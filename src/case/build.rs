//! Builds the initial state from a case: fluid lattices, wall and dummy layers, materials,
//! domain and settings.

use super::geometry::{self, Polyline};
use super::schema::{Case, MotionSpec, VelocityField, WallSpec};
use crate::kernel::Quintic;
use crate::neighbours::Domain;
use crate::particles::{Kind, NewParticle, Particles};
use crate::physics::wall_motion::WallMotion;
use crate::state::{Material, Settings, State, WallBody};
use crate::vector::Vector;
use std::collections::{HashMap, HashSet};

/// What building did beyond the state itself (for `isph check`).
#[derive(Clone, Debug, Default, serde::Serialize, serde::Deserialize)]
pub struct BuildReport {
    pub fluid: usize,
    pub wall: usize,
    pub dummy: usize,
    /// Lattice points dropped because they were within dx/2 of a wall or behind one.
    pub fluid_removed_near_walls: usize,
    /// Lattice points claimed by more than one fluid block (the first block keeps them).
    pub fluid_overlaps: usize,
}

fn velocity_at(field: &Option<VelocityField>, p: Vector<2>) -> Vector<2> {
    use std::f64::consts::PI;
    match field {
        None => Vector::zero(),
        Some(VelocityField::Uniform { value }) => Vector(*value),
        Some(VelocityField::TaylorGreen {
            amplitude,
            wavelength,
        }) => {
            let k = 2.0 * PI / wavelength;
            Vector([
                -amplitude * (k * p[0]).cos() * (k * p[1]).sin(),
                amplitude * (k * p[0]).sin() * (k * p[1]).cos(),
            ])
        }
    }
}

fn motion_of(spec: &WallSpec) -> WallMotion {
    let unit = |d: &[f64; 2]| {
        let n = d[0].hypot(d[1]);
        [d[0] / n, d[1] / n]
    };
    match &spec.motion {
        None => WallMotion::Constant {
            velocity: spec.velocity,
        },
        Some(MotionSpec::DoubleSine {
            direction,
            peak,
            period,
            start,
        }) => WallMotion::DoubleSine {
            direction: unit(direction),
            peak: *peak,
            period: *period,
            start: *start,
        },
        Some(MotionSpec::Table {
            direction,
            times,
            speeds,
            ..
        }) => WallMotion::Table {
            direction: unit(direction),
            times: times.clone(),
            speeds: speeds.clone(),
        },
    }
}

/// More particles than this is a mistyped spacing, not a run (about 20 GB of particle arrays).
pub const MAX_PARTICLES: f64 = 5e7;

/// Lattice points the fluid blocks' bounding boxes and the wall layers would hold at `dx`.
pub fn particle_estimate(case: &Case, dx: f64) -> Result<f64, String> {
    let mut n = 0.0;
    for block in &case.fluid {
        let (lo, hi) = geometry::bounds(&block.shape()?);
        n += ((hi[0] - lo[0]) / dx + 2.0) * ((hi[1] - lo[1]) / dx + 2.0);
    }
    for w in &case.wall {
        let length: f64 = w
            .points
            .windows(2)
            .map(|s| (s[1][0] - s[0][0]).hypot(s[1][1] - s[0][1]))
            .sum();
        n += (length / dx + 2.0) * w.layers as f64;
    }
    Ok(n)
}

pub fn build(case: &Case) -> Result<(State<2>, BuildReport), String> {
    let dx = case.particles.dx;
    let volume = dx * dx;
    let estimate = particle_estimate(case, dx)?;
    if estimate.is_nan() || estimate > MAX_PARTICLES {
        return Err(format!(
            "particles.dx = {dx} would make about {estimate:.1e} particles, more than {MAX_PARTICLES:.0e}: is the spacing mistyped?"
        ));
    }
    let material_index: HashMap<&str, u16> = case
        .materials
        .keys()
        .enumerate()
        .map(|(k, name)| (name.as_str(), k as u16))
        .collect();
    let materials: Vec<Material> = case
        .materials
        .iter()
        .map(|(name, m)| super::materials::material(name, m).map_err(|e| e.join("; ")))
        .collect::<Result<_, _>>()?;
    let mut report = BuildReport::default();
    let mut particles = Particles::<2>::default();

    // Walls first: fluid is then cleared from them.
    let polylines: Vec<Polyline> = case
        .wall
        .iter()
        .map(|w| Polyline::new(&w.points, w.fluid_side))
        .collect();
    let wall_material = material_index[case.fluid[0].material.as_str()];
    let wall_density = materials[wall_material as usize].density;
    let mut walls = Vec::new();
    for (body, (spec, line)) in case.wall.iter().zip(&polylines).enumerate() {
        let motion = motion_of(spec);
        let initial = motion.velocity(0.0);
        walls.push(WallBody {
            name: spec.name.clone(),
            condition: spec.condition,
            motion,
        });
        for (position, layer, foot, normal) in line.wall_points(dx, spec.layers) {
            particles.push(NewParticle {
                kind: if layer == 0 { Kind::Wall } else { Kind::Dummy },
                phase: wall_material,
                position,
                velocity: Vector(initial),
                density: wall_density,
                volume,
                viscosity: 0.0,
                wall_body: body as u16,
                wall_normal: normal,
                wall_point: foot,
            });
        }
    }
    assign_owners(&mut particles, dx);

    // Fluid lattices.
    let mut taken: HashSet<(i64, i64)> = HashSet::new();
    for block in &case.fluid {
        let phase = material_index[block.material.as_str()];
        let density = materials[phase as usize].density;
        let shape = block.shape()?;
        for (i, j, p) in geometry::fill(&shape, dx) {
            if !taken.insert((i, j)) {
                report.fluid_overlaps += 1;
                continue;
            }
            // Behind a wall counts only within its layers: a short wall (a lid, a piston) has
            // no "behind" far away from it.
            let blocked = case.wall.iter().zip(&polylines).any(|(spec, line)| {
                let near = line.nearest(p);
                near.distance < 0.5 * dx * (1.0 - 1e-6)
                    || (!near.fluid_side && near.distance < (spec.layers as f64 + 0.5) * dx)
            });
            if blocked {
                report.fluid_removed_near_walls += 1;
                continue;
            }
            particles.push(NewParticle {
                kind: Kind::Fluid,
                phase,
                position: p,
                velocity: velocity_at(&block.velocity, p),
                density,
                volume,
                viscosity: materials[phase as usize].law.viscosity(0.0),
                wall_body: 0,
                wall_normal: Vector::zero(),
                wall_point: Vector::zero(),
            });
        }
    }
    // Initial k and ε of turbulent particles.
    let turbulent = materials.iter().any(|m| m.turbulent);
    for i in 0..particles.len() {
        if particles.kind[i] == Kind::Fluid && materials[particles.phase[i] as usize].turbulent {
            particles.turbulent_energy[i] = case.turbulence.initial_k;
            particles.dissipation[i] = case.turbulence.initial_epsilon;
        }
    }
    report.fluid = particles.count(Kind::Fluid);
    report.wall = particles.count(Kind::Wall);
    report.dummy = particles.count(Kind::Dummy);
    if report.fluid == 0 {
        return Err(
            "the case has no fluid particles after clearing walls (is the fluid inside the walls?)"
                .into(),
        );
    }

    let h = case.particles.smoothing_ratio * dx;
    let kernel = Quintic::<2>::new(h);
    let domain = match &case.domain {
        Some(d) => Domain {
            min: Vector(d.min),
            max: Vector(d.max),
            periodic: d.periodic,
        },
        None => {
            let (lo, hi) = geometry::bounds_of(particles.position.iter().copied());
            let margin = (hi - lo) * 0.25 + Vector::splat(2.0 * kernel.support());
            Domain {
                min: lo - margin,
                max: hi + margin,
                periodic: [false; 2],
            }
        }
    };
    for (i, x) in particles.position.iter_mut().enumerate() {
        domain.wrap(x);
        if !domain.contains(x) {
            return Err(format!(
                "particle {i} ({:?}) at {:?} lies outside the domain {:?}–{:?}",
                particles.kind[i], x.0, domain.min.0, domain.max.0
            ));
        }
    }
    for (k, periodic) in domain.periodic.iter().enumerate() {
        let cells = domain.length()[k] / dx;
        if *periodic && (cells - cells.round()).abs() > 1e-6 {
            return Err(format!(
                "domain length along periodic axis {k} ({}) is not a whole number of dx ({dx})",
                domain.length()[k]
            ));
        }
    }

    let (s, t) = (&case.shifting, &case.time);
    let settings = Settings {
        dx,
        free_surface_threshold: case.free_surface.threshold,
        shifting_band: s.band,
        shifting_interface_phase: s
            .interface_phase
            .as_ref()
            .map(|name| material_index[name.as_str()]),
        surface_ramp: case.free_surface.ramp,
        shifting_a: s.a,
        shifting_speed: s.speed,
        shifting_floor_region: s.floor_region,
        shifting_d0_h2: s.d0,
        shifting_cap_dx: s.cap,
        shifting_limit_taylor: s.limit_taylor,
        shifting_velocity_correction: s.velocity_correction,
        shifting_tensile_r: s.tensile_r,
        shifting_tensile_n: s.tensile_n,
        shifting_enabled: s.enabled,
        eta2_h2: 0.01,
        ppe_tolerance: case.solver.tolerance,
        interface_density: case.solver.interface_density,
        interface_relaxation_time: case.solver.interface_relaxation_time,
        density_relaxation: case.solver.density_relaxation,
        gradient_reference: case.solver.gradient_reference,
        density_relaxation_time: case.solver.density_relaxation_time,
        divergence_relaxation_time: case.solver.divergence_relaxation_time,
        runaway_speed: case.solver.runaway_speed,
        kernel_correction: case.solver.kernel_correction,
        ppe_preconditioner: case.solver.preconditioner,
        multigrid_reuse: case.solver.multigrid_reuse,
        ppe_max_iterations: case.solver.max_iterations,
        cfl: t.cfl,
        droplet_cfl: t.droplet_cfl.unwrap_or(t.cfl),
        viscous_number: t.viscous_number,
        force_number: t.force_number,
        dt_max: t.dt_max,
        dt_min: t.dt_min,
        reorder_interval: case.particles.reorder_interval,
        viscous_operator: case.viscous.operator,
        viscosity_blend: case.viscous.blend,
        viscous_scheme: case.viscous.scheme,
        viscous_tolerance: case.viscous.tolerance,
        viscous_max_iterations: case.viscous.max_iterations,
        viscous_preconditioner: case.viscous.preconditioner,
        viscous_implicit_above: case.viscous.implicit_above,
        yield_surface: case.viscous.yield_surface,
        turbulence: turbulent.then_some(case.turbulence),
    };
    let state = State {
        particles,
        materials,
        walls,
        gravity: Vector(case.physics.gravity),
        domain,
        kernel,
        settings,
        time: 0.0,
        step: 0,
        wall_clock: 0.0,
        escaped: 0,
    };
    Ok((state, report))
}

/// Each dummy takes its pressure from the nearest wall-layer particle of its own body.
fn assign_owners(p: &mut Particles<2>, dx: f64) {
    let cell = |x: Vector<2>| ((x[0] / dx).floor() as i64, (x[1] / dx).floor() as i64);
    let mut grid: HashMap<(u16, i64, i64), Vec<usize>> = HashMap::new();
    for i in 0..p.len() {
        if p.kind[i] == Kind::Wall {
            let (a, b) = cell(p.position[i]);
            grid.entry((p.wall_body[i], a, b)).or_default().push(i);
        }
    }
    for d in 0..p.len() {
        if p.kind[d] != Kind::Dummy {
            continue;
        }
        let (a, b) = cell(p.position[d]);
        let mut best = (f64::INFINITY, d);
        let mut reach = 2;
        while best.1 == d && reach < 64 {
            for i in a - reach..=a + reach {
                for j in b - reach..=b + reach {
                    for &w in grid
                        .get(&(p.wall_body[d], i, j))
                        .map(|v| v.as_slice())
                        .unwrap_or(&[])
                    {
                        let dist = (p.position[w] - p.position[d]).norm();
                        if dist < best.0 {
                            best = (dist, w);
                        }
                    }
                }
            }
            reach *= 2;
        }
        p.wall_owner[d] = best.1 as u32;
    }
}
