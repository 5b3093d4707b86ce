//! Case files: reading (with `--set` overrides), checking, and building the initial state.

pub mod build;
pub mod defaults;
pub mod geometry;
pub mod materials;
pub mod overrides;
pub mod schema;
pub mod validate;

pub use build::{BuildReport, build};
pub use schema::Case;

use std::path::Path;

#[derive(Debug, thiserror::Error)]
pub enum CaseError {
    #[error("cannot read case file {path}: {cause}")]
    Io { path: String, cause: std::io::Error },
    #[error("{path}: TOML syntax error: {message}")]
    Syntax { path: String, message: String },
    #[error(transparent)]
    Override(#[from] overrides::OverrideError),
    #[error("{path}: key '{key}': {message}")]
    Schema {
        path: String,
        key: String,
        message: String,
    },
    #[error("{path}: invalid case:\n{}", .problems.iter().map(|p| format!("  - {p}")).collect::<Vec<_>>().join("\n"))]
    Invalid { path: String, problems: Vec<String> },
}

/// Parses case text, applies `--set` overrides and checks the values. (A case that `extends`
/// another needs its file: `load`.)
pub fn parse(text: &str, origin: &str, sets: &[String]) -> Result<Case, CaseError> {
    let tree = toml::Value::Table(parse_table(text, origin)?);
    finish(tree, text, origin, sets)
}

fn parse_table(text: &str, origin: &str) -> Result<toml::Table, CaseError> {
    text.parse()
        .map_err(|e: toml::de::Error| CaseError::Syntax {
            path: origin.into(),
            message: e.to_string(),
        })
}

/// Applies `--set` overrides to a case's TOML tree, reads it into a `Case` and checks the values;
/// `text` is the file the errors point into.
fn finish(
    mut value: toml::Value,
    text: &str,
    origin: &str,
    sets: &[String],
) -> Result<Case, CaseError> {
    for set in sets {
        overrides::apply(&mut value, set)?;
    }
    let case: Case = serde_path_to_error::deserialize(value).map_err(|e| {
        let key = e.path().to_string();
        // serde appends "in `path`"; the key is named separately.
        let message = e
            .into_inner()
            .to_string()
            .lines()
            .next()
            .unwrap_or_default()
            .to_string();
        let message = if key == EXTENDS {
            "a case that extends another is read from its file (`isph::case::load`)".to_string()
        } else {
            message
        };
        // Point at the line of the key in the original text where it can be found.
        let message = match line_of_key(text, &key) {
            Some(line) => format!("{message} (line {line})"),
            None => message,
        };
        CaseError::Schema {
            path: origin.into(),
            key,
            message,
        }
    })?;
    let problems = validate::check(&case);
    if !problems.is_empty() {
        return Err(CaseError::Invalid {
            path: origin.into(),
            problems,
        });
    }
    Ok(case)
}

/// The key by which a case file starts from another: `extends = "base.toml"`.
const EXTENDS: &str = "extends";
/// How many files deep `extends` may chain (a cycle stops here).
const MAX_EXTENDS_DEPTH: usize = 8;

/// The TOML tree of a case file with what it `extends` resolved: the base's tree (path relative
/// to this file), with every key this file sets applied to it as a `--set` would be. Tables are
/// walked into, so `wall.0.points = […]` replaces one wall's points and `time.end = 1` one
/// value; any other value, arrays of tables included, replaces the base's whole.
fn read_tree(path: &Path, depth: usize) -> Result<(toml::Value, String), CaseError> {
    let origin = path.display().to_string();
    let text = std::fs::read_to_string(path).map_err(|cause| CaseError::Io {
        path: origin.clone(),
        cause,
    })?;
    let mut table = parse_table(&text, &origin)?;
    let Some(base) = table.remove(EXTENDS) else {
        return Ok((toml::Value::Table(table), text));
    };
    let schema_error = |message: String| CaseError::Schema {
        path: origin.clone(),
        key: EXTENDS.into(),
        message,
    };
    let toml::Value::String(base) = base else {
        return Err(schema_error("expected the path of a case file".into()));
    };
    if depth >= MAX_EXTENDS_DEPTH {
        return Err(schema_error(format!(
            "more than {MAX_EXTENDS_DEPTH} files deep (does it extend itself?)"
        )));
    }
    let base_path = path.parent().unwrap_or(Path::new(".")).join(&base);
    let (mut tree, _) = read_tree(&base_path, depth + 1).map_err(|e| match e {
        CaseError::Io { path, cause } => schema_error(format!("cannot read {path}: {cause}")),
        other => other,
    })?;
    rebase_motion_files(
        &mut tree,
        Path::new(&base).parent().unwrap_or(Path::new("")),
    );
    let mut leaves = Vec::new();
    flatten("", table, &mut leaves);
    for (key, value) in leaves {
        overrides::assign(&mut tree, &key, value).map_err(|e| CaseError::Schema {
            path: origin.clone(),
            message: match &e {
                overrides::OverrideError::Index { index, len, .. } => {
                    format!("entry {index} is not in {base}, whose array has {len} entries")
                }
                overrides::OverrideError::NotContainer { segment, .. } => {
                    format!("'{segment}' is not a table or array in {base}")
                }
                overrides::OverrideError::Syntax(_) => e.to_string(),
            },
            key,
        })?;
    }
    Ok((tree, text))
}

/// Makes the walls' motion `file`s of a base's tree relative to the file that extends it (`load`
/// reads them relative to that file): `base_dir` is the base's folder as seen from there.
fn rebase_motion_files(tree: &mut toml::Value, base_dir: &Path) {
    let Some(walls) = tree.get_mut("wall").and_then(toml::Value::as_array_mut) else {
        return;
    };
    for wall in walls {
        if let Some(toml::Value::String(file)) =
            wall.get_mut("motion").and_then(|m| m.get_mut("file"))
        {
            *file = base_dir.join(file.as_str()).display().to_string();
        }
    }
}

/// The (dotted key, value) of every value in `table` that is not itself a table.
fn flatten(prefix: &str, table: toml::Table, out: &mut Vec<(String, toml::Value)>) {
    for (key, value) in table {
        let key = if prefix.is_empty() {
            key
        } else {
            format!("{prefix}.{key}")
        };
        match value {
            toml::Value::Table(t) => flatten(&key, t, out),
            other => out.push((key, other)),
        }
    }
}

/// Reads, overrides and checks a case file; tabulated wall motions given as a `file` are read
/// relative to the case file.
pub fn load(path: &Path, sets: &[String]) -> Result<Case, CaseError> {
    let (tree, text) = read_tree(path, 0)?;
    let mut case = finish(tree, &text, &path.display().to_string(), sets)?;
    let dir = path.parent().unwrap_or(Path::new("."));
    let origin = path.display().to_string();
    let mut problems = Vec::new();
    for (k, wall) in case.wall.iter_mut().enumerate() {
        if let Some(schema::MotionSpec::Table {
            times,
            speeds,
            file: Some(file),
            ..
        }) = &mut wall.motion
        {
            match read_speed_table(&dir.join(file.as_str())) {
                Ok((t, v)) => (*times, *speeds) = (t, v),
                Err(e) => problems.push(format!("wall.{k}.motion.file = '{file}': {e}")),
            }
        }
    }
    problems.extend(validate::check(&case));
    if !problems.is_empty() {
        return Err(CaseError::Invalid {
            path: origin,
            problems,
        });
    }
    Ok(case)
}

/// (time, speed) rows of a CSV with one header row.
fn read_speed_table(path: &Path) -> Result<(Vec<f64>, Vec<f64>), String> {
    let text = std::fs::read_to_string(path).map_err(|e| e.to_string())?;
    let (mut times, mut speeds) = (Vec::new(), Vec::new());
    for (n, line) in text.lines().enumerate().skip(1) {
        if line.trim().is_empty() {
            continue;
        }
        let fields: Vec<&str> = line.split(',').map(str::trim).collect();
        let parse = |s: &str| {
            s.parse::<f64>()
                .map_err(|_| format!("line {}: '{s}' is not a number", n + 1))
        };
        if fields.len() < 2 {
            return Err(format!("line {}: expected time_s,speed_m_s", n + 1));
        }
        times.push(parse(fields[0])?);
        speeds.push(parse(fields[1])?);
    }
    Ok((times, speeds))
}

/// Line number (1-based) where the last segment of a dotted key is assigned, if unique enough.
fn line_of_key(text: &str, key: &str) -> Option<usize> {
    let last = key
        .rsplit('.')
        .find(|s| s.parse::<usize>().is_err() && !s.is_empty() && *s != "?")?;
    let last = last.trim_matches(|c| c == '[' || c == ']');
    text.lines()
        .position(|l| {
            let t = l.trim_start();
            t.starts_with(last) && t[last.len()..].trim_start().starts_with('=')
        })
        .map(|n| n + 1)
}
