//! `--set dotted.path=value` overrides, applied to the parsed TOML tree before it is read into
//! the case, so every key of a case is reachable and checked exactly like the file itself.

use toml::Value;

#[derive(Debug, thiserror::Error, PartialEq)]
pub enum OverrideError {
    #[error("--set '{0}': expected key=value")]
    Syntax(String),
    #[error("--set '{set}': '{segment}' is not a table or array in the case")]
    NotContainer { set: String, segment: String },
    #[error("--set '{set}': index {index} is out of range (the array has {len} entries)")]
    Index {
        set: String,
        index: usize,
        len: usize,
    },
}

/// Parses the right-hand side as a TOML value (number, bool, array, inline table, quoted
/// string); anything else is taken as a bare string.
fn parse_value(text: &str) -> Value {
    let doc = format!("v = {text}");
    match doc.parse::<toml::Table>() {
        Ok(mut t) => t
            .remove("v")
            .unwrap_or_else(|| Value::String(text.to_string())),
        Err(_) => Value::String(text.to_string()),
    }
}

/// Applies one `path=value` to `root`. Missing table keys are created (the case reader then
/// rejects any that are not part of the format); array entries are addressed by index.
pub fn apply(root: &mut Value, set: &str) -> Result<(), OverrideError> {
    let (path, value) = set
        .split_once('=')
        .ok_or_else(|| OverrideError::Syntax(set.to_string()))?;
    let path = path.trim();
    if path.is_empty() {
        return Err(OverrideError::Syntax(set.to_string()));
    }
    assign(root, path, parse_value(value.trim())).map_err(|e| e.named(set))
}

/// Sets the dotted `path` of `root` to `value`, as `apply` does; the errors name the path.
pub fn assign(root: &mut Value, path: &str, value: Value) -> Result<(), OverrideError> {
    let segments: Vec<&str> = path.split('.').collect();
    let mut node = root;
    for (depth, segment) in segments.iter().enumerate() {
        let last = depth + 1 == segments.len();
        node = match node {
            Value::Table(t) => {
                if last {
                    t.insert(segment.to_string(), value);
                    return Ok(());
                }
                t.entry(segment.to_string())
                    .or_insert_with(|| Value::Table(toml::Table::new()))
            }
            Value::Array(a) => {
                let index: usize = segment.parse().map_err(|_| OverrideError::NotContainer {
                    set: path.to_string(),
                    segment: segment.to_string(),
                })?;
                let len = a.len();
                let slot = a.get_mut(index).ok_or(OverrideError::Index {
                    set: path.to_string(),
                    index,
                    len,
                })?;
                if last {
                    *slot = value;
                    return Ok(());
                }
                slot
            }
            _ => {
                return Err(OverrideError::NotContainer {
                    set: path.to_string(),
                    segment: segment.to_string(),
                });
            }
        };
    }
    Ok(())
}

impl OverrideError {
    /// The same error, naming `set` (the whole `--set` argument) instead of its path.
    fn named(self, set: &str) -> Self {
        match self {
            OverrideError::Syntax(_) => OverrideError::Syntax(set.to_string()),
            OverrideError::NotContainer { segment, .. } => OverrideError::NotContainer {
                set: set.to_string(),
                segment,
            },
            OverrideError::Index { index, len, .. } => OverrideError::Index {
                set: set.to_string(),
                index,
                len,
            },
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sets_nested_values_and_array_entries() {
        let mut v: Value = "[time]\nend = 1.0\n[[probe]]\nname = 'a'\nx = 1.0\n"
            .parse::<toml::Table>()
            .unwrap()
            .into();
        apply(&mut v, "time.end=0.5").unwrap();
        apply(&mut v, "probe.0.x = 2").unwrap();
        apply(&mut v, "probe.0.name=gauge").unwrap();
        apply(&mut v, "physics.gravity=[0.0, -1.0]").unwrap();
        assert_eq!(v["time"]["end"].as_float(), Some(0.5));
        assert_eq!(v["probe"][0]["x"].as_integer(), Some(2));
        assert_eq!(v["probe"][0]["name"].as_str(), Some("gauge"));
        assert_eq!(v["physics"]["gravity"][1].as_float(), Some(-1.0));
        assert!(matches!(
            apply(&mut v, "probe.3.x=1"),
            Err(OverrideError::Index { .. })
        ));
        assert!(matches!(
            apply(&mut v, "time.end.x=1"),
            Err(OverrideError::NotContainer { .. })
        ));
        assert!(matches!(
            apply(&mut v, "novalue"),
            Err(OverrideError::Syntax(_))
        ));
    }
}
