//! Probes: measurements taken from the particles while a case runs, each written to its own
//! CSV file (`probes/NAME.csv`, first column `time_s`). With `output.froude_scale` = λ ≠ 1 the
//! case runs at model scale and every probe value is written at prototype scale by Froude
//! similarity: lengths × λ, times and speeds × √λ, pressures × λ.

pub mod measure;

pub use measure::{front, pressure_at, surface_elevation, velocity_at};

use crate::case::schema::ProbeSpec;
use crate::output::CsvWriter;
use crate::state::State;
use crate::vector::Vector;
use measure::{Body, body_motion, highest_connected, layer_thickness, phase_energy};
use std::io;
use std::path::Path;

/// The physical dimension of a probe column, which sets its Froude scale factor.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Dim {
    Time,
    Length,
    Speed,
    Pressure,
    /// Energy per unit width (2D): mass per width λ², speed² and height λ.
    Energy,
}

impl Dim {
    fn factor(self, lambda: f64) -> f64 {
        match self {
            Dim::Time | Dim::Speed => lambda.sqrt(),
            Dim::Length | Dim::Pressure => lambda,
            Dim::Energy => lambda.powi(3),
        }
    }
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
    Highest {
        phase: u16,
        x_start: f64,
        x_end: f64,
        body: bool,
    },
    Runup {
        phase: u16,
        toe: Vector<2>,
        top: Vector<2>,
    },
    LayerThickness {
        phase: u16,
        point: Vector<2>,
        normal: Vector<2>,
    },
    Motion {
        phase: u16,
    },
    Energy {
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
    /// Scale factor of each column.
    scale: Vec<f64>,
}

impl Running {
    fn row(&mut self, values: &[f64]) -> io::Result<()> {
        let scaled: Vec<f64> = values.iter().zip(&self.scale).map(|(v, f)| v * f).collect();
        self.csv.row(&scaled)
    }
}

/// All probes of a run with their open CSV files.
pub struct Probes {
    running: Vec<Running>,
}

/// Where a probe stands, for a checkpoint: rows written, and for a profile the next of its
/// times to write.
#[derive(Clone, Copy, Debug, Default, serde::Serialize, serde::Deserialize)]
pub struct ProbeProgress {
    pub rows: u64,
    pub next: usize,
}

use Dim::{Energy as E, Length as L, Pressure as P, Speed as U, Time as T};

impl Probes {
    /// Opens one CSV per probe; `froude_scale` is the model-to-prototype length ratio λ. With
    /// `resume` (one entry per probe, from a checkpoint) the files are reopened where they were.
    pub fn create(
        specs: &[ProbeSpec],
        s: &State<2>,
        dir: &Path,
        froude_scale: f64,
        resume: Option<&[ProbeProgress]>,
    ) -> io::Result<Self> {
        if resume.is_some_and(|r| r.len() != specs.len()) {
            return Err(io::Error::new(
                io::ErrorKind::InvalidData,
                "the checkpoint has another number of probes than the case",
            ));
        }
        std::fs::create_dir_all(dir)?;
        let phase_of = |material: &str| s.phase_of(material).unwrap_or(0);
        let mut running = Vec::new();
        for (n, spec) in specs.iter().enumerate() {
            let path = dir.join(format!("{}.csv", spec.name()));
            let at = resume.map(|r| r[n]);
            let next = at.map_or(0, |a| a.next);
            let (probe, columns): (Probe, &[(&str, Dim)]) = match spec {
                ProbeSpec::Elevation { x, .. } => (
                    Probe::Elevation { x: *x },
                    &[("time_s", T), ("elevation_m", L)],
                ),
                ProbeSpec::Pressure { point, .. } => (
                    Probe::Pressure {
                        point: Vector(*point),
                    },
                    &[("time_s", T), ("pressure_pa", P)],
                ),
                ProbeSpec::Front { material, .. } => (
                    Probe::Front {
                        phase: phase_of(material),
                    },
                    &[("time_s", T), ("front_x_m", L)],
                ),
                ProbeSpec::Highest {
                    material,
                    x_start,
                    x_end,
                    body,
                    ..
                } => (
                    Probe::Highest {
                        phase: phase_of(material),
                        x_start: *x_start,
                        x_end: *x_end,
                        body: *body,
                    },
                    &[("time_s", T), ("elevation_m", L), ("x_m", L)],
                ),
                ProbeSpec::Runup {
                    material, slope, ..
                } => (
                    Probe::Runup {
                        phase: phase_of(material),
                        toe: Vector(slope[0]),
                        top: Vector(slope[1]),
                    },
                    &[("time_s", T), ("elevation_m", L), ("x_m", L)],
                ),
                ProbeSpec::LayerThickness {
                    material,
                    point,
                    normal,
                    ..
                } => (
                    Probe::LayerThickness {
                        phase: phase_of(material),
                        point: Vector(*point),
                        normal: Vector(*normal).normalized_or_zero(),
                    },
                    &[("time_s", T), ("normal_m", L), ("vertical_m", L)],
                ),
                ProbeSpec::Motion { material, .. } => (
                    Probe::Motion {
                        phase: phase_of(material),
                    },
                    &[
                        ("time_s", T),
                        ("front_x_m", L),
                        ("front_speed_m_s", U),
                        ("centroid_x_m", L),
                        ("centroid_speed_m_s", U),
                    ],
                ),
                ProbeSpec::Energy { material, .. } => (
                    Probe::Energy {
                        phase: phase_of(material),
                    },
                    &[("time_s", T), ("kinetic_j", E), ("potential_j", E)],
                ),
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
                        next,
                    },
                    &[
                        ("time_s", T),
                        ("distance_m", L),
                        ("x_m", L),
                        ("y_m", L),
                        ("u_x_m_s", U),
                        ("u_y_m_s", U),
                    ],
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
                        next,
                    },
                    &[("time_s", T), ("x_m", L), ("elevation_m", L)],
                ),
            };
            let header: Vec<&str> = columns.iter().map(|c| c.0).collect();
            let csv = match at {
                Some(a) => CsvWriter::resume(&path, &header, a.rows)?,
                None => CsvWriter::create(&path, &header)?,
            };
            running.push(Running {
                probe,
                csv,
                scale: columns.iter().map(|c| c.1.factor(froude_scale)).collect(),
            });
        }
        Ok(Self { running })
    }

    pub fn progress(&self) -> Vec<ProbeProgress> {
        self.running
            .iter()
            .map(|r| ProbeProgress {
                rows: r.csv.rows(),
                next: match &r.probe {
                    Probe::Profile { next, .. } | Probe::SurfaceProfile { next, .. } => *next,
                    _ => 0,
                },
            })
            .collect()
    }

    /// Samples the time-series probes.
    pub fn sample(&mut self, s: &State<2>) -> io::Result<()> {
        const NONE: f64 = f64::NAN;
        // Each material's main body, found the first time a probe of this sample asks for it.
        let mut bodies: Vec<(u16, Body)> = Vec::new();
        fn body_of<'a>(bodies: &'a mut Vec<(u16, Body)>, s: &State<2>, phase: u16) -> &'a Body {
            let k = match bodies.iter().position(|b| b.0 == phase) {
                Some(k) => k,
                None => {
                    bodies.push((phase, Body::of(s, phase)));
                    bodies.len() - 1
                }
            };
            &bodies[k].1
        }
        for r in &mut self.running {
            let row: Vec<f64> = match &r.probe {
                Probe::Elevation { x } => vec![surface_elevation(s, *x).unwrap_or(NONE)],
                Probe::Pressure { point } => vec![pressure_at(s, *point).unwrap_or(NONE)],
                Probe::Front { phase } => vec![front(s, *phase).unwrap_or(NONE)],
                Probe::Highest {
                    phase,
                    x_start,
                    x_end,
                    body,
                } => {
                    let highest = if *body {
                        body_of(&mut bodies, s, *phase).highest(*x_start, *x_end)
                    } else {
                        highest_connected(s, *phase, *x_start, *x_end)
                    };
                    let (z, x) = highest.unwrap_or((NONE, NONE));
                    vec![z, x]
                }
                Probe::Runup { phase, toe, top } => {
                    let body = body_of(&mut bodies, s, *phase);
                    let (z, x) = body.runup(*toe, *top).unwrap_or((NONE, NONE));
                    vec![z, x]
                }
                Probe::LayerThickness {
                    phase,
                    point,
                    normal,
                } => {
                    let (n, v) = layer_thickness(s, *phase, *point, *normal);
                    vec![n, v]
                }
                Probe::Motion { phase } => match body_motion(s, *phase) {
                    Some(m) => vec![m.front_x, m.front_speed, m.centroid_x, m.centroid_speed],
                    None => vec![NONE; 4],
                },
                Probe::Energy { phase } => {
                    let (kinetic, potential) = phase_energy(s, *phase);
                    vec![kinetic, potential]
                }
                Probe::Profile { .. } | Probe::SurfaceProfile { .. } => continue,
            };
            let mut values = vec![s.time];
            values.extend(row);
            r.row(&values)?;
        }
        Ok(())
    }

    /// Writes each profile whose next requested time has been reached.
    pub fn sample_profiles(&mut self, s: &State<2>) -> io::Result<()> {
        for r in &mut self.running {
            let mut rows = Vec::new();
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
                            rows.push(vec![s.time, f * length, q[0], q[1], u[0], u[1]]);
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
                            rows.push(vec![s.time, x, z]);
                        }
                    }
                }
                _ => {}
            }
            for row in rows {
                r.row(&row)?;
            }
        }
        Ok(())
    }
}
