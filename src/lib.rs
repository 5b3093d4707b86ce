//! isph: multi-phase incompressible SPH for landslide-generated tsunamis, after Xenakis, Lind,
//! Stansby & Rogers (2017), Proc. R. Soc. A 473:20160674.

pub mod bench;
pub mod case;
pub mod kernel;
pub mod linalg;
pub mod neighbours;
pub mod output;
pub mod particles;
pub mod physics;
pub mod plot;
pub mod probes;
pub mod run;
pub mod state;
pub mod step;
pub mod validate;
pub mod vector;
