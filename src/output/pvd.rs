//! ParaView collection (.pvd) listing the frames with their times.

use std::fmt::Write as _;
use std::io;
use std::path::{Path, PathBuf};

use crate::output::atomic::write_atomic;
use crate::output::vtu::escape_xml;

/// Keeps the frame list in memory and rewrites the whole .pvd on every frame, so the file on
/// disk is always a complete, valid collection even if the run is killed.
#[derive(Clone, Debug)]
pub struct PvdWriter {
    path: PathBuf,
    entries: Vec<(f64, String)>,
}

impl PvdWriter {
    /// Nothing is written until the first [`add`](Self::add).
    pub fn new(path: impl Into<PathBuf>) -> Self {
        Self {
            path: path.into(),
            entries: Vec::new(),
        }
    }

    /// A collection that already holds `entries` (a resumed run's frames).
    pub fn with_entries(path: impl Into<PathBuf>, entries: Vec<(f64, String)>) -> Self {
        Self {
            path: path.into(),
            entries,
        }
    }

    /// Appends a frame; `file` is relative to the .pvd's directory, with `/` separators.
    pub fn add(&mut self, time: f64, file: impl Into<String>) -> io::Result<()> {
        self.entries.push((time, file.into()));
        self.write()
    }

    /// Rewrites the file with the current entries.
    pub fn write(&self) -> io::Result<()> {
        write_atomic(&self.path, encode_pvd(&self.entries).as_bytes())
    }

    pub fn path(&self) -> &Path {
        &self.path
    }

    pub fn entries(&self) -> &[(f64, String)] {
        &self.entries
    }
}

/// The .pvd text for `(time, relative file)` entries.
/// The (time, file) entries of a collection `encode_pvd` wrote.
pub fn read_pvd(path: &Path) -> io::Result<Vec<(f64, String)>> {
    let text = std::fs::read_to_string(path)?;
    let attr = |line: &str, key: &str| -> Option<String> {
        let start = line.find(&format!("{key}=\""))? + key.len() + 2;
        let end = start + line[start..].find('"')?;
        Some(line[start..end].to_string())
    };
    Ok(text
        .lines()
        .filter_map(|l| Some((attr(l, "timestep")?.parse().ok()?, attr(l, "file")?)))
        .collect())
}

pub fn encode_pvd(entries: &[(f64, String)]) -> String {
    let mut xml = String::new();
    xml.push_str("<?xml version=\"1.0\"?>\n");
    xml.push_str("<VTKFile type=\"Collection\" version=\"0.1\" byte_order=\"LittleEndian\">\n");
    xml.push_str("  <Collection>\n");
    for (time, file) in entries {
        // `{:e}` is the shortest round-trip form and stays short for tiny or huge times.
        let _ = writeln!(
            xml,
            "    <DataSet timestep=\"{time:e}\" group=\"\" part=\"0\" file=\"{}\"/>",
            escape_xml(file)
        );
    }
    xml.push_str("  </Collection>\n");
    xml.push_str("</VTKFile>\n");
    xml
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_add_leaves_a_complete_file() {
        let path = std::env::temp_dir().join(format!("isph-pvd-unit-{}.pvd", std::process::id()));
        let mut pvd = PvdWriter::new(&path);
        pvd.add(0.0, "frames/f_0000.vtu").unwrap();
        let one = std::fs::read_to_string(&path).unwrap();
        assert!(one.ends_with("</VTKFile>\n"));
        assert_eq!(one.matches("<DataSet ").count(), 1);
        pvd.add(0.125, "frames/f_0001.vtu").unwrap();
        let two = std::fs::read_to_string(&path).unwrap();
        // The report reads collections back: every entry returns exactly.
        assert_eq!(read_pvd(&path).unwrap(), pvd.entries());
        std::fs::remove_file(&path).unwrap();
        assert!(two.contains("timestep=\"0e0\" group=\"\" part=\"0\" file=\"frames/f_0000.vtu\""));
        assert!(
            two.contains("timestep=\"1.25e-1\" group=\"\" part=\"0\" file=\"frames/f_0001.vtu\"")
        );
        assert_eq!(pvd.entries().len(), 2);
    }

    #[test]
    fn times_round_trip_and_names_are_escaped() {
        let t = 0.1 + 0.2;
        let xml = encode_pvd(&[(t, "a&b.vtu".into())]);
        let start = xml.find("timestep=\"").unwrap() + 10;
        let end = start + xml[start..].find('"').unwrap();
        assert_eq!(xml[start..end].parse::<f64>().unwrap(), t);
        assert!(xml.contains("file=\"a&amp;b.vtu\""));
    }
}
