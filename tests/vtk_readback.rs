//! Reads our .vtu back with VTK itself (Python `vtk`), since a hand-rolled decoder would only
//! confirm our own reading of the format. `.ci/run` installs VTK and CI (CI=true) requires it;
//! elsewhere a machine without it skips these tests with a note (`pip install vtk` to run them).
//! The frame scripts of `validation/` also read frames without VTK (`vtu_frames.py` decodes the
//! base64 arrays with numpy alone), and must give back exactly the values written; numpy is
//! required under CI likewise.

use std::path::{Path, PathBuf};
use std::process::Command;

use isph::output::{Field, FieldData, PvdWriter, write_particles};
use isph::particles::{Kind, NewParticle, Particles};
use isph::vector::Vector;

fn scratch_dir(tag: &str) -> PathBuf {
    let nanos = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .unwrap()
        .as_nanos();
    let dir = std::env::temp_dir().join(format!("isph-{tag}-{}-{nanos}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// True when VTK is usable; panics with install advice unless the skip variable is set.
fn vtk_available() -> bool {
    let ok = Command::new("python3")
        .args(["-c", "import vtk"])
        .output()
        .map(|o| o.status.success())
        .unwrap_or(false);
    if ok {
        return true;
    }
    if std::env::var("CI").is_err() {
        eprintln!(
            "note: python3 `vtk` is not installed, so the VTK read-back is skipped (pip install vtk)"
        );
        return false;
    }
    panic!(
        "`python3 -c \"import vtk\"` failed under CI: .ci/run must install it (pip install vtk)"
    );
}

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
const NUMPY_READER: &str = r#"
import sys
sys.path.insert(0, "validation")
from vtu_frames import frame_arrays_numpy
a = frame_arrays_numpy(sys.argv[1], ["velocity", "pressure", "kind", "free_surface", "id"])
for name in ["position", "velocity", "pressure"]:
    print(name, " ".join(repr(float(x)) for x in a[name].ravel()))
for name in ["kind", "free_surface", "id"]:
    print(name, " ".join(str(int(x)) for x in a[name]))
"#;

const READER: &str = r#"
import json, sys, vtk
r = vtk.vtkXMLUnstructuredGridReader()
r.SetFileName(sys.argv[1])
r.Update()
g = r.GetOutput()
pd = g.GetPointData()
def arr(name):
    a = pd.GetArray(name)
    if a is None:
        sys.exit("missing array " + name)
    return [list(a.GetTuple(i)) for i in range(a.GetNumberOfTuples())], a.GetNumberOfComponents(), a.GetDataTypeAsString()
out = {"points": g.GetNumberOfPoints(), "cells": g.GetNumberOfCells(),
       "cell_types": [g.GetCellType(i) for i in range(g.GetNumberOfCells())],
       "coords": [list(g.GetPoint(i)) for i in range(g.GetNumberOfPoints())]}
for i in range(pd.GetNumberOfArrays()):
    n = pd.GetArrayName(i)
    out[n] = arr(n)
out["names"] = [pd.GetArrayName(i) for i in range(pd.GetNumberOfArrays())]
print(json.dumps(out))
"#;

fn build_particles() -> Particles<2> {
    let mut p = Particles::<2>::default();
    let kinds = [
        Kind::Fluid,
        Kind::Fluid,
        Kind::Wall,
        Kind::Dummy,
        Kind::Fluid,
    ];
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
    p.free_surface[4] = true;
    p
}

fn read_back(path: &Path) -> serde_json::Value {
    let out = Command::new("python3")
        .args(["-c", READER])
        .arg(path)
        .output()
        .expect("running python3");
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "VTK reader script failed: {stderr}");
    // VTK reports parse problems on stderr without failing ("ERROR:" or loguru's "ERR|").
    assert!(!stderr.contains("ERR"), "VTK reported errors: {stderr}");
    serde_json::from_str(&String::from_utf8(out.stdout).unwrap()).unwrap()
}

/// Close to the last bit: serde_json's default float parsing may be one ulp off.
fn assert_close(got: &serde_json::Value, want: f64) {
    let got = got.as_f64().unwrap();
    assert!(
        (got - want).abs() <= 1e-15 * want.abs().max(1e-300),
        "{got} != {want}"
    );
}

#[test]
fn vtu_reads_back_in_vtk() {
    if !vtk_available() {
        return;
    }
    let dir = scratch_dir("vtk-readback");
    let path = dir.join("frame_0000.vtu");
    let p = build_particles();
    let extra: Vec<f64> = (0..p.len()).map(|i| -(i as f64)).collect();
    write_particles(
        &path,
        &p,
        &[Field {
            name: "extra",
            data: FieldData::Scalar(&extra),
        }],
    )
    .unwrap();
    let v = read_back(&path);
    std::fs::remove_dir_all(&dir).unwrap();

    let n = p.len();
    let names = [
        "velocity",
        "pressure",
        "density",
        "kind",
        "phase",
        "free_surface",
        "div_position",
        "id",
        "smoothed_density",
        "strain_rate",
        "vorticity",
        "viscosity",
        "saturation_time",
        "turbulent_energy",
        "dissipation",
        "eddy_viscosity",
        "wall_y_plus",
        "extra",
    ];
    assert_eq!(v["names"], serde_json::json!(names));
    assert_eq!(v["points"], n);
    assert_eq!(v["cells"], n);
    assert!(v["cell_types"].as_array().unwrap().iter().all(|t| t == 1));
    for i in 0..n {
        let xyz = v["coords"][i].as_array().unwrap();
        assert_close(&xyz[0], p.position[i][0]);
        assert_close(&xyz[1], p.position[i][1]);
        assert_close(&xyz[2], 0.0);
    }

    let (pressure, comps, ty) = (&v["pressure"][0], &v["pressure"][1], &v["pressure"][2]);
    assert_eq!((comps, ty.as_str().unwrap()), (&1.into(), "double"));
    for i in 0..n {
        assert_close(&pressure[i][0], p.pressure[i]);
    }

    let (velocity, comps) = (&v["velocity"][0], &v["velocity"][1]);
    assert_eq!(comps, 3);
    for i in 0..n {
        assert_close(&velocity[i][0], p.velocity[i][0]);
        assert_close(&velocity[i][1], p.velocity[i][1]);
        assert_close(&velocity[i][2], 0.0);
    }

    assert_eq!(v["kind"][2], "int");
    let kinds: Vec<i64> = (0..n)
        .map(|i| v["kind"][0][i][0].as_f64().unwrap() as i64)
        .collect();
    assert_eq!(kinds, [0, 0, 1, 2, 0]);
    let fs: Vec<i64> = (0..n)
        .map(|i| v["free_surface"][0][i][0].as_f64().unwrap() as i64)
        .collect();
    assert_eq!(fs, [0, 0, 0, 0, 1]);
    for i in 0..n {
        assert_close(&v["id"][0][i][0], i as f64);
        assert_close(&v["extra"][0][i][0], extra[i]);
    }
}

#[test]
fn frame_scripts_decode_isph_frames_with_numpy_alone() {
    if !numpy_available() {
        return;
    }
    let p = build_particles();
    let dir = scratch_dir("numpy-frame");
    let path = dir.join("frame_0000.vtu");
    write_particles(&path, &p, &[]).unwrap();
    let out = Command::new("python3")
        .args(["-c", NUMPY_READER])
        .arg(&path)
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .expect("running python3");
    std::fs::remove_dir_all(&dir).unwrap();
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
    assert_eq!(line("kind"), ["0", "0", "1", "2", "0"]);
    assert_eq!(line("free_surface"), ["0", "0", "0", "0", "1"]);
    assert_eq!(line("id"), ["0", "1", "2", "3", "4"]);
}

#[test]
fn pvd_lists_every_frame() {
    let dir = scratch_dir("pvd");
    let path = dir.join("run.pvd");
    let mut pvd = PvdWriter::new(&path);
    let times = [0.0, 0.05, 0.1];
    for (k, &t) in times.iter().enumerate() {
        pvd.add(t, format!("frames/frame_{k:04}.vtu")).unwrap();
        // Valid after every add, not only at the end.
        let text = std::fs::read_to_string(&path).unwrap();
        assert!(text.starts_with("<?xml version=\"1.0\"?>"));
        assert!(text.contains("<VTKFile type=\"Collection\""));
        assert!(text.trim_end().ends_with("</VTKFile>"));
        assert_eq!(text.matches("<DataSet ").count(), k + 1);
        assert_eq!(text.matches("<Collection>").count(), 1);
        assert_eq!(text.matches("</Collection>").count(), 1);
    }
    let text = std::fs::read_to_string(&path).unwrap();
    std::fs::remove_dir_all(&dir).unwrap();
    let sets: Vec<&str> = text
        .lines()
        .map(str::trim)
        .filter(|l| l.starts_with("<DataSet "))
        .collect();
    for (k, (line, &t)) in sets.iter().zip(&times).enumerate() {
        assert!(line.ends_with("/>"), "{line}");
        assert!(
            line.contains(&format!("file=\"frames/frame_{k:04}.vtu\"")),
            "{line}"
        );
        let start = line.find("timestep=\"").unwrap() + 10;
        let end = start + line[start..].find('"').unwrap();
        assert_eq!(line[start..end].parse::<f64>().unwrap(), t);
    }
}

#[test]
fn pvd_and_frames_load_in_vtk() {
    if !vtk_available() {
        return;
    }
    let dir = scratch_dir("pvd-vtk");
    let p = build_particles();
    let mut pvd = PvdWriter::new(dir.join("run.pvd"));
    std::fs::create_dir_all(dir.join("frames")).unwrap();
    for k in 0..2 {
        let rel = format!("frames/f_{k}.vtu");
        write_particles(&dir.join(&rel), &p, &[]).unwrap();
        pvd.add(k as f64 * 0.5, rel).unwrap();
    }
    // The .pvd must be plain XML that VTK's generic XML parser accepts.
    let script = r#"
import sys, vtk
x = vtk.vtkXMLDataParser()
x.SetFileName(sys.argv[1])
if not x.Parse():
    sys.exit("parse failed")
c = x.GetRootElement().FindNestedElementWithName("Collection")
for i in range(c.GetNumberOfNestedElements()):
    e = c.GetNestedElement(i)
    print(e.GetName(), e.GetAttribute("timestep"), e.GetAttribute("file"))
"#;
    let out = Command::new("python3")
        .args(["-c", script])
        .arg(dir.join("run.pvd"))
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout).into_owned();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success() && !stderr.contains("ERR"), "{stderr}");
    let lines: Vec<&str> = stdout.lines().collect();
    assert_eq!(
        lines,
        ["DataSet 0e0 frames/f_0.vtu", "DataSet 5e-1 frames/f_1.vtu"]
    );
    for k in 0..2 {
        let v = read_back(&dir.join(format!("frames/f_{k}.vtu")));
        assert_eq!(v["points"], p.len());
    }
    std::fs::remove_dir_all(&dir).unwrap();
}
