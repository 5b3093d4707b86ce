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

/// Parses case text, applies `--set` overrides and checks the values.
pub fn parse(text: &str, origin: &str, sets: &[String]) -> Result<Case, CaseError> {
    let table: toml::Table = text
        .parse()
        .map_err(|e: toml::de::Error| CaseError::Syntax {
            path: origin.into(),
            message: e.to_string(),
        })?;
    let mut value = toml::Value::Table(table);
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

/// Reads, overrides and checks a case file; tabulated wall motions given as a `file` are read
/// relative to the case file.
pub fn load(path: &Path, sets: &[String]) -> Result<Case, CaseError> {
    let text = std::fs::read_to_string(path).map_err(|cause| CaseError::Io {
        path: path.display().to_string(),
        cause,
    })?;
    let mut case = parse(&text, &path.display().to_string(), sets)?;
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
