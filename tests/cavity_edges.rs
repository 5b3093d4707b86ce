//! A particle at a pressure peak on the edge of a cavity inside the water is not pushed by its
//! own pressure (`solver.gradient_reference = "clipped"`, the default): the dam break at a/20
//! runs through its splash to 1 s in under 3,000 steps. With the paper's own-pressure form
//! (`"own"`) it took 16,266 steps to 0.76 s and stopped there, its time step collapsed; with the
//! case's Taylor limiter too it stops at 0.756 s after 6,548 steps, particles thrown out of the
//! tank (docs/validation.md, dam break; those runs are not repeated here).

use isph::case;
use isph::simulation::Simulation;
use std::path::Path;

#[test]
fn the_dam_break_runs_through_its_splash_to_one_second() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("cases/dam_break.toml");
    let sets = ["particles.dx=0.0073".to_string(), "time.end=1".to_string()];
    let c = case::load(&path, &sets).expect("case loads");
    let mut sim = Simulation::from_case(&c).expect("case builds");
    let mut steps = 0;
    while sim.state.time < 1.0 * (1.0 - 1e-12) {
        let remaining = 1.0 - sim.state.time;
        sim.step(remaining).expect("steps through the splash");
        steps += 1;
        assert!(steps < 3_000, "{steps} steps to t = {} s", sim.state.time);
    }
    assert_eq!(sim.state.escaped, 0, "particles left the tank");
}
