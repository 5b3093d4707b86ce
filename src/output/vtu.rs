//! One frame as a VTK XML UnstructuredGrid (.vtu): inline base64 binary, `header_type="UInt64"`,
//! little endian, one VTK_VERTEX cell per particle so ParaView shows the points directly.

use std::io::{self, Write};
use std::path::Path;

use base64::engine::general_purpose::STANDARD;
use base64::write::EncoderWriter;

use crate::output::atomic::write_atomic_with;
use crate::particles::Particles;

/// VTK cell type of a single point.
const VTK_VERTEX: u8 = 1;

/// Per-point values of one field.
#[derive(Clone, Copy, Debug)]
pub enum FieldData<'a> {
    Scalar(&'a [f64]),
    Vector(&'a [[f64; 3]]),
    Int(&'a [i32]),
}

impl FieldData<'_> {
    pub fn len(&self) -> usize {
        match self {
            FieldData::Scalar(v) => v.len(),
            FieldData::Vector(v) => v.len(),
            FieldData::Int(v) => v.len(),
        }
    }

    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
}

/// A named point-data array.
#[derive(Clone, Copy, Debug)]
pub struct Field<'a> {
    pub name: &'a str,
    pub data: FieldData<'a>,
}

/// The whole .vtu file as bytes: what [`write_vtu`] streams to a file.
///
/// # Panics
/// If a field's length differs from the number of points ([`write_vtu`] returns an error
/// instead).
pub fn encode_vtu(points: &[[f64; 3]], fields: &[Field]) -> Vec<u8> {
    if let Err(e) = check_lengths(points, fields) {
        panic!("{e}");
    }
    let mut out = Vec::new();
    stream_vtu(&mut out, points, fields).expect("writing to memory does not fail");
    out
}

/// Writes a .vtu atomically, streamed (a frame is never held in memory whole); a field of the
/// wrong length is an `InvalidInput` error.
pub fn write_vtu(path: &Path, points: &[[f64; 3]], fields: &[Field]) -> io::Result<()> {
    check_lengths(points, fields)?;
    write_atomic_with(path, |out| stream_vtu(out, points, fields))
}

fn check_lengths(points: &[[f64; 3]], fields: &[Field]) -> io::Result<()> {
    match fields.iter().find(|f| f.data.len() != points.len()) {
        Some(f) => Err(io::Error::new(
            io::ErrorKind::InvalidInput,
            format!(
                "field `{}` has {} values for {} points",
                f.name,
                f.data.len(),
                points.len()
            ),
        )),
        None => Ok(()),
    }
}

fn stream_vtu(out: &mut dyn Write, points: &[[f64; 3]], fields: &[Field]) -> io::Result<()> {
    let n = points.len();
    out.write_all(b"<?xml version=\"1.0\"?>\n")?;
    out.write_all(
        b"<VTKFile type=\"UnstructuredGrid\" version=\"1.0\" byte_order=\"LittleEndian\" \
          header_type=\"UInt64\">\n",
    )?;
    out.write_all(b"  <UnstructuredGrid>\n")?;
    writeln!(
        out,
        "    <Piece NumberOfPoints=\"{n}\" NumberOfCells=\"{n}\">"
    )?;

    out.write_all(b"      <PointData>\n")?;
    for f in fields {
        let name = Some(f.name);
        match f.data {
            FieldData::Scalar(v) => {
                data_array(out, "Float64", name, 1, v.iter().copied(), f64::to_le_bytes)?
            }
            FieldData::Vector(v) => data_array(
                out,
                "Float64",
                name,
                3,
                v.iter().flatten().copied(),
                f64::to_le_bytes,
            )?,
            FieldData::Int(v) => {
                data_array(out, "Int32", name, 1, v.iter().copied(), i32::to_le_bytes)?
            }
        }
    }
    out.write_all(b"      </PointData>\n")?;

    out.write_all(b"      <Points>\n")?;
    let coords = points.iter().flatten().copied();
    data_array(out, "Float64", None, 3, coords, f64::to_le_bytes)?;
    out.write_all(b"      </Points>\n")?;

    out.write_all(b"      <Cells>\n")?;
    let connectivity = 0..n as i64;
    data_array(
        out,
        "Int64",
        Some("connectivity"),
        1,
        connectivity,
        i64::to_le_bytes,
    )?;
    let offsets = 1..=n as i64;
    data_array(out, "Int64", Some("offsets"), 1, offsets, i64::to_le_bytes)?;
    let types = std::iter::repeat_n(VTK_VERTEX, n);
    data_array(out, "UInt8", Some("types"), 1, types, u8::to_le_bytes)?;
    out.write_all(b"      </Cells>\n")?;

    out.write_all(b"    </Piece>\n")?;
    out.write_all(b"  </UnstructuredGrid>\n")?;
    out.write_all(b"</VTKFile>\n")
}

/// Builds the standard particle fields: velocity (3 comps), pressure, density, kind (Int: 0 fluid,
/// 1 wall, 2 dummy), phase (Int), free_surface (Int 0/1), div_position, id (Int),
/// smoothed_density, strain_rate |D|, vorticity |Ω|, viscosity µ̃ (laminar plus eddy), saturation_time t0 (−1
/// before the particle reaches the water), turbulent_energy k, dissipation ε, eddy_viscosity
/// ν_T, wall_y_plus, then extra caller-supplied fields appended.
pub fn write_particles<const D: usize>(
    path: &Path,
    p: &Particles<D>,
    extra: &[Field],
) -> io::Result<()> {
    let points: Vec<[f64; 3]> = p.position.iter().map(|x| pad3(&x.0)).collect();
    let velocity: Vec<[f64; 3]> = p.velocity.iter().map(|v| pad3(&v.0)).collect();
    let kind: Vec<i32> = p.kind.iter().map(|&k| k as u8 as i32).collect();
    let phase: Vec<i32> = p.phase.iter().map(|&v| i32::from(v)).collect();
    let free_surface: Vec<i32> = p.free_surface.iter().map(|&b| i32::from(b)).collect();
    // Ids are particle counts, far below i32::MAX; VTK readers handle Int32 everywhere.
    let id: Vec<i32> = p.id.iter().map(|&v| v as i32).collect();
    let saturation_time: Vec<f64> = p
        .saturation_time
        .iter()
        .map(|&t| if t.is_finite() { t } else { -1.0 })
        .collect();
    let mut fields = vec![
        Field {
            name: "velocity",
            data: FieldData::Vector(&velocity),
        },
        Field {
            name: "pressure",
            data: FieldData::Scalar(&p.pressure),
        },
        Field {
            name: "density",
            data: FieldData::Scalar(&p.density),
        },
        Field {
            name: "kind",
            data: FieldData::Int(&kind),
        },
        Field {
            name: "phase",
            data: FieldData::Int(&phase),
        },
        Field {
            name: "free_surface",
            data: FieldData::Int(&free_surface),
        },
        Field {
            name: "div_position",
            data: FieldData::Scalar(&p.div_position),
        },
        Field {
            name: "id",
            data: FieldData::Int(&id),
        },
        Field {
            name: "smoothed_density",
            data: FieldData::Scalar(&p.smoothed_density),
        },
        Field {
            name: "strain_rate",
            data: FieldData::Scalar(&p.strain_rate),
        },
        Field {
            name: "vorticity",
            data: FieldData::Scalar(&p.vorticity),
        },
        Field {
            name: "viscosity",
            data: FieldData::Scalar(&p.viscosity),
        },
        Field {
            name: "saturation_time",
            data: FieldData::Scalar(&saturation_time),
        },
        Field {
            name: "turbulent_energy",
            data: FieldData::Scalar(&p.turbulent_energy),
        },
        Field {
            name: "dissipation",
            data: FieldData::Scalar(&p.dissipation),
        },
        Field {
            name: "eddy_viscosity",
            data: FieldData::Scalar(&p.eddy_viscosity),
        },
        Field {
            name: "wall_y_plus",
            data: FieldData::Scalar(&p.wall_y_plus),
        },
    ];
    fields.extend_from_slice(extra);
    write_vtu(path, &points, &fields)
}

/// The first three components, zero-padded (z = 0 in 2D).
fn pad3<const D: usize>(x: &[f64; D]) -> [f64; 3] {
    std::array::from_fn(|k| if k < D { x[k] } else { 0.0 })
}

/// Bytes of values gathered before each write to the base64 encoder.
const CHUNK_BYTES: usize = 1 << 15;

/// One DataArray: the UInt64 byte count followed by the little-endian values, base64-encoded
/// as one stream (VTK's layout for uncompressed binary with `header_type="UInt64"`). `values`
/// runs over every component of every point (`comps` a point); the byte count is their number
/// times N, counted on a clone of the iterator before the values are written.
fn data_array<T, const N: usize>(
    out: &mut dyn Write,
    ty: &str,
    name: Option<&str>,
    comps: usize,
    values: impl Iterator<Item = T> + Clone,
    le: fn(T) -> [u8; N],
) -> io::Result<()> {
    write!(out, "        <DataArray type=\"{ty}\"")?;
    if let Some(name) = name {
        write!(out, " Name=\"{}\"", escape_xml(name))?;
    }
    write!(out, " NumberOfComponents=\"{comps}\" format=\"binary\">")?;
    let bytes = (values.clone().count() * N) as u64;
    let mut encoder = EncoderWriter::new(&mut *out, &STANDARD);
    encoder.write_all(&bytes.to_le_bytes())?;
    let mut chunk = Vec::with_capacity(CHUNK_BYTES + N);
    for v in values {
        chunk.extend_from_slice(&le(v));
        if chunk.len() >= CHUNK_BYTES {
            encoder.write_all(&chunk)?;
            chunk.clear();
        }
    }
    encoder.write_all(&chunk)?;
    encoder.finish()?;
    drop(encoder);
    out.write_all(b"</DataArray>\n")
}

/// Escapes text for use inside a double-quoted XML attribute.
pub(crate) fn escape_xml(s: &str) -> String {
    let mut out = String::with_capacity(s.len());
    for c in s.chars() {
        match c {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            '\'' => out.push_str("&apos;"),
            _ => out.push(c),
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::particles::{Kind, NewParticle};
    use crate::vector::Vector;

    use crate::output::vtu_read::{array_payload, f64s, i32s};

    fn array_bytes(xml: &str, tag_part: &str) -> Vec<u8> {
        array_payload(xml, tag_part).unwrap()
    }

    /// `array_payload` has checked the UInt64 header against the payload length already.
    fn split_header(raw: &[u8]) -> (u64, &[u8]) {
        (raw.len() as u64, raw)
    }

    #[test]
    fn arrays_round_trip_through_base64() {
        let points = [[0.0, 1.0, 2.0], [3.0, 4.0, 5.0]];
        let pressure = [1.5, -2.25];
        let flags = [7, -1];
        let vel = [[1.0, 2.0, 3.0], [4.0, 5.0, 6.0]];
        let xml = String::from_utf8(encode_vtu(
            &points,
            &[
                Field {
                    name: "p",
                    data: FieldData::Scalar(&pressure),
                },
                Field {
                    name: "flag",
                    data: FieldData::Int(&flags),
                },
                Field {
                    name: "u",
                    data: FieldData::Vector(&vel),
                },
            ],
        ))
        .unwrap();
        assert!(xml.contains("header_type=\"UInt64\""));
        assert!(xml.contains("byte_order=\"LittleEndian\""));
        assert!(xml.contains("NumberOfPoints=\"2\" NumberOfCells=\"2\""));

        let raw = array_bytes(&xml, "Name=\"p\"");
        let (len, data) = split_header(&raw);
        assert_eq!(len, 16);
        assert_eq!(f64s(data), pressure);

        let raw = array_bytes(&xml, "Name=\"flag\"");
        let (len, data) = split_header(&raw);
        assert_eq!(len, 8);
        assert_eq!(i32s(data), flags);

        let raw = array_bytes(&xml, "Name=\"u\" NumberOfComponents=\"3\"");
        assert_eq!(f64s(split_header(&raw).1), [1.0, 2.0, 3.0, 4.0, 5.0, 6.0]);

        let raw = array_bytes(&xml, "<Points>\n        <DataArray type=\"Float64\"");
        assert_eq!(f64s(split_header(&raw).1), [0.0, 1.0, 2.0, 3.0, 4.0, 5.0]);

        let raw = array_bytes(&xml, "Name=\"offsets\"");
        let offsets: Vec<i64> = split_header(&raw)
            .1
            .chunks_exact(8)
            .map(|c| i64::from_le_bytes(c.try_into().unwrap()))
            .collect();
        assert_eq!(offsets, [1, 2]);

        let raw = array_bytes(&xml, "Name=\"types\"");
        assert_eq!(split_header(&raw), (2, &[VTK_VERTEX, VTK_VERTEX][..]));
    }

    #[test]
    fn empty_frame_is_well_formed() {
        let xml = String::from_utf8(encode_vtu(&[], &[])).unwrap();
        assert!(xml.contains("NumberOfPoints=\"0\""));
        // A zero byte-count header and no payload (`array_payload` checks the header).
        assert!(array_bytes(&xml, "Name=\"connectivity\"").is_empty());
    }

    #[test]
    fn names_are_escaped() {
        let v = [0.0];
        let xml = String::from_utf8(encode_vtu(
            &[[0.0; 3]],
            &[Field {
                name: "a<\"b\"&",
                data: FieldData::Scalar(&v),
            }],
        ))
        .unwrap();
        assert!(xml.contains("Name=\"a&lt;&quot;b&quot;&amp;\""));
    }

    /// A field of several encoder chunks, streamed to a file, is the base64 of its byte count
    /// and values encoded in one piece, and the file is the in-memory encoding.
    #[test]
    fn streamed_arrays_match_one_piece_encoding() {
        use base64::Engine as _;
        let n = 3 * CHUNK_BYTES / 8 + 5;
        let values: Vec<f64> = (0..n).map(|k| (k as f64).sin() * 1e3).collect();
        let points = vec![[0.5, -1.0, 0.0]; n];
        let fields = [Field {
            name: "s",
            data: FieldData::Scalar(&values),
        }];
        let path = std::env::temp_dir().join(format!("isph-vtu-chunks-{}.vtu", std::process::id()));
        write_vtu(&path, &points, &fields).unwrap();
        let written = std::fs::read(&path).unwrap();
        std::fs::remove_file(&path).unwrap();
        assert_eq!(written, encode_vtu(&points, &fields));

        let mut raw = ((8 * n) as u64).to_le_bytes().to_vec();
        raw.extend(values.iter().flat_map(|v| v.to_le_bytes()));
        let expected = format!("format=\"binary\">{}</DataArray>", STANDARD.encode(&raw));
        assert!(String::from_utf8(written).unwrap().contains(&expected));
    }

    #[test]
    fn wrong_length_field_is_an_error() {
        let path = std::env::temp_dir().join(format!("isph-vtu-bad-{}.vtu", std::process::id()));
        let v = [0.0, 1.0];
        let err = write_vtu(
            &path,
            &[[0.0; 3]],
            &[Field {
                name: "x",
                data: FieldData::Scalar(&v),
            }],
        )
        .unwrap_err();
        assert_eq!(err.kind(), io::ErrorKind::InvalidInput);
        assert!(!path.exists());
    }

    #[test]
    fn particles_are_padded_and_fields_ordered() {
        let mut p = Particles::<2>::default();
        for (i, kind) in [Kind::Fluid, Kind::Wall, Kind::Dummy]
            .into_iter()
            .enumerate()
        {
            p.push(NewParticle {
                kind,
                phase: i as u16,
                position: Vector([i as f64, 10.0 + i as f64]),
                velocity: Vector([0.5, -0.5]),
                density: 1000.0,
                volume: 1e-4,
                viscosity: 1e-3,
                wall_body: 0,
                wall_normal: Vector::zero(),
                wall_point: Vector::zero(),
            });
        }
        p.free_surface[2] = true;
        let dir = std::env::temp_dir();
        let path = dir.join(format!("isph-vtu-particles-{}.vtu", std::process::id()));
        let extra = [1.0, 2.0, 3.0];
        write_particles(
            &path,
            &p,
            &[Field {
                name: "extra",
                data: FieldData::Scalar(&extra),
            }],
        )
        .unwrap();
        let xml = std::fs::read_to_string(&path).unwrap();
        std::fs::remove_file(&path).unwrap();

        let names: Vec<&str> = xml
            .split("Name=\"")
            .skip(1)
            .map(|s| &s[..s.find('"').unwrap()])
            .collect();
        assert_eq!(
            names,
            [
                "velocity",
                "pressure",
                "density",
                "kind",
                "phase",
                "free_surface",
                "div_position",
                "id",
                "smoothed_density",
                "strain_rate",
                "vorticity",
                "viscosity",
                "saturation_time",
                "turbulent_energy",
                "dissipation",
                "eddy_viscosity",
                "wall_y_plus",
                "extra",
                "connectivity",
                "offsets",
                "types"
            ]
        );
        let raw = array_bytes(&xml, "<Points>\n        <DataArray type=\"Float64\"");
        assert_eq!(
            f64s(split_header(&raw).1),
            [0.0, 10.0, 0.0, 1.0, 11.0, 0.0, 2.0, 12.0, 0.0]
        );
        let raw = array_bytes(&xml, "Name=\"kind\"");
        assert_eq!(split_header(&raw).1, [0, 0, 0, 0, 1, 0, 0, 0, 2, 0, 0, 0]);
        let raw = array_bytes(&xml, "Name=\"free_surface\"");
        assert_eq!(split_header(&raw).1, [0, 0, 0, 0, 0, 0, 0, 0, 1, 0, 0, 0]);
    }
}
