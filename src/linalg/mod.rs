//! Sparse linear algebra for the pressure Poisson equation: a CSR matrix, deterministic
//! parallel vector kernels, and a preconditioned BiCGSTAB.

pub mod bicgstab;
pub mod csr;
pub mod vectors;

pub use bicgstab::{BiCgStab, SolveError, SolveReport};
pub use csr::CsrMatrix;
