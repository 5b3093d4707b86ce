//! Walls at an angle: water at rest in a tank with 45° sides stays at rest (dummy layers on
//! inclined segments, arcs at the corners, wet/dry detection at a sloping waterline).

use isph::case;
use isph::particles::Kind;
use isph::simulation::Simulation;
use std::path::Path;

#[test]
fn water_stays_at_rest_between_45_degree_walls() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/cases/sloped_tank.toml");
    let c = case::load(&path, &[]).unwrap();
    let mut sim = Simulation::from_case(&c).unwrap();
    sim.advance_to(1.0).unwrap();
    let p = &sim.state.particles;
    let fluid = (0..p.len()).filter(|&i| p.kind[i] == Kind::Fluid);
    let u_max = fluid
        .clone()
        .map(|i| p.velocity[i].norm())
        .fold(0.0, f64::max);
    let depth: f64 = 0.5;
    assert!(u_max < 1e-3 * (9.81 * depth).sqrt(), "max |u| = {u_max}");
    // Bottom pressure is hydrostatic to 1 % of ρgH.
    let bottom =
        fluid.filter(|&i| p.position[i][1] < 0.011 && (p.position[i][0] - 0.5).abs() < 0.2);
    for i in bottom {
        let exact = 1000.0 * 9.81 * (0.49 - p.position[i][1]);
        assert!(
            (p.pressure[i] - exact).abs() < 0.01 * 1000.0 * 9.81 * depth,
            "p = {} vs {exact}",
            p.pressure[i]
        );
    }
}

/// The piston case with its motion read from a CSV table next to the case file.
fn piston_with_table(tag: &str, table: &str) -> Result<case::Case, case::CaseError> {
    let dir = std::env::temp_dir().join(format!("isph-table-{}-{tag}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let text = std::fs::read_to_string(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("cases/piston.toml"),
    )
    .unwrap()
    .replace(
        r#"motion = { kind = "double_sine", direction = [1.0, 0.0], peak = 0.2, period = 1.0 }"#,
        r#"motion = { kind = "table", direction = [2.0, 0.0], file = "profile.csv" }"#,
    );
    std::fs::write(dir.join("piston.toml"), text).unwrap();
    std::fs::write(dir.join("profile.csv"), table).unwrap();
    let c = case::load(&dir.join("piston.toml"), &["particles.dx=0.02".into()]);
    std::fs::remove_dir_all(&dir).unwrap();
    c
}

#[test]
fn a_tabulated_piston_moves_by_the_integral_of_its_table_and_stops() {
    let c = piston_with_table("ok", "time_s,speed_m_s\n0,0\n0.1,0.5\n0.2,0.5\n0.3,0\n").unwrap();
    let mut sim = Simulation::from_case(&c).unwrap();
    let p = &sim.state.particles;
    let piston = (0..p.len())
        .find(|&i| p.kind[i] == Kind::Wall && p.wall_body[i] == 0)
        .unwrap();
    let (id, x0) = (p.id[piston], p.position[piston][0]);
    sim.advance_to(0.5).unwrap();
    let p = &sim.state.particles;
    let i = (0..p.len()).find(|&i| p.id[i] == id).unwrap();
    // Trapezoids: 0.025 + 0.05 + 0.025 m, along the (normalised) direction, then at rest.
    assert!(
        (p.position[i][0] - x0 - 0.1).abs() < 1e-12,
        "{}",
        p.position[i][0] - x0
    );
    assert_eq!(p.velocity[i][0], 0.0);
}

#[test]
fn a_bad_motion_table_is_refused_with_its_line() {
    let e = piston_with_table("word", "time_s,speed_m_s\n0,0\n0.1,fast\n").unwrap_err();
    let message = e.to_string();
    assert!(
        message.contains("wall.0.motion.file") && message.contains("line 3"),
        "{message}"
    );
    let e = piston_with_table("order", "time_s,speed_m_s\n0,0\n0,1\n").unwrap_err();
    assert!(e.to_string().contains("must increase strictly"), "{e}");
}
