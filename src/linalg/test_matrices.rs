//! Matrices shared by the solver tests.

use super::csr::CsrMatrix;

/// 2D five-point Laplacian with Dirichlet boundaries, plus an asymmetric perturbation.
pub fn laplacian(m: usize, skew: f64) -> CsrMatrix {
    let n = m * m;
    let mut a = CsrMatrix::default();
    a.row_start.push(0);
    for r in 0..n {
        let (i, j) = (r % m, r / m);
        let mut push = |c: usize, v: f64| {
            a.col.push(c as u32);
            a.val.push(v as f32);
        };
        if j > 0 {
            push(r - m, -1.0);
        }
        if i > 0 {
            push(r - 1, -1.0 - skew);
        }
        push(r, 4.0);
        if i + 1 < m {
            push(r + 1, -1.0 + skew);
        }
        if j + 1 < m {
            push(r + m, -1.0);
        }
        a.row_start.push(a.col.len() as u32);
    }
    a
}
