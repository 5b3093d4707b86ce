//! Checkpoints: everything a run needs to continue exactly where it stopped, in one binary file
//! (`OUT/checkpoint.bin`), written atomically.
//!
//! Layout, little-endian: the magic `ISPHCKPT`, the format version (u32), the payload length
//! (u64), the CRC-32 of the payload (u32), then the payload: the fingerprint of the case (u64),
//! the dimension (u32), time, step, wall clock, escaped count, every particle array, and the run
//! loop's bookkeeping as JSON. The case itself is not stored: a restart reads the same case file
//! (only `time.end` may differ, so a finished run can be extended), and the fingerprint refuses
//! any other. Particle arrays are stored bit for bit, so a restarted run repeats the
//! uninterrupted one exactly.

use crate::case::Case;
use crate::particles::{Kind, Particles};
use crate::vector::Vector;
use std::path::Path;

const MAGIC: &[u8; 8] = b"ISPHCKPT";
/// Bump when the payload layout changes; older files are then refused with a message.
pub const VERSION: u32 = 3;
/// Magic, version, payload length, CRC.
const HEADER: usize = 8 + 4 + 8 + 4;

#[derive(Debug, thiserror::Error)]
pub enum CheckpointError {
    #[error("cannot read checkpoint {path}: {cause}")]
    Io { path: String, cause: std::io::Error },
    #[error("{0} is not an isph checkpoint (no ISPHCKPT header)")]
    NotACheckpoint(String),
    #[error("{path} is a checkpoint of format version {found}; this isph reads version {VERSION}")]
    Version { path: String, found: u32 },
    #[error("{0} is damaged: its length or checksum does not match (truncated or corrupted file)")]
    Corrupted(String),
    #[error(
        "{path} was written by a run of another case (or of this case with other settings): only time.end may differ on a restart"
    )]
    OtherCase { path: String },
    #[error("{path}: {what}")]
    Malformed { path: String, what: String },
}

/// A run's complete state at the end of a step.
#[derive(Clone, Debug)]
pub struct Checkpoint<const D: usize> {
    pub fingerprint: u64,
    pub time: f64,
    pub step: u64,
    pub wall_clock: f64,
    pub escaped: usize,
    pub particles: Particles<D>,
    /// The run loop's own bookkeeping (frame and probe counters, summary totals), as JSON.
    pub progress: String,
}

/// FNV-1a over the case as JSON with `time.end` cleared: equal for the same case and settings.
pub fn fingerprint(case: &Case) -> u64 {
    let mut c = case.clone();
    c.time.end = 0.0;
    let text = serde_json::to_string(&c).expect("a case serialises");
    text.bytes().fold(0xcbf2_9ce4_8422_2325, |h, b| {
        (h ^ u64::from(b)).wrapping_mul(0x0100_0000_01b3)
    })
}

struct Writer(Vec<u8>);

impl Writer {
    fn u64(&mut self, v: u64) {
        self.0.extend_from_slice(&v.to_le_bytes());
    }
    fn f64(&mut self, v: f64) {
        self.0.extend_from_slice(&v.to_le_bytes());
    }
    fn f64s(&mut self, v: &[f64]) {
        self.u64(v.len() as u64);
        v.iter().for_each(|&x| self.f64(x));
    }
    fn vectors<const D: usize>(&mut self, v: &[Vector<D>]) {
        self.u64(v.len() as u64);
        v.iter().flat_map(|x| x.0).for_each(|x| self.f64(x));
    }
    fn ints(&mut self, v: impl ExactSizeIterator<Item = u64>) {
        self.u64(v.len() as u64);
        v.for_each(|x| self.u64(x));
    }
    fn bytes(&mut self, v: &[u8]) {
        self.u64(v.len() as u64);
        self.0.extend_from_slice(v);
    }
}

struct Reader<'a> {
    data: &'a [u8],
    at: usize,
}

impl Reader<'_> {
    fn take(&mut self, n: usize) -> Result<&[u8], String> {
        let end = self
            .at
            .checked_add(n)
            .filter(|&e| e <= self.data.len())
            .ok_or("payload ends early")?;
        let s = &self.data[self.at..end];
        self.at = end;
        Ok(s)
    }
    fn u64(&mut self) -> Result<u64, String> {
        Ok(u64::from_le_bytes(self.take(8)?.try_into().unwrap()))
    }
    fn f64(&mut self) -> Result<f64, String> {
        Ok(f64::from_bits(self.u64()?))
    }
    fn len(&mut self, each: usize) -> Result<usize, String> {
        let n = self.u64()? as usize;
        // A length that cannot fit in what is left is damage, not a reason to allocate.
        if n.saturating_mul(each) > self.data.len() - self.at {
            return Err(format!("array length {n} exceeds the file"));
        }
        Ok(n)
    }
    fn f64s(&mut self) -> Result<Vec<f64>, String> {
        let n = self.len(8)?;
        (0..n).map(|_| self.f64()).collect()
    }
    fn vectors<const D: usize>(&mut self) -> Result<Vec<Vector<D>>, String> {
        let n = self.len(8 * D)?;
        (0..n)
            .map(|_| {
                let mut v = Vector::zero();
                for k in 0..D {
                    v[k] = self.f64()?;
                }
                Ok(v)
            })
            .collect()
    }
    fn ints<T: TryFrom<u64>>(&mut self) -> Result<Vec<T>, String> {
        let n = self.len(8)?;
        (0..n)
            .map(|_| T::try_from(self.u64()?).map_err(|_| "integer out of range".to_string()))
            .collect()
    }
    fn bytes(&mut self) -> Result<Vec<u8>, String> {
        let n = self.len(1)?;
        Ok(self.take(n)?.to_vec())
    }
}

fn kind_of(v: u64) -> Result<Kind, String> {
    match v {
        0 => Ok(Kind::Fluid),
        1 => Ok(Kind::Wall),
        2 => Ok(Kind::Dummy),
        _ => Err(format!("particle kind {v} is not 0, 1 or 2")),
    }
}

impl<const D: usize> Checkpoint<D> {
    pub fn encode(&self) -> Vec<u8> {
        let mut w = Writer(Vec::new());
        w.u64(self.fingerprint);
        w.u64(D as u64);
        w.f64(self.time);
        w.u64(self.step);
        w.f64(self.wall_clock);
        w.u64(self.escaped as u64);
        // Destructured so that a new particle field cannot be forgotten here.
        let Particles {
            id,
            kind,
            phase,
            position,
            velocity,
            pressure,
            density,
            volume,
            free_surface,
            div_position,
            smoothed_density,
            density_gradient,
            // Set again by every step before it is read.
            one_fluid: _,
            interface_distance,
            side_density,
            strain_rate,
            vorticity,
            viscosity,
            saturation_time,
            turbulent_energy,
            dissipation,
            eddy_viscosity,
            wall_y_plus,
            wall_body,
            wall_owner,
            wall_normal,
            wall_point,
        } = &self.particles;
        w.ints(id.iter().map(|&v| u64::from(v)));
        w.ints(kind.iter().map(|&k| k as u8 as u64));
        w.ints(phase.iter().map(|&v| u64::from(v)));
        w.vectors(position);
        w.vectors(velocity);
        w.f64s(pressure);
        w.f64s(density);
        w.f64s(volume);
        w.ints(free_surface.iter().map(|&b| u64::from(b)));
        w.f64s(div_position);
        w.f64s(smoothed_density);
        w.vectors(density_gradient);
        w.f64s(interface_distance);
        w.f64s(side_density);
        w.f64s(strain_rate);
        w.f64s(vorticity);
        w.f64s(viscosity);
        w.f64s(saturation_time);
        w.f64s(turbulent_energy);
        w.f64s(dissipation);
        w.f64s(eddy_viscosity);
        w.f64s(wall_y_plus);
        w.ints(wall_body.iter().map(|&v| u64::from(v)));
        w.ints(wall_owner.iter().map(|&v| u64::from(v)));
        w.vectors(wall_normal);
        w.vectors(wall_point);
        w.bytes(self.progress.as_bytes());
        let payload = w.0;
        let mut out = Vec::with_capacity(HEADER + payload.len());
        out.extend_from_slice(MAGIC);
        out.extend_from_slice(&VERSION.to_le_bytes());
        out.extend_from_slice(&(payload.len() as u64).to_le_bytes());
        out.extend_from_slice(&crc32fast::hash(&payload).to_le_bytes());
        out.extend_from_slice(&payload);
        out
    }

    /// Reads a checkpoint, refusing anything that is not a whole, undamaged file of this format.
    pub fn decode(data: &[u8], path: &str) -> Result<Self, CheckpointError> {
        if data.len() < 8 || &data[..8] != MAGIC {
            return Err(CheckpointError::NotACheckpoint(path.into()));
        }
        if data.len() < HEADER {
            return Err(CheckpointError::Corrupted(path.into()));
        }
        let version = u32::from_le_bytes(data[8..12].try_into().unwrap());
        if version != VERSION {
            return Err(CheckpointError::Version {
                path: path.into(),
                found: version,
            });
        }
        let length = u64::from_le_bytes(data[12..20].try_into().unwrap());
        let crc = u32::from_le_bytes(data[20..24].try_into().unwrap());
        let payload = &data[HEADER..];
        if payload.len() as u64 != length || crc32fast::hash(payload) != crc {
            return Err(CheckpointError::Corrupted(path.into()));
        }
        Self::decode_payload(payload).map_err(|what| CheckpointError::Malformed {
            path: path.into(),
            what,
        })
    }

    fn decode_payload(data: &[u8]) -> Result<Self, String> {
        let mut r = Reader { data, at: 0 };
        let fingerprint = r.u64()?;
        let dimension = r.u64()?;
        if dimension != D as u64 {
            return Err(format!("a {dimension}D checkpoint, not {D}D"));
        }
        let (time, step, wall_clock, escaped) = (r.f64()?, r.u64()?, r.f64()?, r.u64()? as usize);
        let particles = Particles {
            id: r.ints()?,
            kind: r
                .ints::<u64>()?
                .into_iter()
                .map(kind_of)
                .collect::<Result<_, _>>()?,
            phase: r.ints()?,
            position: r.vectors()?,
            velocity: r.vectors()?,
            pressure: r.f64s()?,
            density: r.f64s()?,
            volume: r.f64s()?,
            free_surface: r.ints::<u64>()?.into_iter().map(|b| b != 0).collect(),
            div_position: r.f64s()?,
            smoothed_density: r.f64s()?,
            density_gradient: r.vectors()?,
            one_fluid: false,
            interface_distance: r.f64s()?,
            side_density: r.f64s()?,
            strain_rate: r.f64s()?,
            vorticity: r.f64s()?,
            viscosity: r.f64s()?,
            saturation_time: r.f64s()?,
            turbulent_energy: r.f64s()?,
            dissipation: r.f64s()?,
            eddy_viscosity: r.f64s()?,
            wall_y_plus: r.f64s()?,
            wall_body: r.ints()?,
            wall_owner: r.ints()?,
            wall_normal: r.vectors()?,
            wall_point: r.vectors()?,
        };
        let progress = String::from_utf8(r.bytes()?).map_err(|_| "progress is not UTF-8")?;
        let n = particles.len();
        let lengths = [
            particles.id.len(),
            particles.kind.len(),
            particles.phase.len(),
            particles.velocity.len(),
            particles.pressure.len(),
            particles.density.len(),
            particles.volume.len(),
            particles.free_surface.len(),
            particles.div_position.len(),
            particles.smoothed_density.len(),
            particles.density_gradient.len(),
            particles.interface_distance.len(),
            particles.side_density.len(),
            particles.strain_rate.len(),
            particles.vorticity.len(),
            particles.viscosity.len(),
            particles.saturation_time.len(),
            particles.turbulent_energy.len(),
            particles.dissipation.len(),
            particles.eddy_viscosity.len(),
            particles.wall_y_plus.len(),
            particles.wall_body.len(),
            particles.wall_owner.len(),
            particles.wall_normal.len(),
            particles.wall_point.len(),
        ];
        if lengths.iter().any(|&l| l != n) {
            return Err("particle arrays of different lengths".into());
        }
        if particles.wall_owner.iter().any(|&o| o as usize >= n) {
            return Err("a wall owner index beyond the particles".into());
        }
        if r.at != data.len() {
            return Err("bytes left after the payload".into());
        }
        Ok(Self {
            fingerprint,
            time,
            step,
            wall_clock,
            escaped,
            particles,
            progress,
        })
    }

    /// Reads `path` and checks that it belongs to `case`.
    pub fn load(path: &Path, case: &Case) -> Result<Self, CheckpointError> {
        let name = path.display().to_string();
        let data = std::fs::read(path).map_err(|cause| CheckpointError::Io {
            path: name.clone(),
            cause,
        })?;
        let c = Self::decode(&data, &name)?;
        if c.fingerprint != fingerprint(case) {
            return Err(CheckpointError::OtherCase { path: name });
        }
        Ok(c)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::particles::NewParticle;

    #[test]
    fn the_run_loop_bookkeeping_json_keeps_every_time_bit_for_bit() {
        // serde_json's default float parser may miss by an ulp (this value came back as
        // ...576e-1 and shifted a restarted run's frame time); `float_roundtrip` parses exactly.
        for x in [
            0.10063320858569577_f64,
            1.0 / 3.0,
            2.513552949040492e-1,
            5e-324,
        ] {
            let back: f64 = serde_json::from_str(&serde_json::to_string(&x).unwrap()).unwrap();
            assert_eq!(back.to_bits(), x.to_bits(), "{x:e}");
        }
    }

    fn sample() -> Checkpoint<2> {
        let mut p = Particles::<2>::default();
        for i in 0..5 {
            p.push(NewParticle {
                kind: [Kind::Fluid, Kind::Wall, Kind::Dummy][i % 3],
                phase: i as u16,
                position: Vector([i as f64 * 0.1, -0.3]),
                velocity: Vector([1.0 / 3.0, f64::MIN_POSITIVE]),
                density: 1000.0 + i as f64,
                volume: 1e-4,
                viscosity: 1e-3,
                wall_body: 1,
                wall_normal: Vector([0.0, 1.0]),
                wall_point: Vector([0.5, 0.0]),
            });
        }
        p.saturation_time[2] = f64::INFINITY;
        p.turbulent_energy[3] = 0.125;
        Checkpoint {
            fingerprint: 42,
            time: 0.1 + 0.2,
            step: 7,
            wall_clock: 0.3,
            escaped: 2,
            particles: p,
            progress: "{\"frames\": 3}".into(),
        }
    }

    #[test]
    fn round_trip_is_bit_exact() {
        let c = sample();
        let bytes = c.encode();
        let back = Checkpoint::<2>::decode(&bytes, "mem").unwrap();
        assert_eq!(back.encode(), bytes);
        assert_eq!(back.time.to_bits(), c.time.to_bits());
        assert_eq!(back.particles.kind, c.particles.kind);
        assert_eq!(back.progress, c.progress);
    }

    #[test]
    fn damage_is_refused_never_a_panic() {
        let bytes = sample().encode();
        // Every truncation and a flipped bit in every byte.
        for n in 0..bytes.len() {
            assert!(
                Checkpoint::<2>::decode(&bytes[..n], "t").is_err(),
                "cut at {n}"
            );
        }
        for i in 0..bytes.len() {
            let mut b = bytes.clone();
            b[i] ^= 0x10;
            assert!(Checkpoint::<2>::decode(&b, "t").is_err(), "flip at {i}");
        }
        let err = Checkpoint::<2>::decode(b"hello world, not a checkpoint", "x").unwrap_err();
        assert!(err.to_string().contains("not an isph checkpoint"));
        let mut other = bytes.clone();
        other[8] = 9;
        let err = Checkpoint::<2>::decode(&other, "v").unwrap_err();
        assert!(err.to_string().contains("version 9"), "{err}");
        assert!(Checkpoint::<3>::decode(&bytes, "d").is_err());
    }
}
