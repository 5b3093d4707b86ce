//! Probe tables read back, the slide's impact found in them, and the probes re-timed so that
//! t = 0 is the impact (the Lituya convention: the front crossing x = 0).

use crate::output::write_table;
use anyhow::{Context, Result, bail};
use serde::Serialize;
use std::path::Path;

/// Column added to every time series once the impact is known.
pub const AFTER_IMPACT: &str = "time_after_impact_s";

/// A probe CSV: header and rows of numbers.
#[derive(Clone, Debug, PartialEq)]
pub struct Table {
    pub header: Vec<String>,
    pub rows: Vec<Vec<f64>>,
}

impl Table {
    pub fn read(path: &Path) -> Result<Self> {
        let text =
            std::fs::read_to_string(path).with_context(|| format!("reading {}", path.display()))?;
        let mut lines = text.lines();
        let header: Vec<String> = lines
            .next()
            .with_context(|| format!("{} is empty", path.display()))?
            .split(',')
            .map(str::to_string)
            .collect();
        let mut rows = Vec::new();
        for (k, line) in lines.enumerate() {
            let row: Vec<f64> = line
                .split(',')
                .map(|v| v.trim().parse::<f64>())
                .collect::<Result<_, _>>()
                .with_context(|| format!("{} line {}: not numbers", path.display(), k + 2))?;
            if row.len() != header.len() {
                bail!(
                    "{} line {}: {} values for {} columns",
                    path.display(),
                    k + 2,
                    row.len(),
                    header.len()
                );
            }
            rows.push(row);
        }
        Ok(Self { header, rows })
    }

    pub fn column(&self, name: &str) -> Option<Vec<f64>> {
        let k = self.header.iter().position(|h| h == name)?;
        Some(self.rows.iter().map(|r| r[k]).collect())
    }

    /// Points (x column, y column) with both finite.
    pub fn points(&self, x: &str, y: &str) -> Vec<(f64, f64)> {
        match (self.column(x), self.column(y)) {
            (Some(a), Some(b)) => a
                .into_iter()
                .zip(b)
                .filter(|(a, b)| a.is_finite() && b.is_finite())
                .collect(),
            _ => Vec::new(),
        }
    }
}

/// The slide's arrival at x = 0, from a `motion` probe.
#[derive(Clone, Copy, Debug, Default, Serialize, PartialEq)]
pub struct Impact {
    /// Time since the start of the run when the front crossed x = 0 (prototype scale).
    pub time_s: f64,
    pub front_speed_m_s: f64,
    /// Speed of the slide's centre of mass at that moment: the mean impact velocity.
    pub mean_speed_m_s: f64,
    /// When the centroid itself crossed x = 0 (after impact), and its speed then.
    pub centroid_crossing_after_impact_s: Option<f64>,
    pub centroid_crossing_speed_m_s: Option<f64>,
}

/// Linear interpolation of `value` at the first time `coordinate` reaches `level` from below.
fn crossing(time: &[f64], coordinate: &[f64], values: &[&[f64]], level: f64) -> Option<Vec<f64>> {
    (1..time.len()).find_map(|k| {
        let (a, b) = (coordinate[k - 1], coordinate[k]);
        if !(a < level && b >= level) {
            return None;
        }
        let f = (level - a) / (b - a);
        let at = |v: &[f64]| v[k - 1] + f * (v[k] - v[k - 1]);
        let mut out = vec![at(time)];
        out.extend(values.iter().map(|v| at(v)));
        Some(out)
    })
}

/// The impact in a `motion` probe table, if the front reached x = 0.
pub fn find_impact(motion: &Table) -> Option<Impact> {
    let time = motion.column("time_s")?;
    let front = motion.column("front_x_m")?;
    let front_speed = motion.column("front_speed_m_s")?;
    let centroid = motion.column("centroid_x_m")?;
    let centroid_speed = motion.column("centroid_speed_m_s")?;
    let at_front = crossing(&time, &front, &[&front_speed, &centroid_speed], 0.0)?;
    let at_centroid = crossing(&time, &centroid, &[&centroid_speed], 0.0);
    Some(Impact {
        time_s: at_front[0],
        front_speed_m_s: at_front[1],
        mean_speed_m_s: at_front[2],
        centroid_crossing_after_impact_s: at_centroid.as_ref().map(|c| c[0] - at_front[0]),
        centroid_crossing_speed_m_s: at_centroid.as_ref().map(|c| c[1]),
    })
}

/// A probe table without the `time_after_impact_s` column a report added, if it has one.
fn read_without_impact_time(path: &Path) -> Result<(Table, bool)> {
    let mut table = Table::read(path)?;
    let retimed = table.header.first().map(String::as_str) == Some(AFTER_IMPACT);
    if retimed {
        table.header.remove(0);
        table.rows.iter_mut().for_each(|r| {
            r.remove(0);
        });
    }
    Ok((table, retimed))
}

/// Puts a probe table a report re-timed back as the run wrote it (a restart appends to it).
pub fn undo_retime(path: &Path) -> Result<()> {
    let (table, retimed) = read_without_impact_time(path)?;
    if retimed {
        let header: Vec<&str> = table.header.iter().map(String::as_str).collect();
        write_table(path, &header, &table.rows)
            .with_context(|| format!("rewriting {}", path.display()))?;
    }
    Ok(())
}

/// Rewrites a probe table with `time_after_impact_s` as its first column (replacing an
/// earlier one), atomically.
pub fn retime(path: &Path, impact_time: f64) -> Result<Table> {
    let (mut table, _) = read_without_impact_time(path)?;
    let k = table
        .header
        .iter()
        .position(|h| h == "time_s")
        .with_context(|| format!("{} has no time_s column", path.display()))?;
    table.header.insert(0, AFTER_IMPACT.to_string());
    for row in &mut table.rows {
        let t = row[k] - impact_time;
        row.insert(0, t);
    }
    let header: Vec<&str> = table.header.iter().map(String::as_str).collect();
    write_table(path, &header, &table.rows)
        .with_context(|| format!("rewriting {}", path.display()))?;
    Ok(table)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn motion(rows: &[[f64; 5]]) -> Table {
        Table {
            header: [
                "time_s",
                "front_x_m",
                "front_speed_m_s",
                "centroid_x_m",
                "centroid_speed_m_s",
            ]
            .map(str::to_string)
            .to_vec(),
            rows: rows.iter().map(|r| r.to_vec()).collect(),
        }
    }

    #[test]
    fn impact_is_interpolated_at_the_crossing() {
        let t = motion(&[
            [0.0, -30.0, 10.0, -80.0, 5.0],
            [1.0, -10.0, 30.0, -60.0, 25.0],
            [2.0, 10.0, 50.0, -40.0, 45.0],
            [4.0, 50.0, 50.0, 10.0, 55.0],
        ]);
        let i = find_impact(&t).unwrap();
        assert!((i.time_s - 1.5).abs() < 1e-12);
        assert!((i.front_speed_m_s - 40.0).abs() < 1e-12);
        assert!((i.mean_speed_m_s - 35.0).abs() < 1e-12);
        // Centroid crosses 0 at t = 2 + 2·40/50 = 3.6 s, speed 45 + 0.8·10 = 53.
        assert!((i.centroid_crossing_after_impact_s.unwrap() - 2.1).abs() < 1e-12);
        assert!((i.centroid_crossing_speed_m_s.unwrap() - 53.0).abs() < 1e-12);
        // A slide that never arrives has no impact.
        assert_eq!(
            find_impact(&motion(&[[0.0, -5.0, 0.0, -9.0, 0.0]; 3])),
            None
        );
    }

    #[test]
    fn retime_adds_one_column_and_is_idempotent() {
        let path = std::env::temp_dir().join(format!("isph-retime-{}.csv", std::process::id()));
        write_table(
            &path,
            &["time_s", "elevation_m"],
            &[vec![1.0, 2.0], vec![3.0, 4.0]],
        )
        .unwrap();
        retime(&path, 1.5).unwrap();
        let again = retime(&path, 1.0).unwrap();
        assert_eq!(again.header, [AFTER_IMPACT, "time_s", "elevation_m"]);
        assert_eq!(again.rows, vec![vec![0.0, 1.0, 2.0], vec![2.0, 3.0, 4.0]]);
        std::fs::remove_file(&path).unwrap();
    }

    #[test]
    fn undoing_a_retime_gives_back_the_file_the_run_wrote() {
        let path = std::env::temp_dir().join(format!("isph-unretime-{}.csv", std::process::id()));
        write_table(&path, &["time_s", "x_m"], &[vec![0.1 + 0.2, 2.0]]).unwrap();
        let original = std::fs::read(&path).unwrap();
        retime(&path, 0.25).unwrap();
        assert_ne!(std::fs::read(&path).unwrap(), original);
        undo_retime(&path).unwrap();
        assert_eq!(std::fs::read(&path).unwrap(), original);
        undo_retime(&path).unwrap();
        assert_eq!(std::fs::read(&path).unwrap(), original);
        std::fs::remove_file(&path).unwrap();
    }
}
