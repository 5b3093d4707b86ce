//! isph: multi-phase incompressible SPH for landslide-generated tsunamis, after Xenakis, Lind,
//! Stansby & Rogers (2017), Proc. R. Soc. A 473:20160674.
//!
//! A case is plain data; building turns it into particles; `step` advances them:
//!
//! ```
//! let text = r#"
//!     name = "column"
//!     [particles]
//!     dx = 0.01
//!     [time]
//!     end = 0.01
//!     [materials.water]
//!     density = 1000.0
//!     viscosity = 1.0e-3
//!     [[fluid]]
//!     material = "water"
//!     shape = "rectangle"
//!     min = [0.0, 0.0]
//!     max = [0.1, 0.1]
//!     [[wall]]
//!     name = "tank"
//!     points = [[0.0, 0.3], [0.0, 0.0], [0.3, 0.0], [0.3, 0.3]]
//!     fluid_side = "left"
//! "#;
//! let case = isph::case::parse(text, "example", &["time.end=0.02".to_string()]).unwrap();
//! let (state, report) = isph::case::build(&case).unwrap();
//! assert_eq!(report.fluid, 100);
//! let mut sim = isph::simulation::Simulation::new(state).unwrap();
//! let stats = sim.step(case.time.end).unwrap();
//! assert!(stats.dt > 0.0 && sim.state.time == stats.dt);
//! ```

pub mod bench;
pub mod buffers;
pub mod case;
pub mod checkpoint;
pub mod kernel;
pub mod linalg;
pub mod neighbours;
pub mod output;
pub mod particles;
pub mod physics;
pub mod plot;
pub mod probes;
pub mod report;
pub mod run;
pub mod simulation;
pub mod state;
pub mod step;
pub mod sweep;
pub mod validate;
pub mod vector;
