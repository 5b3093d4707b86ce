//! Property tests of the case reader and builder: every shipped case, damaged at random (cut,
//! bytes deleted, tokens inserted, numbers replaced by hostile values, lines swapped) or given a
//! random `--set` on any of its keys, must be read and built without a panic, and every refusal
//! must say something. The counts are in docs/reliability.md.

use isph::case::{self, Case};
use proptest::prelude::*;
use std::panic::{AssertUnwindSafe, catch_unwind};
use std::path::Path;

fn case_texts() -> Vec<String> {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let mut texts = Vec::new();
    for dir in ["cases", "tests/cases"] {
        let mut paths: Vec<_> = std::fs::read_dir(root.join(dir))
            .unwrap()
            .map(|e| e.unwrap().path())
            .filter(|p| p.extension().is_some_and(|e| e == "toml"))
            .collect();
        paths.sort();
        // A case that `extends` another needs its file to be read (`tests/case_extends.rs`);
        // as text alone every mutant of it would only be refused for that.
        texts.extend(
            paths
                .iter()
                .map(|p| std::fs::read_to_string(p).unwrap())
                .filter(|t| !t.lines().any(|l| l.starts_with("extends"))),
        );
    }
    texts
}

/// Whether a case is small enough to build in a test: the few mutants that ask for millions of
/// particles are valid, only slow (the builder's own limit is tested below).
fn small_enough(c: &Case) -> bool {
    case::build::particle_estimate(c, c.particles.dx).is_ok_and(|n| n < 3e5)
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Outcome {
    RefusedReading,
    RefusedBuilding,
    Built,
    TooLargeToBuildHere,
}

/// Reads and builds `text` with `sets`; panics only if the code under test panicked.
fn read_and_build(text: &str, sets: &[String]) -> Outcome {
    let outcome = catch_unwind(AssertUnwindSafe(|| {
        match case::parse(text, "fuzz.toml", sets) {
            Ok(c) if !small_enough(&c) => Outcome::TooLargeToBuildHere,
            Ok(c) => match case::build(&c) {
                Ok(_) => Outcome::Built,
                Err(e) => {
                    assert!(!e.trim().is_empty(), "an empty build error");
                    Outcome::RefusedBuilding
                }
            },
            Err(e) => {
                assert!(!e.to_string().trim().is_empty(), "an empty case error");
                Outcome::RefusedReading
            }
        }
    }));
    match outcome {
        Ok(o) => o,
        Err(_) => panic!("panicked on sets {sets:?} and text:\n{text}"),
    }
}

const TOKENS: [&str; 16] = [
    "=",
    "[",
    "]]",
    "\"",
    "\n[x]\n",
    "-1",
    "1e309",
    "nan",
    "inf",
    "0",
    "\n[[wall]]\n",
    "{",
    ",",
    "é",
    "\u{0}",
    "\n[[fluid]]\nshape = \"polygon\"\n",
];
const VALUES: [&str; 14] = [
    "-1",
    "0",
    "1e-30",
    "1e30",
    "nan",
    "-inf",
    "3.5",
    "\"text\"",
    "true",
    "[]",
    "[1.0]",
    "[0.0, 0.0, 0.0]",
    "{ kind = \"uniform\" }",
    "-0.0",
];

/// Byte offset on a char boundary at fraction `f` of the text.
fn offset(text: &str, f: f64) -> usize {
    let mut at = ((text.len() as f64) * f) as usize;
    while !text.is_char_boundary(at) {
        at -= 1;
    }
    at
}

fn mutate(text: &str, kind: u8, f: f64, pick: usize, len: usize) -> String {
    let at = offset(text, f);
    match kind % 5 {
        0 => text[..at].to_string(),
        1 => {
            let end = offset(text, (f + len as f64 / 2000.0).min(1.0));
            format!("{}{}", &text[..at], &text[end..])
        }
        2 => format!(
            "{}{}{}",
            &text[..at],
            TOKENS[pick % TOKENS.len()],
            &text[at..]
        ),
        3 => {
            // Replace the number nearest after `at` with a hostile value.
            let bytes = text.as_bytes();
            let start = (at..text.len())
                .find(|&i| bytes[i].is_ascii_digit() && (i == 0 || bytes[i - 1] == b' '))
                .unwrap_or(at);
            let end = (start..text.len())
                .find(|&i| !(bytes[i].is_ascii_alphanumeric() || b".-+".contains(&bytes[i])))
                .unwrap_or(text.len());
            format!(
                "{}{}{}",
                &text[..start],
                VALUES[pick % VALUES.len()],
                &text[end..]
            )
        }
        _ => {
            let mut lines: Vec<&str> = text.lines().collect();
            let (a, b) = (pick % lines.len(), (pick / 7 + len) % lines.len());
            lines.swap(a, b);
            lines.join("\n")
        }
    }
}

/// Every dotted key path of a TOML value (array entries by index).
fn paths(value: &toml::Value, prefix: &str, out: &mut Vec<String>) {
    match value {
        toml::Value::Table(t) => {
            for (k, v) in t {
                let p = if prefix.is_empty() {
                    k.clone()
                } else {
                    format!("{prefix}.{k}")
                };
                out.push(p.clone());
                paths(v, &p, out);
            }
        }
        toml::Value::Array(a) => {
            for (i, v) in a.iter().enumerate() {
                let p = format!("{prefix}.{i}");
                out.push(p.clone());
                paths(v, &p, out);
            }
        }
        _ => {}
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 400, failure_persistence: None, ..ProptestConfig::default() })]

    #[test]
    fn damaged_case_files_are_refused_or_built_never_a_panic(
        which in 0usize..64, kind in 0u8..5, f in 0.0f64..1.0, pick in 0usize..1000, len in 1usize..200,
    ) {
        let texts = case_texts();
        let text = &texts[which % texts.len()];
        read_and_build(&mutate(text, kind, f, pick, len), &[]);
    }

    #[test]
    fn random_set_values_on_any_key_are_refused_or_built_never_a_panic(
        which in 0usize..64, key in 0usize..10_000, value in 0usize..1000, extra in "[a-z_]{1,8}",
    ) {
        let texts = case_texts();
        let text = &texts[which % texts.len()];
        let mut keys = Vec::new();
        paths(&toml::Value::Table(text.parse().unwrap()), "", &mut keys);
        let key = &keys[key % keys.len()];
        // The key itself, or a key one level below it that the format does not have.
        let key = if value % 5 == 0 { format!("{key}.{extra}") } else { key.clone() };
        read_and_build(text, &[format!("{key}={}", VALUES[value % VALUES.len()])]);
    }
}

/// A fixed sweep of both mutation families, counted, so that the property tests above are seen
/// to reach the builder and its refusals, not only the TOML parser.
#[test]
fn the_mutations_reach_every_outcome() {
    let texts = case_texts();
    let mut seed: u64 = 0x2545_f491_4f6c_dd1d;
    let mut next = || {
        seed ^= seed << 13;
        seed ^= seed >> 7;
        seed ^= seed << 17;
        seed
    };
    let mut counts = std::collections::BTreeMap::new();
    for _ in 0..1000 {
        let text = &texts[next() as usize % texts.len()];
        let f = (next() % 10_000) as f64 / 10_000.0;
        let mutated = mutate(
            text,
            next() as u8,
            f,
            next() as usize,
            next() as usize % 200 + 1,
        );
        *counts
            .entry(format!("text {:?}", read_and_build(&mutated, &[])))
            .or_insert(0) += 1;
        let mut keys = Vec::new();
        paths(&toml::Value::Table(text.parse().unwrap()), "", &mut keys);
        let key = &keys[next() as usize % keys.len()];
        let set = format!("{key}={}", VALUES[next() as usize % VALUES.len()]);
        *counts
            .entry(format!("set {:?}", read_and_build(text, &[set])))
            .or_insert(0) += 1;
    }
    println!("{counts:#?}");
    for family in ["text", "set"] {
        for o in ["RefusedReading", "RefusedBuilding", "Built"] {
            let n = counts.get(&format!("{family} {o}")).copied().unwrap_or(0);
            assert!(n > 0, "no {family} mutation ended {o}: {counts:?}");
        }
    }
}

#[test]
fn a_mistyped_spacing_is_refused_before_any_allocation() {
    let texts = case_texts();
    let c = case::parse(&texts[0], "first.toml", &["particles.dx=1e-9".into()]).unwrap();
    let e = case::build(&c).unwrap_err();
    assert!(e.contains("particles.dx") && e.contains("mistyped"), "{e}");
}
