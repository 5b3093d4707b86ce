//! Reads back the frames `vtu` writes (inline base64, UInt64 headers, little endian): enough
//! for the report's snapshots, not a general VTK reader.

use base64::Engine as _;
use base64::engine::general_purpose::STANDARD;
use std::io;
use std::path::Path;

fn invalid(what: String) -> io::Error {
    io::Error::new(io::ErrorKind::InvalidData, what)
}

/// The decoded payload of the first DataArray whose opening tag contains `tag_part`, without
/// its UInt64 byte-count header.
pub fn array_payload(xml: &str, tag_part: &str) -> io::Result<Vec<u8>> {
    let start = xml
        .find(tag_part)
        .ok_or_else(|| invalid(format!("no DataArray with {tag_part}")))?
        + tag_part.len();
    let body_start = start
        + xml[start..]
            .find('>')
            .ok_or_else(|| invalid(format!("unterminated tag after {tag_part}")))?
        + 1;
    let body_end = body_start
        + xml[body_start..]
            .find("</DataArray>")
            .ok_or_else(|| invalid(format!("unterminated DataArray {tag_part}")))?;
    let raw = STANDARD
        .decode(&xml[body_start..body_end])
        .map_err(|e| invalid(format!("DataArray {tag_part}: {e}")))?;
    if raw.len() < 8 {
        return Err(invalid(format!("DataArray {tag_part}: no header")));
    }
    let (head, rest) = raw.split_at(8);
    let bytes = u64::from_le_bytes(head.try_into().expect("8 bytes")) as usize;
    if bytes != rest.len() {
        return Err(invalid(format!(
            "DataArray {tag_part}: header says {bytes} bytes, found {}",
            rest.len()
        )));
    }
    Ok(rest.to_vec())
}

pub fn f64s(bytes: &[u8]) -> Vec<f64> {
    bytes
        .chunks_exact(8)
        .map(|c| f64::from_le_bytes(c.try_into().expect("8 bytes")))
        .collect()
}

pub fn i32s(bytes: &[u8]) -> Vec<i32> {
    bytes
        .chunks_exact(4)
        .map(|c| i32::from_le_bytes(c.try_into().expect("4 bytes")))
        .collect()
}

/// Positions (x, y), particle kind and phase of one frame.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct FrameSnapshot {
    pub position: Vec<[f64; 2]>,
    pub kind: Vec<i32>,
    pub phase: Vec<i32>,
}

pub fn read_snapshot(path: &Path) -> io::Result<FrameSnapshot> {
    let xml = std::fs::read_to_string(path)?;
    let points = f64s(&array_payload(&xml, "<Points>\n        <DataArray")?);
    let kind = i32s(&array_payload(&xml, "Name=\"kind\"")?);
    let phase = i32s(&array_payload(&xml, "Name=\"phase\"")?);
    let position: Vec<[f64; 2]> = points.chunks_exact(3).map(|c| [c[0], c[1]]).collect();
    if kind.len() != position.len() || phase.len() != position.len() {
        return Err(invalid(format!(
            "{}: {} points but {} kinds and {} phases",
            path.display(),
            position.len(),
            kind.len(),
            phase.len()
        )));
    }
    Ok(FrameSnapshot {
        position,
        kind,
        phase,
    })
}
