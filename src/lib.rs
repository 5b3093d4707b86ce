//! isph: multi-phase incompressible SPH for landslide-generated tsunamis, after Xenakis, Lind,
//! Stansby & Rogers (2017), Proc. R. Soc. A 473:20160674.

pub mod kernel;
pub mod neighbours;
pub mod particles;
pub mod vector;
