//! `isph sweep CASE --vary key=v1,v2 …`: the grid of cases, each run by its own `isph run`
//! process in its own folder, then one table (CSV and PNG) of the key measurements.

use crate::output::write_table;
use crate::plot::{Figure, Style, save_png};
use anyhow::{Context, Result, bail};
use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::Mutex;

/// One `--vary key=v1,v2,...`.
#[derive(Clone, Debug, PartialEq)]
pub struct Axis {
    pub key: String,
    pub values: Vec<String>,
}

impl std::str::FromStr for Axis {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        let (key, values) = s
            .split_once('=')
            .ok_or_else(|| format!("--vary '{s}': expected key=v1,v2,..."))?;
        let values: Vec<String> = values.split(',').map(|v| v.trim().to_string()).collect();
        if key.trim().is_empty() || values.iter().any(String::is_empty) {
            return Err(format!("--vary '{s}': empty key or value"));
        }
        Ok(Self {
            key: key.trim().to_string(),
            values,
        })
    }
}

/// Every combination of the axes' values, as `key=value` settings.
pub fn grid(axes: &[Axis]) -> Vec<Vec<String>> {
    axes.iter().fold(vec![Vec::new()], |acc, axis| {
        acc.iter()
            .flat_map(|row| {
                axis.values.iter().map(move |v| {
                    let mut r = row.clone();
                    r.push(format!("{}={v}", axis.key));
                    r
                })
            })
            .collect()
    })
}

/// A file-name-safe label of one grid point.
fn label(sets: &[String]) -> String {
    sets.iter()
        .map(|s| {
            s.chars()
                .map(|c| {
                    if c.is_ascii_alphanumeric() || c == '.' || c == '-' {
                        c
                    } else {
                        '_'
                    }
                })
                .collect::<String>()
        })
        .collect::<Vec<_>>()
        .join("__")
}

/// The key numbers of a finished run folder (NaN where missing).
fn measurements(dir: &Path) -> Vec<f64> {
    let read = |name: &str| -> serde_json::Value {
        std::fs::read_to_string(dir.join(name))
            .ok()
            .and_then(|t| serde_json::from_str(&t).ok())
            .unwrap_or(serde_json::Value::Null)
    };
    let (report, summary) = (read("report.json"), read("summary.json"));
    let num = |v: &serde_json::Value| v.as_f64().unwrap_or(f64::NAN);
    vec![
        if summary["finished"].as_bool() == Some(true) {
            1.0
        } else {
            0.0
        },
        num(&summary["wall_time_s"]),
        num(&report["impact"]["mean_speed_m_s"]),
        num(&report["runup"]["value_m"]),
        num(&report["gauge_x885"]["value_m"]),
        num(&report["max_amplitude"]["value_m"]),
        num(&report["entry_thickness"]["value_m"]),
        num(&report["runup_clumps"]["value_m"]),
    ]
}

pub const COLUMNS: [&str; 9] = [
    "point",
    "finished",
    "wall_time_s",
    "impact_mean_speed_m_s",
    "max_runup_m",
    "max_eta_x885_m",
    "max_amplitude_m",
    "max_entry_thickness_m",
    "max_runup_clumps_m",
];

/// Runs the grid with up to `jobs` runs at once and writes `out/sweep.csv` (one row per grid
/// point, `out/points.txt` naming each point's settings) and `out/sweep.png`.
pub fn sweep(
    case: &Path,
    axes: &[Axis],
    sets: &[String],
    out: &Path,
    jobs: usize,
) -> Result<PathBuf> {
    if axes.is_empty() {
        bail!("isph sweep needs at least one --vary key=v1,v2,...");
    }
    // Check every point before running any, so a typo fails at once.
    let points = grid(axes);
    for point in &points {
        let all: Vec<String> = sets.iter().chain(point).cloned().collect();
        crate::case::load(case, &all).with_context(|| format!("grid point {point:?}"))?;
    }
    std::fs::create_dir_all(out)?;
    let exe = std::env::current_exe()?;
    let threads_each = (std::thread::available_parallelism().map_or(1, |n| n.get()) / jobs).max(1);
    let next = Mutex::new(0usize);
    let failures = Mutex::new(Vec::new());
    std::thread::scope(|scope| {
        for _ in 0..jobs.max(1) {
            scope.spawn(|| {
                loop {
                    let k = {
                        let mut n = next.lock().expect("sweep counter");
                        let k = *n;
                        *n += 1;
                        k
                    };
                    let Some(point) = points.get(k) else { break };
                    let dir = out.join(label(point));
                    let mut cmd = Command::new(&exe);
                    cmd.arg("run")
                        .arg(case)
                        .arg("--out")
                        .arg(&dir)
                        .arg("--force")
                        .arg("--quiet")
                        .env("RAYON_NUM_THREADS", threads_each.to_string());
                    for s in sets.iter().chain(point) {
                        cmd.arg("--set").arg(s);
                    }
                    eprintln!("sweep: [{}/{}] {}", k + 1, points.len(), point.join(" "));
                    let ok = cmd
                        .stdout(std::process::Stdio::null())
                        .status()
                        .is_ok_and(|s| s.success());
                    if !ok {
                        failures
                            .lock()
                            .expect("sweep failures")
                            .push(point.join(" "));
                    }
                }
            });
        }
    });
    let rows: Vec<Vec<f64>> = points
        .iter()
        .enumerate()
        .map(|(k, p)| {
            let mut row = vec![k as f64];
            row.extend(measurements(&out.join(label(p))));
            row
        })
        .collect();
    write_table(&out.join("sweep.csv"), &COLUMNS, &rows)?;
    let names: String = points
        .iter()
        .enumerate()
        .map(|(k, p)| format!("{k} {}\n", p.join(" ")))
        .collect();
    crate::output::write_atomic(&out.join("points.txt"), names.as_bytes())?;
    let series = |c: usize| rows.iter().map(|r| (r[0], r[c])).collect::<Vec<_>>();
    let fig = Figure::new(
        format!("sweep of {} (points: points.txt)", case.display()),
        "grid point",
        "m, m/s",
    )
    .add("impact mean speed (m/s)", series(3), Style::Points)
    .add("max run-up (m)", series(4), Style::Points)
    .add("max η at x = 885 m (m)", series(5), Style::Points)
    .add("max amplitude (m)", series(6), Style::Points);
    save_png(&fig, &out.join("sweep.png"))?;
    let failed = failures.into_inner().expect("sweep failures");
    if !failed.is_empty() {
        eprintln!(
            "sweep: {} run(s) stopped early (their rows hold what they measured): {}",
            failed.len(),
            failed.join("; ")
        );
    }
    Ok(out.join("sweep.csv"))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn grid_is_the_product_of_the_axes() {
        let axes: Vec<Axis> = ["a=1,2", "b=x,y,z"]
            .iter()
            .map(|s| s.parse().unwrap())
            .collect();
        let g = grid(&axes);
        assert_eq!(g.len(), 6);
        assert_eq!(g[0], ["a=1", "b=x"]);
        assert_eq!(g[5], ["a=2", "b=z"]);
        assert!("novalues".parse::<Axis>().is_err());
        assert!("a=1,,2".parse::<Axis>().is_err());
        assert_eq!(label(&g[4]), "a_2__b_y");
    }
}
