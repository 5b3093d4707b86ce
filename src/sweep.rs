//! `isph sweep CASE --vary key=v1,v2 … [--draws N]`: the grid of cases, each run by its own
//! `isph run` process in its own folder, then one table (CSV and PNG) of the key measurements.
//!
//! With `--draws N` each grid point runs N times, `time.dt_max` scaled by 1, 1.005, 0.995,
//! 1.01, 0.99, …: where the cap sets some steps (the Lituya experiment before its impact) the
//! step sequence and so the rounding differ from draw to draw, and a flow that amplifies
//! rounding (a splash) gives a scattered result of which one run is a single sample. The
//! draws' mean, standard deviation and standard error go to `sweep_stats.csv`.

use crate::output::write_table;
use crate::plot::table::save_table_png;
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

pub const COLUMNS: [&str; 10] = [
    "point",
    "draw",
    "finished",
    "wall_time_s",
    "impact_mean_speed_m_s",
    "max_runup_m",
    "max_eta_x885_m",
    "max_amplitude_m",
    "max_entry_thickness_m",
    "max_runup_clumps_m",
];

/// The measurements of `COLUMNS` that `sweep_stats.csv` summarises (their column indices).
const SUMMARISED: std::ops::Range<usize> = 4..10;

/// Relative step between draws' `time.dt_max`.
pub const DRAW_STEP: f64 = 0.005;

/// The factor on `time.dt_max` of draw `d`: 1, then 1 + δ, 1 − δ, 1 + 2δ, 1 − 2δ, …
pub fn draw_factor(d: usize) -> f64 {
    let k = d.div_ceil(2) as f64;
    if d % 2 == 1 {
        1.0 + DRAW_STEP * k
    } else {
        1.0 - DRAW_STEP * k
    }
}

/// `dt_max` times the draw's factor, to six significant digits (0.002 gives 0.00201, 0.00199, …).
fn drawn_dt_max(dt_max: f64, d: usize) -> String {
    let v: f64 = format!("{:.5e}", dt_max * draw_factor(d))
        .parse()
        .expect("a formatted float parses");
    format!("time.dt_max={v}")
}

/// Mean, sample standard deviation, standard error of the mean, minimum and maximum of the
/// finite values (NaNs where none).
pub fn statistics(values: &[f64]) -> [f64; 5] {
    let v: Vec<f64> = values.iter().copied().filter(|x| x.is_finite()).collect();
    if v.is_empty() {
        return [f64::NAN; 5];
    }
    let n = v.len() as f64;
    let mean = v.iter().sum::<f64>() / n;
    let sd = if v.len() > 1 {
        (v.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1.0)).sqrt()
    } else {
        f64::NAN
    };
    let (min, max) = v
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &x| {
            (a.min(x), b.max(x))
        });
    [mean, sd, sd / n.sqrt(), min, max]
}

/// How a run of the sweep starts when its folder already holds a run of the same case (the
/// same resolved `case.json`), as when a sweep is run again after it was stopped.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Start {
    /// From t = 0 (no run of the same case there, or `--rerun`).
    Fresh,
    /// Kept: it finished, or stopped on an error that running it again would repeat.
    Kept,
    /// It was interrupted (a signal, or killed): continued from its checkpoint.
    Continued,
}

fn start_of(case: &Path, run: &Run) -> Start {
    let resolved = crate::case::load(case, &run.sets)
        .ok()
        .and_then(|c| serde_json::to_string_pretty(&c).ok());
    let written = std::fs::read_to_string(run.dir.join("case.json")).ok();
    if resolved.is_none() || written != resolved {
        return Start::Fresh;
    }
    let summary: serde_json::Value = std::fs::read_to_string(run.dir.join("summary.json"))
        .ok()
        .and_then(|t| serde_json::from_str(&t).ok())
        .unwrap_or(serde_json::Value::Null);
    if summary["finished"].as_bool() == Some(true) {
        return Start::Kept;
    }
    match summary["error"].as_str() {
        Some(e) if e != crate::run::INTERRUPTED => Start::Kept,
        _ if run.dir.join("checkpoint.bin").exists() => Start::Continued,
        _ => Start::Fresh,
    }
}

/// One run of the sweep: its grid point, its draw, its settings and its folder.
struct Run {
    point: usize,
    draw: usize,
    sets: Vec<String>,
    dir: PathBuf,
}

/// The runs of every grid point, `draws` of each (their settings checked as cases first, so a
/// typo fails before anything runs).
fn plan(
    case: &Path,
    points: &[Vec<String>],
    sets: &[String],
    out: &Path,
    draws: usize,
) -> Result<Vec<Run>> {
    let mut runs = Vec::new();
    for (k, point) in points.iter().enumerate() {
        let all: Vec<String> = sets.iter().chain(point).cloned().collect();
        let c = crate::case::load(case, &all).with_context(|| format!("grid point {point:?}"))?;
        if draws > 1 && point.iter().any(|s| s.starts_with("time.dt_max=")) {
            bail!("--draws varies time.dt_max itself; take it out of --vary");
        }
        for d in 0..draws {
            let (mut run_sets, mut dir) = (all.clone(), label(point));
            if draws > 1 {
                run_sets.push(drawn_dt_max(c.time.dt_max, d));
                dir = if dir.is_empty() {
                    format!("draw_{d}")
                } else {
                    format!("{dir}__draw_{d}")
                };
            }
            runs.push(Run {
                point: k,
                draw: d,
                sets: run_sets,
                dir: out.join(dir),
            });
        }
    }
    Ok(runs)
}

/// Runs the grid with up to `jobs` runs at once, `draws` runs a point, and writes `out/sweep.csv`
/// (one row per run; `out/points.txt` names each point's settings), `out/sweep.png` (a table,
/// one row per point) and, with more than one draw, `out/sweep_stats.csv` (one row per point).
/// Unless `rerun`, a run whose folder holds one of the same case is kept if it finished (or
/// failed) and continued from its checkpoint if it was interrupted.
pub fn sweep(
    case: &Path,
    axes: &[Axis],
    sets: &[String],
    out: &Path,
    jobs: usize,
    draws: usize,
    rerun: bool,
) -> Result<PathBuf> {
    if draws == 0 {
        bail!("--draws must be at least 1");
    }
    if axes.is_empty() && draws == 1 {
        bail!("isph sweep needs at least one --vary key=v1,v2,... (or --draws N of the case)");
    }
    let points = grid(axes);
    let runs = plan(case, &points, sets, out, draws)?;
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
                    let Some(run) = runs.get(k) else { break };
                    let what = run.sets[sets.len()..].join(" ");
                    let start = if rerun {
                        Start::Fresh
                    } else {
                        start_of(case, run)
                    };
                    let note = match start {
                        Start::Fresh => "",
                        Start::Kept => " (kept from before)",
                        Start::Continued => " (continued from its checkpoint)",
                    };
                    eprintln!("sweep: [{}/{}] {what}{note}", k + 1, runs.len());
                    if start == Start::Kept {
                        continue;
                    }
                    let mut cmd = Command::new(&exe);
                    cmd.arg("run").arg(case);
                    if start == Start::Continued {
                        cmd.arg("--restart").arg(run.dir.join("checkpoint.bin"));
                    } else {
                        cmd.arg("--out").arg(&run.dir).arg("--force");
                    }
                    cmd.arg("--quiet")
                        .env("RAYON_NUM_THREADS", threads_each.to_string());
                    for s in &run.sets {
                        cmd.arg("--set").arg(s);
                    }
                    let ok = cmd
                        .stdout(std::process::Stdio::null())
                        .status()
                        .is_ok_and(|s| s.success());
                    if !ok {
                        failures.lock().expect("sweep failures").push(what);
                    }
                }
            });
        }
    });
    let rows: Vec<Vec<f64>> = runs
        .iter()
        .map(|run| {
            let mut row = vec![run.point as f64, run.draw as f64];
            row.extend(measurements(&run.dir));
            row
        })
        .collect();
    write_table(&out.join("sweep.csv"), &COLUMNS, &rows)?;
    let summaries = summarise(points.len(), &rows);
    if draws > 1 {
        write_statistics(&out.join("sweep_stats.csv"), &summaries)?;
    }
    let names: String = points
        .iter()
        .enumerate()
        .map(|(k, p)| format!("{k} {}\n", p.join(" ")))
        .collect();
    crate::output::write_atomic(&out.join("points.txt"), names.as_bytes())?;
    write_table_png(case, &points, &summaries, draws, &out.join("sweep.png"))?;
    let failed = failures.into_inner().expect("sweep failures");
    if !failed.is_empty() {
        eprintln!(
            "sweep: {} run(s) stopped early (their rows hold what they measured, and the \
             statistics leave them out): {}",
            failed.len(),
            failed.join("; ")
        );
    }
    Ok(out.join("sweep.csv"))
}

/// The draws of one grid point: how many ran and finished, and the statistics of each
/// summarised measurement over the finished ones (runs that stopped early measured a shorter
/// flow and are left out), or of the point's one run, finished or not, as its row shows it.
struct PointSummary {
    runs: usize,
    finished: usize,
    stats: Vec<[f64; 5]>,
}

fn summarise(points: usize, rows: &[Vec<f64>]) -> Vec<PointSummary> {
    (0..points)
        .map(|k| {
            let of_point: Vec<&Vec<f64>> = rows.iter().filter(|r| r[0] == k as f64).collect();
            let finished: Vec<&&Vec<f64>> = of_point.iter().filter(|r| r[2] == 1.0).collect();
            let counted: Vec<&&Vec<f64>> = if of_point.len() == 1 {
                of_point.iter().collect()
            } else {
                finished.clone()
            };
            let stats = SUMMARISED
                .map(|c| statistics(&counted.iter().map(|r| r[c]).collect::<Vec<_>>()))
                .collect();
            PointSummary {
                runs: of_point.len(),
                finished: finished.len(),
                stats,
            }
        })
        .collect()
}

/// `sweep_stats.csv`: one row per grid point, its finished draws, then mean, standard
/// deviation, standard error, minimum and maximum of each summarised measurement.
fn write_statistics(path: &Path, summaries: &[PointSummary]) -> Result<()> {
    let mut columns = vec!["point".to_string(), "finished_draws".to_string()];
    for c in SUMMARISED {
        for stat in ["mean", "sd", "se", "min", "max"] {
            columns.push(format!("{}_{stat}", COLUMNS[c]));
        }
    }
    let table: Vec<Vec<f64>> = summaries
        .iter()
        .enumerate()
        .map(|(k, s)| {
            let mut row = vec![k as f64, s.finished as f64];
            row.extend(s.stats.iter().flatten());
            row
        })
        .collect();
    let names: Vec<&str> = columns.iter().map(String::as_str).collect();
    write_table(path, &names, &table)?;
    Ok(())
}

/// Headings of `sweep.png`'s measurement columns, in `SUMMARISED` order, with the decimals
/// each is shown to.
const TABLE_COLUMNS: [(&str, usize); 6] = [
    ("impact, mean (m/s)", 1),
    ("run-up (m)", 0),
    ("η at x = 885 m (m)", 0),
    ("max amplitude (m)", 0),
    ("entry thickness (m)", 0),
    ("run-up, clumps (m)", 0),
];

/// One measurement's cell: the value of a single run, or with draws mean ± standard error
/// (min–max); a dash where nothing was measured.
fn table_cell(stats: &[f64; 5], runs: usize, decimals: usize) -> String {
    let [mean, _, se, min, max] = *stats;
    if !mean.is_finite() {
        "–".to_string()
    } else if runs == 1 || !se.is_finite() {
        format!("{mean:.decimals$}")
    } else {
        format!("{mean:.decimals$} ± {se:.decimals$} ({min:.decimals$}–{max:.decimals$})")
    }
}

/// `sweep.png`: a table of every grid point, its settings, its finished runs and its
/// measurements.
fn write_table_png(
    case: &Path,
    points: &[Vec<String>],
    summaries: &[PointSummary],
    draws: usize,
    path: &Path,
) -> Result<()> {
    let mut header = vec![
        "point".to_string(),
        "settings".to_string(),
        "finished".to_string(),
    ];
    header.extend(TABLE_COLUMNS.iter().map(|(name, _)| name.to_string()));
    let rows: Vec<Vec<String>> = points
        .iter()
        .zip(summaries)
        .enumerate()
        .map(|(k, (point, s))| {
            let settings = if point.is_empty() {
                "the case as it is".to_string()
            } else {
                point.join(" ")
            };
            let mut row = vec![
                k.to_string(),
                settings,
                format!("{}/{}", s.finished, s.runs),
            ];
            for (stats, (_, decimals)) in s.stats.iter().zip(TABLE_COLUMNS) {
                row.push(table_cell(stats, s.runs, decimals));
            }
            row
        })
        .collect();
    let title = if draws > 1 {
        format!(
            "isph sweep of {}: {draws} draws a point, mean ± standard error (min–max) over the finished ones",
            case.display()
        )
    } else {
        format!("isph sweep of {}", case.display())
    };
    save_table_png(&title, &header, &rows, path)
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

    #[test]
    fn draws_step_the_cap_both_ways_and_print_short() {
        let factors: Vec<f64> = (0..5).map(draw_factor).collect();
        assert_eq!(factors, [1.0, 1.005, 0.995, 1.01, 0.99]);
        let sets: Vec<String> = (0..5).map(|d| drawn_dt_max(0.002, d)).collect();
        assert_eq!(
            sets,
            [
                "time.dt_max=0.002",
                "time.dt_max=0.00201",
                "time.dt_max=0.00199",
                "time.dt_max=0.00202",
                "time.dt_max=0.00198"
            ]
        );
    }

    #[test]
    fn statistics_skip_missing_values() {
        let [mean, sd, se, min, max] = statistics(&[1.0, f64::NAN, 3.0, 5.0]);
        assert_eq!((mean, sd, min, max), (3.0, 2.0, 1.0, 5.0));
        assert!((se - 2.0 / 3f64.sqrt()).abs() < 1e-15);
        let one = statistics(&[4.0]);
        assert_eq!((one[0], one[3], one[4]), (4.0, 4.0, 4.0));
        assert!(one[1].is_nan());
        assert!(statistics(&[f64::NAN]).iter().all(|x| x.is_nan()));
    }

    #[test]
    fn table_cells_show_one_run_or_the_draws_spread() {
        let rows = vec![
            // point, draw, finished, wall, impact, run-up, η, amplitude, entry, clumps
            vec![0.0, 0.0, 1.0, 9.0, 111.3, 652.0, 332.0, 433.0, 94.0, 721.0],
            vec![0.0, 1.0, 1.0, 9.0, 111.3, 587.0, 428.0, 432.0, 94.0, 645.0],
            vec![0.0, 2.0, 0.0, 9.0, 111.3, 20.0, 36.0, 446.0, 94.0, 20.0],
            vec![
                1.0,
                0.0,
                0.0,
                9.0,
                113.0,
                525.0,
                f64::NAN,
                379.0,
                90.0,
                600.0,
            ],
        ];
        let s = summarise(2, &rows);
        assert_eq!(
            (s[0].runs, s[0].finished, s[1].runs, s[1].finished),
            (3, 2, 1, 0)
        );
        // The run that stopped early is left out of the draws, kept where it is the only run.
        assert_eq!(table_cell(&s[0].stats[1], 3, 0), "620 ± 32 (587–652)");
        assert_eq!(table_cell(&s[1].stats[1], 1, 0), "525");
        assert_eq!(table_cell(&s[1].stats[2], 1, 0), "–");
        assert_eq!(
            table_cell(&s[0].stats[0], 3, 1),
            "111.3 ± 0.0 (111.3–111.3)"
        );
        let path = std::env::temp_dir().join(format!("isph-sweep-{}.png", std::process::id()));
        let points = vec![vec!["a=1".to_string()], vec!["a=2".to_string()]];
        write_table_png(Path::new("cases/x.toml"), &points, &s, 3, &path).unwrap();
        assert!(std::fs::metadata(&path).unwrap().len() > 1000);
        std::fs::remove_file(&path).unwrap();
    }
}
