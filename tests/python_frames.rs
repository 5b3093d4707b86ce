//! The frame scripts of `validation/` read isph's frames without VTK: `vtu_frames.py` decodes
//! the base64 arrays with numpy alone, and must give back exactly the values written. `.ci/run`
//! installs numpy and CI (CI=true) requires it; elsewhere a machine without it skips the test
//! with a note.

use std::process::Command;

use isph::output::write_particles;
use isph::particles::{Kind, NewParticle, Particles};
use isph::vector::Vector;

fn numpy_available() -> bool {
    let ok = Command::new("python3")
        .args(["-c", "import numpy"])
        .output()
        .is_ok_and(|o| o.status.success());
    if !ok && std::env::var("CI").is_ok() {
        panic!("`python3 -c \"import numpy\"` failed under CI: .ci/run must install it");
    }
    if !ok {
        eprintln!(
            "note: python3 `numpy` is not installed, so the frame scripts' reader is not tested"
        );
    }
    ok
}

/// Reads the frame with the scripts' numpy path and prints every array (`repr` of a float is
/// its shortest exact form, which Rust parses back to the same bits).
const READER: &str = r#"
import sys
sys.path.insert(0, "validation")
from vtu_frames import frame_arrays_numpy
a = frame_arrays_numpy(sys.argv[1], ["velocity", "pressure", "kind", "free_surface", "id"])
for name in ["position", "velocity", "pressure"]:
    print(name, " ".join(repr(float(x)) for x in a[name].ravel()))
for name in ["kind", "free_surface", "id"]:
    print(name, " ".join(str(int(x)) for x in a[name]))
"#;

#[test]
fn frame_scripts_decode_isph_frames_with_numpy_alone() {
    if !numpy_available() {
        return;
    }
    let mut p = Particles::<2>::default();
    let kinds = [Kind::Fluid, Kind::Wall, Kind::Dummy, Kind::Fluid];
    for (i, &kind) in kinds.iter().enumerate() {
        let x = i as f64;
        p.push(NewParticle {
            kind,
            phase: 0,
            position: Vector([0.1 * x, 1.0 / 3.0 + x]),
            velocity: Vector([x, -0.5 * x + 1e-7]),
            density: 1000.0,
            volume: 1e-4,
            viscosity: 1e-3,
            wall_body: 0,
            wall_normal: Vector::zero(),
            wall_point: Vector::zero(),
        });
        p.pressure[i] = 9810.0 * x + 0.1;
    }
    p.free_surface[3] = true;
    let path = std::env::temp_dir().join(format!("isph-numpy-frame-{}.vtu", std::process::id()));
    write_particles(&path, &p, &[]).unwrap();
    let out = Command::new("python3")
        .args(["-c", READER])
        .arg(&path)
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .expect("running python3");
    std::fs::remove_file(&path).unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = String::from_utf8(out.stdout).unwrap();
    let line = |name: &str| -> Vec<String> {
        let l = text
            .lines()
            .find(|l| l.split(' ').next() == Some(name))
            .unwrap_or_else(|| panic!("no {name} in {text}"));
        l.split(' ').skip(1).map(String::from).collect()
    };
    let floats =
        |name: &str| -> Vec<f64> { line(name).iter().map(|s| s.parse().unwrap()).collect() };
    let positions: Vec<f64> = p.position.iter().flat_map(|x| [x[0], x[1]]).collect();
    assert_eq!(floats("position"), positions);
    let velocity: Vec<f64> = p.velocity.iter().flat_map(|v| [v[0], v[1], 0.0]).collect();
    assert_eq!(floats("velocity"), velocity);
    assert_eq!(floats("pressure"), p.pressure);
    assert_eq!(line("kind"), ["0", "1", "2", "0"]);
    assert_eq!(line("free_surface"), ["0", "0", "0", "1"]);
    assert_eq!(line("id"), ["0", "1", "2", "3"]);
}
