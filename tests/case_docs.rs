//! Every key a case file can hold is described in docs/case-format.md: each shipped case is read
//! (so defaults are filled in), written back out with every field, and each key name looked up
//! in the document.

use isph::case;
use std::collections::BTreeSet;
use std::path::Path;

fn keys(value: &toml::Value, out: &mut BTreeSet<String>) {
    match value {
        toml::Value::Table(t) => {
            for (k, v) in t {
                out.insert(k.clone());
                keys(v, out);
            }
        }
        toml::Value::Array(a) => a.iter().for_each(|v| keys(v, out)),
        _ => {}
    }
}

#[test]
fn every_case_key_is_documented() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let doc = std::fs::read_to_string(root.join("docs/case-format.md")).unwrap();
    let mut all = BTreeSet::new();
    for entry in std::fs::read_dir(root.join("cases")).unwrap() {
        let path = entry.unwrap().path();
        if path.extension().is_some_and(|e| e == "toml") {
            let c = case::load(&path, &[]).unwrap();
            let value = toml::Value::try_from(&c).unwrap();
            keys(&value, &mut all);
        }
    }
    // Values of `kind` tags and material names are data, not keys.
    let materials: BTreeSet<&str> = [
        "water",
        "fluid",
        "lower",
        "upper",
        "heavy",
        "block",
        "slurry",
        "landslide",
    ]
    .into_iter()
    .collect();
    let missing: Vec<&String> = all
        .iter()
        .filter(|k| !materials.contains(k.as_str()))
        .filter(|k| !doc.contains(&format!("`{k}`")) && !doc.contains(&format!("[{k}]")))
        .collect();
    assert!(
        missing.is_empty(),
        "keys missing from docs/case-format.md: {missing:?}"
    );
    assert!(all.len() > 60, "only {} keys seen", all.len());
}
