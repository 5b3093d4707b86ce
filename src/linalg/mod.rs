//! Sparse linear algebra for the pressure Poisson equation: a CSR matrix, deterministic
//! parallel vector kernels, a smoothed-aggregation multigrid and a preconditioned BiCGSTAB.

pub mod amg;
pub mod bicgstab;
pub mod csr;
pub mod envelope_lu;
pub mod hierarchy_age;
mod row_entries;
#[cfg(test)]
pub mod test_matrices;
pub mod vectors;

pub use bicgstab::{BiCgStab, Preconditioner, SolveError, SolveReport};
pub use csr::CsrMatrix;
pub use hierarchy_age::HierarchyAge;
