//! The Lituya Bay measurements: the probes on shapes whose answers are known, and the field
//! case run coarse through the impact into a report.

use isph::case;
use isph::probes::measure::{Body, body_motion, highest_connected, layer_thickness, main_body};
use isph::report::timeline::{AFTER_IMPACT, Table};
use isph::run::{RunOptions, run};
use isph::vector::Vector;
use std::path::Path;

const SHAPES: &str = r#"
name = "shapes"
[particles]
dx = 0.05
[time]
end = 0.1
[materials.water]
density = 1000.0
viscosity = 1.0e-3
[materials.landslide]
density = 1650.0
viscosity = 1.0
# A pool 0.5 m deep, and one lone drop above it that must not count as its crest.
[[fluid]]
material = "water"
shape = "rectangle"
min = [0.0, 0.0]
max = [1.0, 0.5]
[[fluid]]
material = "water"
shape = "rectangle"
min = [0.5, 0.9]
max = [0.55, 0.95]
# A layer 0.2 m thick moving at 2 m/s.
[[fluid]]
material = "landslide"
shape = "rectangle"
min = [2.0, 0.0]
max = [2.5, 0.2]
velocity = { kind = "uniform", value = [2.0, 0.0] }
"#;

#[test]
fn probes_measure_crest_layer_and_motion() {
    let c = case::parse(SHAPES, "shapes", &[]).unwrap();
    let (s, _) = case::build(&c).unwrap();
    let phase = |name: &str| s.phase_of(name).unwrap();
    let (water, slide) = (phase("water"), phase("landslide"));

    let (top, _) = highest_connected(&s, water, 0.0, 1.0).unwrap();
    assert!(
        (top - 0.5).abs() < 1e-9,
        "crest {top}: the lone drop counted"
    );
    assert_eq!(highest_connected(&s, water, 1.5, 3.0), None);

    let (normal, vertical) = layer_thickness(&s, slide, Vector([2.25, 0.0]), Vector([0.0, 1.0]));
    assert!((normal - 0.2).abs() < 1e-9 && (vertical - 0.2).abs() < 1e-9);
    // Along a diagonal from the layer's corner the line leaves through the top at 0.2 √2.
    let (diagonal, _) = layer_thickness(
        &s,
        slide,
        Vector([2.0, 0.0]),
        Vector([1.0, 1.0]).normalized_or_zero(),
    );
    assert!(
        (diagonal - 0.2 * 2f64.sqrt()).abs() < 0.05,
        "diagonal {diagonal}"
    );

    // A layer whose two columns beside the line have moved 0.3 dx off it over two rows is still
    // one layer 0.2 m thick (dx = 0.05 m): the line at x = 2.25 runs between the columns at
    // 2.225 and 2.275, which now leave it a gap of 3 dx within dx/2; the band catches them.
    let mut shifted = s.clone();
    let dx = shifted.settings.dx;
    let p = &mut shifted.particles;
    for i in 0..p.len() {
        let r = p.position[i];
        let offset = r[0] - 2.25;
        if p.phase[i] == slide
            && (offset.abs() - 0.5 * dx).abs() < 1e-9
            && r[1] > 0.05
            && r[1] < 0.15
        {
            p.position[i][0] += 0.3 * dx * offset.signum();
        }
    }
    let (normal, _) = layer_thickness(&shifted, slide, Vector([2.25, 0.0]), Vector([0.0, 1.0]));
    assert!(
        (normal - 0.2).abs() < 1e-9,
        "{normal}: a lattice disorder cut the layer"
    );

    let m = body_motion(&s, slide).unwrap();
    assert!((m.front_x - 2.475).abs() < 1e-9);
    assert!((m.front_speed - 2.0).abs() < 1e-12 && (m.centroid_speed - 2.0).abs() < 1e-12);
    assert!((m.centroid_x - 2.25).abs() < 1e-9);
}

const SLOPE: &str = r#"
name = "slope"
[particles]
dx = 0.05
[time]
end = 0.1
[materials.water]
density = 1000.0
viscosity = 1.0e-3
# A pool 0.5 m deep against a 45° slope from (1, 0), a tongue 3 dx thick running out of it up
# the slope to z = 0.5, and a clump broken away from it further up (z 0.7 to 0.95).
[[fluid]]
material = "water"
shape = "rectangle"
min = [0.0, 0.0]
max = [1.0, 0.5]
[[fluid]]
material = "water"
shape = "polygon"
vertices = [[1.0, 0.0], [1.5, 0.5], [1.393934, 0.606066], [0.893934, 0.106066]]
[[fluid]]
material = "water"
shape = "polygon"
vertices = [[1.7, 0.7], [1.95, 0.95], [1.843934, 1.056066], [1.593934, 0.806066]]
"#;

#[test]
fn runup_is_the_tongue_of_the_body_not_a_clump_ahead_of_it() {
    let c = case::parse(SLOPE, "slope", &[]).unwrap();
    let (s, _) = case::build(&c).unwrap();
    let water = s.phase_of("water").unwrap();
    let (toe, top) = (Vector([1.0, 0.0]), Vector([2.5, 1.5]));
    let (z, x) = Body::of(&s, water).runup(toe, top).unwrap();
    // The tongue's highest particles lie within dx of z = 0.5 (its top corner is 0.61 m high).
    assert!((0.45..0.65).contains(&z), "run-up {z} at x = {x}");
    let (clump, _) = highest_connected(&s, water, 1.0, 2.5).unwrap();
    assert!(clump > 0.9, "the clump's top {clump}: it is a cluster");
    // Over the same range the body's crest is the tongue's top.
    let (crest, _) = Body::of(&s, water).highest(1.0, 2.5).unwrap();
    assert_eq!(crest, z, "the body's crest");

    // Without the pool and the tongue the clump is the body, and it is the run-up.
    let mut alone = s.clone();
    let p = &mut alone.particles;
    for i in 0..p.len() {
        if p.position[i][1] < 0.65 {
            p.position[i] = Vector([-10.0 - i as f64, -10.0]);
        }
    }
    let (z, _) = Body::of(&alone, water).runup(toe, top).unwrap();
    assert!((z - clump).abs() < 1e-12, "{z} against {clump}");

    // A slope of one point is refused when the case is read.
    let probe = "[[probe]]\nname = \"runup\"\nkind = \"runup\"\nmaterial = \"water\"\nslope = [[1.0, 0.0], [1.0, 0.0]]\n";
    let err = case::parse(&format!("{SLOPE}{probe}"), "slope", &[]).unwrap_err();
    assert!(
        err.to_string().contains("must be two different points"),
        "{err}"
    );

    // The largest set joined by links of 2 dx: a row of 5 beats a row of 3 with a gap of 3 dx.
    let row = |x0: f64, n: usize| (0..n).map(move |k| Vector([x0 + 0.05 * k as f64, 0.0]));
    let positions: Vec<Vector<2>> = row(0.0, 3).chain(row(0.25, 5)).collect();
    let body = main_body(&positions, 0.1);
    assert_eq!(body, [false, false, false, true, true, true, true, true]);
}

/// The field case at dx = 24 m (a sixteenth of the particles) through the impact: the slide
/// reaches the water, the report finds the impact and re-times every probe to it.
#[test]
fn lituya_gravity_runs_through_the_impact_into_a_report() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let sets = [
        "particles.dx=24".to_string(),
        "time.end=14".to_string(),
        "output.interval=2".to_string(),
    ];
    let c = case::load(&root.join("cases/lituya_gravity.toml"), &sets).unwrap();
    let (state, built) = case::build(&c).unwrap();
    let out = std::env::temp_dir().join(format!("isph-lituya-{}", std::process::id()));
    let opts = RunOptions {
        out: out.clone(),
        force: true,
        progress: false,
        restart: None,
    };
    let summary = run(&c, state, built, &opts).unwrap();
    assert!(summary.finished);
    let report = isph::report::write(&out).unwrap().unwrap();
    let impact = report.impact.expect("the slide reached x = 0");
    // Released from rest 248 m up the slope, the front arrives after ~8–9 s; the centre of mass
    // has fallen less than the 617 m that 110 m/s would need.
    assert!(
        (5.0..13.0).contains(&impact.time_s),
        "impact at {}",
        impact.time_s
    );
    assert!(
        (20.0..110.0).contains(&impact.mean_speed_m_s),
        "mean speed {}",
        impact.mean_speed_m_s
    );
    for name in [
        "runup",
        "gauge_x885",
        "entry_x-67",
        "impact",
        "max_amplitude",
    ] {
        let t = Table::read(&out.join(format!("probes/{name}.csv"))).unwrap();
        assert_eq!(t.header[0], AFTER_IMPACT, "{name}");
        let first = t.rows[0][0];
        assert!(
            (first + impact.time_s).abs() < 1e-9,
            "{name} starts at {first}"
        );
    }
    let facts = report.run.expect("the report reads the run's summary");
    assert!(facts.finished);
    let reached = 14.0 - impact.time_s;
    assert!(
        (facts.reached_after_impact_s - reached).abs() < 1e-6,
        "reached {} s after impact, the run's end is {reached} s after it",
        facts.reached_after_impact_s
    );
    let md = std::fs::read_to_string(out.join("report.md")).unwrap();
    assert!(md.contains("mean slide velocity at impact"));
    assert!(md.contains(&format!(
        "The run reached {reached:.1} s after impact (finished)"
    )));
    assert!(
        md.contains("--draws N"),
        "the report says a run is one draw"
    );
    assert!(out.join("entry_x-67.png").exists());
    // The energy budget reaches the report: the slide's viscosity only takes energy away.
    assert!(
        facts.energy.viscous_j < 0.0 && facts.energy.initial_j != 0.0,
        "{:?}",
        facts.energy
    );
    assert!(md.contains("Energy of the water and the slide"));
    assert!(out.join("energy_budget.png").exists());
    // The energy probes: sliding from rest to the impact, the slide gains less kinetic energy
    // than it loses potential energy (its viscosity and the water take the rest); the water
    // starts at rest.
    let slide = Table::read(&out.join("probes/energy_landslide.csv")).unwrap();
    let water = Table::read(&out.join("probes/energy_water.csv")).unwrap();
    assert_eq!(slide.header, ["time_s", "kinetic_j", "potential_j"]);
    let (t, kinetic, potential) = (
        slide.column("time_s").unwrap(),
        slide.column("kinetic_j").unwrap(),
        slide.column("potential_j").unwrap(),
    );
    let at_impact = (0..t.len())
        .rfind(|&k| t[k] <= impact.time_s)
        .expect("rows before the impact");
    let gained = kinetic[at_impact] - kinetic[0];
    let lost = potential[0] - potential[at_impact];
    assert!(
        gained > 0.0 && gained < lost,
        "the slide gained {gained:e} J/m of kinetic energy for {lost:e} of potential"
    );
    let still = water.column("kinetic_j").unwrap()[0];
    assert!(still < 1e-6 * lost, "the water starts at {still:e} J/m");
    std::fs::remove_dir_all(&out).unwrap();
}
