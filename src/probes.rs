//! Probes: measurements taken from the particles while a case runs, each written to its own
//! CSV file (`probes/NAME.csv`, first column `time_s`).

use crate::case::schema::ProbeSpec;
use crate::output::CsvWriter;
use crate::particles::Kind;
use crate::state::State;
use crate::vector::Vector;
use std::io;
use std::path::Path;

/// Free-surface elevation at x: the top of the highest fluid particle within dx/2 of the
/// vertical line (its centre plus dx/2), or `None` where there is no fluid.
pub fn surface_elevation(s: &State<2>, x: f64) -> Option<f64> {
    let p = &s.particles;
    let dx = s.settings.dx;
    (0..p.len())
        .filter(|&i| {
            p.kind[i] == Kind::Fluid
                && s.domain
                    .displacement(&p.position[i], &Vector([x, p.position[i][1]]))[0]
                    .abs()
                    <= 0.5 * dx
        })
        .map(|i| p.position[i][1] + 0.5 * dx)
        .reduce(f64::max)
}

/// Shepard interpolation Σ V_j f_j W / Σ V_j W over the particles `include` accepts.
fn shepard<T: Copy + std::ops::Mul<f64, Output = T> + std::ops::Add<Output = T>>(
    s: &State<2>,
    point: Vector<2>,
    zero: T,
    include: impl Fn(Kind) -> bool,
    value: impl Fn(usize) -> T,
) -> Option<T> {
    let p = &s.particles;
    let support = s.kernel.support();
    let (mut acc, mut wsum) = (zero, 0.0);
    for i in 0..p.len() {
        if !include(p.kind[i]) {
            continue;
        }
        let r = s.domain.displacement(&point, &p.position[i]).norm();
        if r < support {
            let w = p.volume[i] * s.kernel.w(r);
            acc = acc + value(i) * w;
            wsum += w;
        }
    }
    (wsum > 0.0).then(|| acc * (1.0 / wsum))
}

/// Pressure at a point, interpolated from fluid, wall and dummy particles.
pub fn pressure_at(s: &State<2>, point: Vector<2>) -> Option<f64> {
    shepard(s, point, 0.0, |_| true, |i| s.particles.pressure[i])
}

/// Velocity at a point, interpolated from fluid particles.
pub fn velocity_at(s: &State<2>, point: Vector<2>) -> Option<Vector<2>> {
    shepard(
        s,
        point,
        Vector::zero(),
        |k| k == Kind::Fluid,
        |i| s.particles.velocity[i],
    )
}

/// Largest x of the fluid particles of one material.
pub fn front(s: &State<2>, phase: u16) -> Option<f64> {
    let p = &s.particles;
    (0..p.len())
        .filter(|&i| p.kind[i] == Kind::Fluid && p.phase[i] == phase)
        .map(|i| p.position[i][0])
        .reduce(f64::max)
}

enum Probe {
    Elevation {
        x: f64,
    },
    Pressure {
        point: Vector<2>,
    },
    Front {
        phase: u16,
    },
    Profile {
        start: Vector<2>,
        end: Vector<2>,
        points: usize,
        times: Vec<f64>,
        next: usize,
    },
    SurfaceProfile {
        x_start: f64,
        x_end: f64,
        points: usize,
        times: Vec<f64>,
        next: usize,
    },
}

/// Whether the next of the sorted profile `times` has been reached (half a step early counts,
/// so t = 0 is taken at t = 0); advances `next` when it has.
fn due(times: &[f64], next: &mut usize, time: f64) -> bool {
    if *next < times.len() && time >= times[*next] - 1e-12 {
        *next += 1;
        true
    } else {
        false
    }
}

fn sorted(times: &[f64]) -> Vec<f64> {
    let mut t = times.to_vec();
    t.sort_by(f64::total_cmp);
    t
}

struct Running {
    probe: Probe,
    csv: CsvWriter,
}

/// All probes of a run with their open CSV files.
pub struct Probes {
    running: Vec<Running>,
}

impl Probes {
    pub fn create(specs: &[ProbeSpec], s: &State<2>, dir: &Path) -> io::Result<Self> {
        std::fs::create_dir_all(dir)?;
        let mut running = Vec::new();
        for spec in specs {
            let path = dir.join(format!("{}.csv", spec.name()));
            let (probe, header): (Probe, &[&str]) = match spec {
                ProbeSpec::Elevation { x, .. } => {
                    (Probe::Elevation { x: *x }, &["time_s", "elevation_m"])
                }
                ProbeSpec::Pressure { point, .. } => (
                    Probe::Pressure {
                        point: Vector(*point),
                    },
                    &["time_s", "pressure_pa"],
                ),
                ProbeSpec::Front { material, .. } => {
                    let phase = s
                        .materials
                        .iter()
                        .position(|m| &m.name == material)
                        .unwrap_or(0) as u16;
                    (Probe::Front { phase }, &["time_s", "front_x_m"])
                }
                ProbeSpec::VelocityProfile {
                    start,
                    end,
                    points,
                    times,
                    ..
                } => (
                    Probe::Profile {
                        start: Vector(*start),
                        end: Vector(*end),
                        points: *points,
                        times: sorted(times),
                        next: 0,
                    },
                    &["time_s", "distance_m", "x_m", "y_m", "u_x_m_s", "u_y_m_s"],
                ),
                ProbeSpec::SurfaceProfile {
                    x_start,
                    x_end,
                    points,
                    times,
                    ..
                } => (
                    Probe::SurfaceProfile {
                        x_start: *x_start,
                        x_end: *x_end,
                        points: *points,
                        times: sorted(times),
                        next: 0,
                    },
                    &["time_s", "x_m", "elevation_m"],
                ),
            };
            running.push(Running {
                probe,
                csv: CsvWriter::create(&path, header)?,
            });
        }
        Ok(Self { running })
    }

    /// Samples the time-series probes.
    pub fn sample(&mut self, s: &State<2>) -> io::Result<()> {
        for r in &mut self.running {
            let value = match &r.probe {
                Probe::Elevation { x } => surface_elevation(s, *x),
                Probe::Pressure { point } => pressure_at(s, *point),
                Probe::Front { phase } => front(s, *phase),
                Probe::Profile { .. } | Probe::SurfaceProfile { .. } => continue,
            };
            r.csv.row(&[s.time, value.unwrap_or(f64::NAN)])?;
        }
        Ok(())
    }

    /// Writes each profile whose next requested time has been reached.
    pub fn sample_profiles(&mut self, s: &State<2>) -> io::Result<()> {
        for r in &mut self.running {
            match &mut r.probe {
                Probe::Profile {
                    start,
                    end,
                    points,
                    times,
                    next,
                } => {
                    while due(times, next, s.time) {
                        let length = (*end - *start).norm();
                        for k in 0..*points {
                            let f = k as f64 / (*points - 1) as f64;
                            let q = *start + (*end - *start) * f;
                            let u = velocity_at(s, q).unwrap_or(Vector([f64::NAN; 2]));
                            r.csv.row(&[s.time, f * length, q[0], q[1], u[0], u[1]])?;
                        }
                    }
                }
                Probe::SurfaceProfile {
                    x_start,
                    x_end,
                    points,
                    times,
                    next,
                } => {
                    while due(times, next, s.time) {
                        for k in 0..*points {
                            let f = k as f64 / (*points - 1) as f64;
                            let x = *x_start + (*x_end - *x_start) * f;
                            let z = surface_elevation(s, x).unwrap_or(f64::NAN);
                            r.csv.row(&[s.time, x, z])?;
                        }
                    }
                }
                _ => {}
            }
        }
        Ok(())
    }
}
