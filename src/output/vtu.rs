//! One frame as a VTK XML UnstructuredGrid (.vtu): inline base64 binary, `header_type="UInt64"`,
//! little endian, one VTK_VERTEX cell per particle so ParaView shows the points directly.

use std::fmt::Write as _;
use std::io;
use std::path::Path;

use base64::Engine as _;
use base64::engine::general_purpose::STANDARD;

use crate::output::atomic::write_atomic;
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

/// The whole .vtu file as bytes.
///
/// # Panics
/// If a field's length differs from the number of points ([`write_vtu`] checks this first
/// and returns an error instead).
pub fn encode_vtu(points: &[[f64; 3]], fields: &[Field]) -> Vec<u8> {
    let n = points.len();
    for f in fields {
        assert_eq!(
            f.data.len(),
            n,
            "field `{}` has {} values for {n} points",
            f.name,
            f.data.len()
        );
    }
    let mut xml = String::new();
    xml.push_str("<?xml version=\"1.0\"?>\n");
    xml.push_str(
        "<VTKFile type=\"UnstructuredGrid\" version=\"1.0\" byte_order=\"LittleEndian\" \
         header_type=\"UInt64\">\n",
    );
    xml.push_str("  <UnstructuredGrid>\n");
    let _ = writeln!(
        xml,
        "    <Piece NumberOfPoints=\"{n}\" NumberOfCells=\"{n}\">"
    );

    xml.push_str("      <PointData>\n");
    for f in fields {
        let (ty, comps, raw) = match f.data {
            FieldData::Scalar(v) => ("Float64", 1, payload(v.iter().copied(), f64::to_le_bytes)),
            FieldData::Vector(v) => (
                "Float64",
                3,
                payload(v.iter().flatten().copied(), f64::to_le_bytes),
            ),
            FieldData::Int(v) => ("Int32", 1, payload(v.iter().copied(), i32::to_le_bytes)),
        };
        data_array(&mut xml, ty, Some(f.name), comps, &raw);
    }
    xml.push_str("      </PointData>\n");

    xml.push_str("      <Points>\n");
    let coords = payload(points.iter().flatten().copied(), f64::to_le_bytes);
    data_array(&mut xml, "Float64", None, 3, &coords);
    xml.push_str("      </Points>\n");

    xml.push_str("      <Cells>\n");
    let connectivity = payload(0..n as i64, i64::to_le_bytes);
    data_array(&mut xml, "Int64", Some("connectivity"), 1, &connectivity);
    let offsets = payload(1..=n as i64, i64::to_le_bytes);
    data_array(&mut xml, "Int64", Some("offsets"), 1, &offsets);
    let types = payload(std::iter::repeat_n(VTK_VERTEX, n), u8::to_le_bytes);
    data_array(&mut xml, "UInt8", Some("types"), 1, &types);
    xml.push_str("      </Cells>\n");

    xml.push_str("    </Piece>\n");
    xml.push_str("  </UnstructuredGrid>\n");
    xml.push_str("</VTKFile>\n");
    xml.into_bytes()
}

/// Writes a .vtu atomically; a field of the wrong length is an `InvalidInput` error.
pub fn write_vtu(path: &Path, points: &[[f64; 3]], fields: &[Field]) -> io::Result<()> {
    if let Some(f) = fields.iter().find(|f| f.data.len() != points.len()) {
        return Err(io::Error::new(
            io::ErrorKind::InvalidInput,
            format!(
                "field `{}` has {} values for {} points",
                f.name,
                f.data.len(),
                points.len()
            ),
        ));
    }
    write_atomic(path, &encode_vtu(points, fields))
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

/// The UInt64 byte count followed by the little-endian values: VTK's layout for
/// uncompressed binary with `header_type="UInt64"`.
fn payload<T, const N: usize>(values: impl Iterator<Item = T>, le: fn(T) -> [u8; N]) -> Vec<u8> {
    let mut out = Vec::with_capacity(8 + values.size_hint().0 * N);
    out.extend_from_slice(&[0; 8]);
    for v in values {
        out.extend_from_slice(&le(v));
    }
    let bytes = (out.len() - 8) as u64;
    out[..8].copy_from_slice(&bytes.to_le_bytes());
    out
}

fn data_array(xml: &mut String, ty: &str, name: Option<&str>, comps: usize, raw: &[u8]) {
    let _ = write!(xml, "        <DataArray type=\"{ty}\"");
    if let Some(name) = name {
        let _ = write!(xml, " Name=\"{}\"", escape_xml(name));
    }
    let _ = write!(xml, " NumberOfComponents=\"{comps}\" format=\"binary\">");
    STANDARD.encode_string(raw, xml);
    xml.push_str("</DataArray>\n");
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
