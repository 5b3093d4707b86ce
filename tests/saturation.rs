//! The saturation model (paper §2.5, eqs. 24–25): a block of dry slide material falls freely
//! through the initial water level; each particle's clock starts on the step it crosses it, its
//! density and rheological parameters then follow eq. 25 exactly, and its wall condition switches
//! from the dry one to the wet one at t0, overriding the wall's own condition.

use isph::case;
use isph::output::vtu_read;
use isph::particles::Kind;
use isph::physics::rheology::Rheology;
use isph::physics::{saturation, walls};
use isph::simulation::Simulation;
use isph::state::WallCondition;

const CASE: &str = r#"
name = "falling_slide"
[particles]
dx = 0.02
[time]
end = 0.4
[viscous]
scheme = "implicit"
[domain]
min = [-0.5, -0.5]
max = [0.5, 1.0]
[materials.slide]
density = 1650.0
rheology = "herschel_bulkley"
viscosity = 150.0
yield_stress = 100.0
exponent = 0.1
[materials.slide.saturation]
water_level = 0.3
period = 0.1
density = 2600.0
viscosity = 750.0
yield_stress = 1000.0
exponent = 1.0
[[fluid]]
material = "slide"
shape = "rectangle"
min = [-0.05, 0.5]
max = [0.05, 0.6]
[[wall]]
name = "floor"
points = [[-0.5, -0.4], [0.5, -0.4]]
fluid_side = "left"
condition = "no_slip"
"#;

#[test]
fn clocks_start_at_the_water_level_and_parameters_follow_eq_25() {
    let c = case::parse(CASE, "falling_slide", &[]).expect("case parses");
    let mut sim = Simulation::from_case(&c).expect("case builds");
    let wall = (0..sim.state.particles.len())
        .find(|&i| sim.state.particles.kind[i] == Kind::Wall)
        .expect("a wall particle");
    let level = 0.3;
    let (rho0, rho1, period) = (1650.0, 2600.0, 0.1);
    let mut checked = 0;
    while sim.state.time < 0.4 {
        // The step starts with this update; repeating it here is idempotent.
        saturation::update(&mut sim.state);
        let s = &sim.state;
        let p = &s.particles;
        for i in (0..p.len()).filter(|&i| p.kind[i] == Kind::Fluid) {
            let t0 = p.saturation_time[i];
            if p.position[i][1] > level {
                assert!(t0.is_infinite(), "clock started above the water level");
            }
            let condition = walls::condition_for(s, i, wall);
            if s.time < t0 {
                assert_eq!(condition, WallCondition::FreeSlip, "dry: free-slip");
                assert_eq!(p.density[i], rho0);
                continue;
            }
            assert_eq!(condition, WallCondition::NoSlip, "from t0: no-slip");
            // Eq. 25 for the density and for every rheological parameter.
            let f = ((s.time - t0) / period).clamp(0.0, 1.0);
            assert_eq!(saturation::fraction_of(s, i), f);
            assert!((p.density[i] - (rho0 + (rho1 - rho0) * f)).abs() < 1e-9);
            match s.materials[p.phase[i] as usize].law_at(f).rheology {
                Rheology::HerschelBulkley {
                    consistency,
                    exponent,
                    yield_stress,
                    ..
                } => {
                    assert!((consistency - (150.0 + 600.0 * f)).abs() < 1e-9);
                    assert!((exponent - (0.1 + 0.9 * f)).abs() < 1e-12);
                    assert!((yield_stress - (100.0 + 900.0 * f)).abs() < 1e-9);
                }
                other => panic!("model changed to {other:?}"),
            }
            checked += 1;
        }
        sim.step(f64::INFINITY).expect("step");
    }
    let p = &sim.state.particles;
    let wet = (0..p.len())
        .filter(|&i| p.kind[i] == Kind::Fluid && p.saturation_time[i].is_finite())
        .count();
    assert_eq!(
        wet,
        p.count(Kind::Fluid),
        "every particle fell through the level"
    );
    assert!(checked > 100);
    // The lowest row (centre 0.51 m) reaches 0.3 m after √(2·0.21/g) = 0.207 s of free fall.
    let earliest = p
        .saturation_time
        .iter()
        .copied()
        .filter(|t| t.is_finite())
        .fold(f64::INFINITY, f64::min);
    assert!((earliest - 0.207).abs() < 0.02, "first t0 = {earliest}");
    // The last particles crossed at about 0.25 s: all are saturated by the end.
    for i in (0..p.len()).filter(|&i| p.kind[i] == Kind::Fluid) {
        assert_eq!(saturation::fraction_of(&sim.state, i), 1.0);
    }
}

#[test]
fn with_conserve_momentum_a_particle_keeps_rho_u_as_it_saturates() {
    let sets = ["materials.slide.saturation.conserve_momentum=true".to_string()];
    let c = case::parse(CASE, "falling_slide", &sets).expect("case parses");
    let mut sim = Simulation::from_case(&c).expect("case builds");
    let fluid: Vec<usize> = (0..sim.state.particles.len())
        .filter(|&i| sim.state.particles.kind[i] == Kind::Fluid)
        .collect();
    // Every particle under water with its clock started at t = 0, moving at 2 m/s.
    for &i in &fluid {
        let p = &mut sim.state.particles;
        p.position[i][1] -= 0.4;
        p.velocity[i][0] = 2.0;
    }
    saturation::update(&mut sim.state);
    let (rho0, rho1, period) = (1650.0, 2600.0, 0.1);
    for time in [0.25 * period, 0.5 * period, period, 2.0 * period] {
        sim.state.time = time;
        saturation::update(&mut sim.state);
        let p = &sim.state.particles;
        let rho = rho0 + (rho1 - rho0) * (time / period).min(1.0);
        for &i in &fluid {
            assert!((p.density[i] - rho).abs() < 1e-9);
            assert!((p.density[i] * p.velocity[i][0] - rho0 * 2.0).abs() < 1e-9);
        }
    }
}

#[test]
fn the_frames_carry_each_particles_saturation_on_eq_25() {
    // A run through the CLI: its frames hold `saturation` beside `saturation_time`.
    let dir = std::env::temp_dir().join(format!("isph-saturation-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let case = dir.join("falling_slide.toml");
    std::fs::write(&case, CASE).unwrap();
    let out = dir.join("run");
    let status = std::process::Command::new(env!("CARGO_BIN_EXE_isph"))
        .args(["run", case.to_str().unwrap(), "--quiet", "--out"])
        .arg(&out)
        .args(["--set", "time.end=0.26", "--set", "output.interval=0.05"])
        .status()
        .expect("isph runs");
    assert!(status.success());
    let frames = isph::output::read_pvd(&out.join("particles.pvd")).expect("collection");
    let (time, file) = frames.last().expect("frames").clone();
    // Frames are written at the first step past their time.
    assert!((0.25..0.26).contains(&time), "last frame at {time} s");
    let xml = std::fs::read_to_string(out.join(file)).unwrap();
    let array = |name: &str| {
        let payload = vtu_read::array_payload(&xml, &format!("Name=\"{name}\"")).unwrap();
        vtu_read::f64s(&payload)
    };
    let kinds = vtu_read::i32s(&vtu_read::array_payload(&xml, "Name=\"kind\"").unwrap());
    let (fraction, t0) = (array("saturation"), array("saturation_time"));
    let period = 0.1;
    let (mut partly, mut fluid) = (0, 0);
    for i in (0..kinds.len()).filter(|&i| kinds[i] == Kind::Fluid as i32) {
        let expected = ((time - t0[i]) / period).clamp(0.0, 1.0);
        let expected = if t0[i].is_finite() { expected } else { 0.0 };
        assert!(
            (fraction[i] - expected).abs() < 1e-12,
            "{} against {expected}",
            fraction[i]
        );
        partly += usize::from(expected > 0.0 && expected < 1.0);
        fluid += 1;
    }
    // The block is crossing the level at 0.25 s: some of it is partly saturated.
    assert!(
        partly > 0 && fluid > 0,
        "{partly} of {fluid} partly saturated"
    );
    std::fs::remove_dir_all(&dir).unwrap();
}
