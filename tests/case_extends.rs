//! A case file that `extends` another: the base's keys with the file's own applied to them, and
//! clear refusals for a missing base, an entry the base does not have, and a cycle.

use isph::case::{self, CaseError};
use std::path::{Path, PathBuf};

fn temp_dir(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("isph-extends-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

const BASE: &str = r#"
name = "base"
[particles]
dx = 0.1
[time]
end = 1.0
[[fluid]]
material = "water"
shape = "rectangle"
min = [0.0, 0.0]
max = [1.0, 0.5]
[[wall]]
name = "tank"
points = [[0.0, 1.0], [0.0, 0.0], [2.0, 0.0], [2.0, 1.0]]
fluid_side = "left"
[materials.water]
density = 1000.0
viscosity = 1.0e-3
"#;

#[test]
fn a_derived_case_changes_only_the_keys_it_sets() {
    let dir = temp_dir("keys");
    std::fs::write(dir.join("base.toml"), BASE).unwrap();
    std::fs::write(
        dir.join("derived.toml"),
        "extends = \"base.toml\"\nname = \"derived\"\ntime.end = 2.5\n\
         wall.0.points = [[0.0, 1.0], [0.0, 0.0], [3.0, 0.0], [3.0, 1.0]]\n",
    )
    .unwrap();
    let base = case::load(&dir.join("base.toml"), &[]).unwrap();
    let derived = case::load(&dir.join("derived.toml"), &[]).unwrap();
    assert_eq!(derived.name, "derived");
    assert_eq!(derived.time.end, 2.5);
    assert_eq!(derived.wall[0].points[2], [3.0, 0.0]);
    assert_eq!(
        derived.wall[0].name, "tank",
        "the rest of the wall is the base's"
    );
    assert_eq!(derived.fluid.len(), base.fluid.len());
    assert_eq!(derived.particles.dx, base.particles.dx);
    // `--set` still applies, after the file's own keys.
    let set = case::load(&dir.join("derived.toml"), &["time.end=3".into()]).unwrap();
    assert_eq!(set.time.end, 3.0);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_base_reads_its_motion_file_from_its_own_folder() {
    let dir = temp_dir("motion");
    std::fs::create_dir_all(dir.join("base")).unwrap();
    let with_motion = BASE.replace(
        "fluid_side = \"left\"\n",
        "fluid_side = \"left\"\nmotion = { kind = \"table\", direction = [1.0, 0.0], file = \"speed.csv\" }\n",
    );
    assert_ne!(with_motion, BASE);
    std::fs::write(dir.join("base/base.toml"), with_motion).unwrap();
    std::fs::write(dir.join("base/speed.csv"), "time_s,speed_m_s\n0,0\n1,0.5\n").unwrap();
    std::fs::write(dir.join("derived.toml"), "extends = \"base/base.toml\"\n").unwrap();
    let c = case::load(&dir.join("derived.toml"), &[]).unwrap();
    let json = json(&c.wall[0]);
    assert_eq!(json["motion"]["speeds"][1], 0.5, "{json}");
    let _ = std::fs::remove_dir_all(&dir);
}

fn load_error(dir: &Path, derived: &str) -> String {
    std::fs::write(dir.join("derived.toml"), derived).unwrap();
    let e: CaseError = case::load(&dir.join("derived.toml"), &[]).unwrap_err();
    e.to_string()
}

#[test]
fn a_bad_extends_is_refused_with_its_reason() {
    let dir = temp_dir("refusals");
    std::fs::write(dir.join("base.toml"), BASE).unwrap();
    let e = load_error(&dir, "extends = \"missing.toml\"\n");
    assert!(
        e.contains("derived.toml") && e.contains("extends") && e.contains("missing.toml"),
        "{e}"
    );
    let e = load_error(&dir, "extends = \"base.toml\"\nwall.3.points = []\n");
    assert!(
        e.contains("derived.toml") && e.contains("wall.3.points") && e.contains("1 entries"),
        "{e}"
    );
    let e = load_error(&dir, "extends = \"base.toml\"\nname.first = \"x\"\n");
    assert!(e.contains("'first' is not a table or array"), "{e}");
    let e = load_error(&dir, "extends = 3\n");
    assert!(e.contains("expected the path of a case file"), "{e}");
    let e = load_error(&dir, "extends = \"derived.toml\"\n");
    assert!(e.contains("files deep"), "{e}");
    // From text alone the base cannot be found.
    let e = case::parse("extends = \"base.toml\"\n", "text", &[]).unwrap_err();
    assert!(e.to_string().contains("read from its file"), "{e}");
    let _ = std::fs::remove_dir_all(&dir);
}

fn json<T: serde::Serialize>(value: &T) -> serde_json::Value {
    serde_json::to_value(value).unwrap()
}

/// The Lituya experiment's layout B moves the headland 240 m (field) away and nothing else.
#[test]
fn the_flat_bed_lituya_case_moves_the_headland_only() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let a = case::load(&root.join("cases/lituya_bay.toml"), &[]).unwrap();
    let b = case::load(&root.join("cases/lituya_bay_flat_bed.toml"), &[]).unwrap();
    let shift = 240.0 / 675.0;
    let (wa, wb) = (&a.wall[0].points, &b.wall[0].points);
    assert_eq!(wa.len(), wb.len());
    for (pa, pb) in wa.iter().zip(wb) {
        // The slide side stays; every point of the headland side moves by the shift.
        let moved = pb[0] - pa[0];
        assert!(
            moved.abs() < 1e-6 || (moved - shift).abs() < 1e-6,
            "{pa:?} → {pb:?}"
        );
        assert_eq!(pa[1], pb[1]);
    }
    assert!((wb[4][0] * 675.0 - 1462.0).abs() < 1e-3, "toe at 1462 m");
    assert!((wb[5][0] * 675.0 - 2584.0).abs() < 1e-3, "crest at 2584 m");
    let (ja, jb) = (json(&a), json(&b));
    let tail = |v: &serde_json::Value, key: &str| v[key].as_array().unwrap()[1..].to_vec();
    assert_eq!(
        tail(&ja, "wall"),
        tail(&jb, "wall"),
        "piston and lid unchanged"
    );
    assert_eq!(
        tail(&ja, "fluid"),
        tail(&jb, "fluid"),
        "the slide unchanged"
    );
    let changed: Vec<&str> = (0..a.probe.len())
        .filter(|&k| ja["probe"][k] != jb["probe"][k])
        .map(|k| a.probe[k].name())
        .collect();
    assert_eq!(changed, ["runup", "runup_clumps", "max_amplitude"]);
    let top: Vec<&String> = ja
        .as_object()
        .unwrap()
        .keys()
        .filter(|k| ja[k.as_str()] != jb[k.as_str()])
        .collect();
    assert_eq!(
        top,
        ["description", "domain", "fluid", "name", "probe", "wall"],
        "what the derived case changes"
    );
    let (na, nb) = (case::build(&a).unwrap().1, case::build(&b).unwrap().1);
    let extra = nb.fluid as f64 - na.fluid as f64;
    // 240 m × 122 m of water at 6 m spacing, less the lattice's bed row.
    assert!((extra - 240.0 * 122.0 / 36.0).abs() < 40.0, "{extra}");
}
