//! Default values of the case keys, one function per key (serde needs functions).

use crate::physics::phases::ViscosityBlend;
use crate::physics::viscosity::{Operator, Scheme};
use crate::state::WallCondition;

pub fn smoothing_ratio() -> f64 {
    1.3
}
pub fn reorder_interval() -> usize {
    20
}
pub fn cfl() -> f64 {
    0.2
}
pub fn viscous_number() -> f64 {
    0.125
}
pub fn force_number() -> f64 {
    0.25
}
pub fn dt_max() -> f64 {
    0.01
}
pub fn dt_min() -> f64 {
    1e-10
}
pub fn gravity() -> [f64; 2] {
    [0.0, -9.81]
}
pub fn tolerance() -> f64 {
    1e-6
}
pub fn multigrid_reuse() -> usize {
    1
}
pub fn ppe_preconditioner() -> crate::linalg::Preconditioner {
    crate::linalg::Preconditioner::Amg
}
pub fn max_iterations() -> usize {
    4000
}
pub fn yes() -> bool {
    true
}
pub fn one() -> f64 {
    1.0
}
pub fn shifting_a() -> f64 {
    2.0
}
pub fn shifting_d0() -> f64 {
    0.01
}
pub fn shifting_cap() -> f64 {
    0.2
}
pub fn tensile_r() -> f64 {
    0.2
}
pub fn tensile_n() -> i32 {
    4
}
pub fn band() -> f64 {
    0.2
}
pub fn fs_threshold() -> f64 {
    1.5
}
pub fn layers() -> usize {
    4
}
pub fn no_slip() -> WallCondition {
    WallCondition::NoSlip
}
pub fn free_slip() -> WallCondition {
    WallCondition::FreeSlip
}
pub fn viscous_operator() -> Operator {
    Operator::Morris
}
pub fn viscous_scheme() -> Scheme {
    Scheme::Explicit
}
pub fn viscosity_blend() -> ViscosityBlend {
    ViscosityBlend::Arithmetic
}
pub fn viscous_tolerance() -> f64 {
    1e-8
}
pub fn frame_interval() -> f64 {
    0.05
}
pub fn probe_interval() -> f64 {
    0.0
}
