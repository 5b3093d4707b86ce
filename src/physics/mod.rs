//! One module per piece of physics, each named for what it computes. The step calls them in
//! the order of the paper's algorithm (§2.2); see `crate::step`.

pub mod advect;
pub mod energy;
pub mod free_surface;
pub mod gradient;
pub mod interface;
pub mod phases;
pub mod pressure;
pub mod pressure_gradient;
pub mod rheology;
pub mod runaways;
pub mod saturation;
pub mod shifting;
pub mod strain_rate;
pub mod timestep;
pub mod turbulence;
pub mod viscosity;
pub mod wall_motion;
pub mod walls;
