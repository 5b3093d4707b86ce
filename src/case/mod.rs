//! Case files: reading (with `--set` overrides), checking, and building the initial state.

pub mod build;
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
    #[error("cannot read case file {path}: {source}")]
    Io {
        path: String,
        source: std::io::Error,
    },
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

/// Reads, overrides and checks a case file.
pub fn load(path: &Path, sets: &[String]) -> Result<Case, CaseError> {
    let text = std::fs::read_to_string(path).map_err(|source| CaseError::Io {
        path: path.display().to_string(),
        source,
    })?;
    parse(&text, &path.display().to_string(), sets)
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
