//! Smoothed-aggregation algebraic multigrid (Vaněk, Mandel & Brezina 1996), used as a
//! preconditioner: one V-cycle from a zero guess with damped-Jacobi smoothing. The cycle is a
//! fixed linear operator, as BiCGSTAB needs, and every stage is either row-parallel or sequential
//! in a fixed order, so it does not depend on the thread count.
//!
//! Setup per matrix: strong couplings |a_ij| > θ √|a_ii a_jj|; aggregates grown greedily in row
//! order (particles are in cell order, so aggregates are compact in space); tentative
//! prolongation P₀ = aggregate indicator, smoothed once, P = (I − ω D⁻¹A) P₀, then truncated
//! (small entries dropped, row sums kept) so the coarse operators PᵀAP stay sparse. Coarsening
//! stops at `COARSEST` unknowns, solved by dense LU (or, if coarsening stalls above that, by
//! Jacobi sweeps).

use super::csr::CsrMatrix;
use super::vectors::BLOCK;
use rayon::prelude::*;

/// Strength threshold θ of a coupling.
const STRENGTH: f64 = 0.08;
/// Prolongation entries below this fraction of their row's largest are dropped.
const TRUNCATION: f64 = 0.15;
/// At or below this many unknowns the level is solved directly.
const COARSEST: usize = 300;
/// Levels at most (the coarsest included).
const MAX_LEVELS: usize = 12;
/// A level that keeps more than this share of its unknowns is not worth coarsening further.
const MIN_COARSENING: f64 = 0.7;
/// Jacobi sweeps before and after the coarse correction.
const PRE_SWEEPS: usize = 1;
const POST_SWEEPS: usize = 1;
/// Sweeps on a coarsest level too large for LU (coarsening stalled).
const COARSEST_SWEEPS: usize = 20;

/// One level: its smoother, its transfer operators and the next level's matrix.
#[derive(Debug, Default)]
struct Level {
    inv_diag: Vec<f64>,
    /// Jacobi damping, 4/(3ρ) with ρ ≥ ρ(D⁻¹A) from Gershgorin's bound.
    omega: f64,
    prolong: CsrMatrix,
    restrict: CsrMatrix,
    coarse: CsrMatrix,
    residual: Vec<f64>,
    coarse_rhs: Vec<f64>,
    coarse_x: Vec<f64>,
}

/// How the last level is solved.
#[derive(Debug)]
enum Coarsest {
    /// LU factors with row pivots, dense.
    Lu {
        n: usize,
        lu: Vec<f64>,
        pivot: Vec<usize>,
    },
    /// Damped Jacobi, when coarsening stalled above `COARSEST` unknowns.
    Jacobi {
        inv_diag: Vec<f64>,
        omega: f64,
        residual: Vec<f64>,
    },
}

/// The multigrid hierarchy of one matrix (the finest level's matrix is passed to `apply`).
#[derive(Debug)]
pub struct Amg {
    rows: usize,
    levels: Vec<Level>,
    coarsest: Coarsest,
}

impl Amg {
    /// Builds the hierarchy of `a`, a square matrix with a non-zero diagonal.
    pub fn new(a: &CsrMatrix) -> Self {
        let mut levels: Vec<Level> = Vec::new();
        let coarsest = loop {
            let a_l = levels.last().map_or(a, |l| &l.coarse);
            let n = a_l.rows();
            let (inv_diag, omega) = jacobi_of(a_l);
            if n <= COARSEST {
                break Coarsest::lu(a_l);
            }
            let (aggregate, count) = aggregates(a_l, &inv_diag);
            if levels.len() + 1 == MAX_LEVELS
                || count == 0
                || count as f64 > MIN_COARSENING * n as f64
            {
                break Coarsest::Jacobi {
                    inv_diag,
                    omega,
                    residual: vec![0.0; n],
                };
            }
            let prolong = smoothed_prolongation(a_l, &inv_diag, omega, &aggregate, count);
            let restrict = prolong.transpose(count);
            let coarse = restrict.product(&a_l.product(&prolong, count), count);
            levels.push(Level {
                inv_diag,
                omega,
                prolong,
                restrict,
                coarse,
                residual: vec![0.0; n],
                coarse_rhs: vec![0.0; count],
                coarse_x: vec![0.0; count],
            });
        };
        Self {
            rows: a.rows(),
            levels,
            coarsest,
        }
    }

    /// Unknowns of the finest level.
    pub fn rows(&self) -> usize {
        self.rows
    }

    /// Takes the finest smoother (D⁻¹ and its damping) from `a`, a matrix of the same size
    /// as the one the hierarchy was built from: a row that turned into a Dirichlet row (a
    /// particle now at the free surface) then smooths with its own diagonal. The transfer
    /// operators and coarse levels stay those of the old matrix.
    pub fn refresh_smoother(&mut self, a: &CsrMatrix) {
        let (inv_diag, omega) = jacobi_of(a);
        match (self.levels.first_mut(), &mut self.coarsest) {
            (Some(level), _) => (level.inv_diag, level.omega) = (inv_diag, omega),
            (
                None,
                Coarsest::Jacobi {
                    inv_diag: d,
                    omega: w,
                    ..
                },
            ) => (*d, *w) = (inv_diag, omega),
            (None, Coarsest::Lu { .. }) => *self = Amg::new(a),
        }
    }

    /// Number of levels, the directly solved one included.
    pub fn levels(&self) -> usize {
        self.levels.len() + 1
    }

    /// Unknowns of every level, finest first.
    pub fn sizes(&self, fine: usize) -> Vec<usize> {
        let mut s = vec![fine];
        s.extend(self.levels.iter().map(|l| l.coarse.rows()));
        s
    }

    /// z = M⁻¹ r: one V-cycle on `a` (the matrix the hierarchy was built from).
    pub fn apply(&mut self, a: &CsrMatrix, r: &[f64], z: &mut [f64]) {
        cycle(a, &mut self.levels, &mut self.coarsest, r, z);
    }
}

fn cycle(a: &CsrMatrix, levels: &mut [Level], coarsest: &mut Coarsest, b: &[f64], x: &mut [f64]) {
    let Some((level, rest)) = levels.split_first_mut() else {
        coarsest.solve(a, b, x);
        return;
    };
    let Level {
        inv_diag,
        omega,
        prolong,
        restrict,
        coarse,
        residual,
        coarse_rhs,
        coarse_x,
    } = level;
    // Pre-smoothing from x = 0: the first sweep is x = ω D⁻¹ b.
    for sweep in 0..PRE_SWEEPS {
        if sweep == 0 {
            x.par_iter_mut()
                .with_min_len(BLOCK)
                .zip(b)
                .zip(inv_diag.par_iter())
                .for_each(|((x, b), d)| *x = *omega * d * b);
        } else {
            jacobi_sweep(a, inv_diag, *omega, b, x, residual);
        }
    }
    a.residual(b, x, residual);
    restrict.mul(residual, coarse_rhs);
    cycle(coarse, rest, coarsest, coarse_rhs, coarse_x);
    prolong.mul_add(coarse_x, x);
    for _ in 0..POST_SWEEPS {
        jacobi_sweep(a, inv_diag, *omega, b, x, residual);
    }
}

/// x += ω D⁻¹ (b − A x).
fn jacobi_sweep(
    a: &CsrMatrix,
    inv_diag: &[f64],
    omega: f64,
    b: &[f64],
    x: &mut [f64],
    scratch: &mut [f64],
) {
    a.residual(b, x, scratch);
    x.par_iter_mut()
        .with_min_len(BLOCK)
        .zip(scratch.par_iter())
        .zip(inv_diag)
        .for_each(|((x, r), d)| *x += omega * d * r);
}

/// D⁻¹ and the damping 4/(3ρ), ρ = max_i Σ_j |a_ij| / |a_ii| ≥ ρ(D⁻¹A).
fn jacobi_of(a: &CsrMatrix) -> (Vec<f64>, f64) {
    let inv_diag: Vec<f64> = a.diagonal().iter().map(|d| 1.0 / d).collect();
    let rho = (0..a.rows())
        .into_par_iter()
        .map(|r| {
            let (s, e) = (a.row_start[r] as usize, a.row_start[r + 1] as usize);
            a.val[s..e].iter().map(|v| f64::from(v.abs())).sum::<f64>() * inv_diag[r].abs()
        })
        .reduce(|| 0.0, f64::max);
    (inv_diag, 4.0 / (3.0 * rho.max(1.0)))
}

/// Aggregate of every row (`u32::MAX` for a row with no strong coupling, which the smoother
/// alone handles) and the number of aggregates. Three passes, as Vaněk et al.: whole
/// neighbourhoods first, then stragglers join a neighbouring aggregate, then what is left forms
/// aggregates of its own.
fn aggregates(a: &CsrMatrix, inv_diag: &[f64]) -> (Vec<u32>, usize) {
    const NONE: u32 = u32::MAX;
    let n = a.rows();
    let strong = |r: usize| {
        let (s, e) = (a.row_start[r] as usize, a.row_start[r + 1] as usize);
        (s..e).filter_map(move |k| {
            let c = a.col[k] as usize;
            let scale = (inv_diag[r] * inv_diag[c]).abs().sqrt();
            (c != r && f64::from(a.val[k].abs()) * scale > STRENGTH).then_some(c)
        })
    };
    let mut aggregate = vec![NONE; n];
    let mut count = 0u32;
    for r in 0..n {
        if aggregate[r] != NONE {
            continue;
        }
        let mut any = false;
        let mut free = true;
        for c in strong(r) {
            any = true;
            free &= aggregate[c] == NONE;
        }
        if any && free {
            aggregate[r] = count;
            for c in strong(r) {
                aggregate[c] = count;
            }
            count += 1;
        }
    }
    let first_pass = aggregate.clone();
    for (r, agg) in aggregate.iter_mut().enumerate() {
        if *agg == NONE
            && let Some(c) = strong(r).find(|&c| first_pass[c] != NONE)
        {
            *agg = first_pass[c];
        }
    }
    for r in 0..n {
        if aggregate[r] != NONE || strong(r).next().is_none() {
            continue;
        }
        aggregate[r] = count;
        for c in strong(r) {
            if aggregate[c] == NONE {
                aggregate[c] = count;
            }
        }
        count += 1;
    }
    (aggregate, count as usize)
}

/// P = (I − ω D⁻¹ A) P₀, row i: e_agg(i) − ω/a_ii Σ_k a_ik e_agg(k).
fn smoothed_prolongation(
    a: &CsrMatrix,
    inv_diag: &[f64],
    omega: f64,
    aggregate: &[u32],
    count: usize,
) -> CsrMatrix {
    let p = CsrMatrix::from_rows(a.rows(), count, |r, row| {
        if aggregate[r] != u32::MAX {
            row.add(aggregate[r], 1.0);
        }
        let (s, e) = (a.row_start[r] as usize, a.row_start[r + 1] as usize);
        for k in s..e {
            let c = a.col[k] as usize;
            if aggregate[c] != u32::MAX {
                row.add(aggregate[c], -omega * inv_diag[r] * f64::from(a.val[k]));
            }
        }
    });
    truncated(&p, TRUNCATION)
}

/// P with the entries below `fraction` of their row's largest dropped and the rest scaled to
/// keep the row sum (so constants are still interpolated exactly): far fewer entries in P and
/// in the coarse operators PᵀAP, for little loss in the cycle.
fn truncated(p: &CsrMatrix, fraction: f64) -> CsrMatrix {
    let mut out = CsrMatrix::default();
    out.row_start.push(0);
    for r in 0..p.rows() {
        let (s, e) = (p.row_start[r] as usize, p.row_start[r + 1] as usize);
        let vals = &p.val[s..e];
        let largest = vals.iter().fold(0.0f64, |m, &v| m.max(f64::from(v.abs())));
        let total: f64 = vals.iter().map(|&v| f64::from(v)).sum();
        let keep = |v: f32| f64::from(v.abs()) >= fraction * largest;
        let kept: f64 = vals
            .iter()
            .filter(|&&v| keep(v))
            .map(|&v| f64::from(v))
            .sum();
        let scale = if kept != 0.0 { total / kept } else { 1.0 };
        for k in s..e {
            if keep(p.val[k]) {
                out.col.push(p.col[k]);
                out.val.push((f64::from(p.val[k]) * scale) as f32);
            }
        }
        out.row_start.push(out.col.len() as u32);
    }
    out
}

impl Coarsest {
    fn lu(a: &CsrMatrix) -> Self {
        let n = a.rows();
        let mut lu = vec![0.0; n * n];
        for r in 0..n {
            for k in a.row_start[r] as usize..a.row_start[r + 1] as usize {
                lu[r * n + a.col[k] as usize] += f64::from(a.val[k]);
            }
        }
        let mut pivot: Vec<usize> = (0..n).collect();
        for k in 0..n {
            let p = (k..n)
                .max_by(|&i, &j| lu[i * n + k].abs().total_cmp(&lu[j * n + k].abs()))
                .unwrap_or(k);
            if p != k {
                for c in 0..n {
                    lu.swap(k * n + c, p * n + c);
                }
                pivot.swap(k, p);
            }
            let d = lu[k * n + k];
            if d == 0.0 {
                continue; // singular direction: left at zero by `solve`
            }
            for i in k + 1..n {
                let f = lu[i * n + k] / d;
                lu[i * n + k] = f;
                if f != 0.0 {
                    for c in k + 1..n {
                        lu[i * n + c] -= f * lu[k * n + c];
                    }
                }
            }
        }
        Coarsest::Lu { n, lu, pivot }
    }

    fn solve(&mut self, a: &CsrMatrix, b: &[f64], x: &mut [f64]) {
        match self {
            Coarsest::Lu { n, lu, pivot } => {
                let n = *n;
                for i in 0..n {
                    let mut s = b[pivot[i]];
                    for c in 0..i {
                        s -= lu[i * n + c] * x[c];
                    }
                    x[i] = s;
                }
                for i in (0..n).rev() {
                    let mut s = x[i];
                    for c in i + 1..n {
                        s -= lu[i * n + c] * x[c];
                    }
                    let d = lu[i * n + i];
                    x[i] = if d == 0.0 { 0.0 } else { s / d };
                }
            }
            Coarsest::Jacobi {
                inv_diag,
                omega,
                residual,
            } => {
                x.iter_mut().for_each(|v| *v = 0.0);
                for _ in 0..COARSEST_SWEEPS {
                    jacobi_sweep(a, inv_diag, *omega, b, x, residual);
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::linalg::test_matrices::laplacian;

    #[test]
    fn coarsens_a_poisson_matrix_to_a_direct_solve() {
        let a = laplacian(60, 0.0);
        let amg = Amg::new(&a);
        let sizes = amg.sizes(a.rows());
        assert!(amg.levels() >= 2, "{sizes:?}");
        assert!(*sizes.last().unwrap() <= COARSEST, "{sizes:?}");
        for w in sizes.windows(2) {
            assert!(w[1] * 3 < w[0], "coarsening too slow: {sizes:?}");
        }
    }

    #[test]
    fn a_matrix_without_couplings_is_left_to_the_smoother() {
        // Diagonal: nothing to aggregate, so the one level is solved by Jacobi sweeps.
        let n = 1000;
        let rows: Vec<Vec<f64>> = (0..n)
            .map(|r| {
                let mut row = vec![0.0; n];
                row[r] = 1.0 + (r % 7) as f64;
                row
            })
            .collect();
        let a = CsrMatrix::from_dense(&rows);
        let mut amg = Amg::new(&a);
        assert_eq!(amg.levels(), 1);
        let b: Vec<f64> = (0..n).map(|r| r as f64).collect();
        let mut z = vec![0.0; n];
        amg.apply(&a, &b, &mut z);
        for r in 0..n {
            let exact = b[r] / (1.0 + (r % 7) as f64);
            assert!(
                (z[r] - exact).abs() <= 1e-6 * exact.abs().max(1.0),
                "row {r}"
            );
        }
    }

    #[test]
    fn the_coarsest_lu_solves_exactly() {
        let a = laplacian(10, 0.3);
        let exact: Vec<f64> = (0..100).map(|k| (k as f64 * 0.37).cos()).collect();
        let mut b = vec![0.0; 100];
        a.mul(&exact, &mut b);
        let mut x = vec![0.0; 100];
        Coarsest::lu(&a).solve(&a, &b, &mut x);
        for (e, x) in exact.iter().zip(&x) {
            assert!((e - x).abs() < 1e-12, "{e} {x}");
        }
    }

    #[test]
    fn one_cycle_reduces_the_error_of_a_smooth_and_a_rough_mode() {
        // Stationary iteration x ← x + M⁻¹(b − Ax) must contract every mode.
        let m = 64;
        let a = laplacian(m, 0.1);
        let mut amg = Amg::new(&a);
        let n = m * m;
        for mode in [1.0, 29.0] {
            let exact: Vec<f64> = (0..n)
                .map(|k| {
                    let (i, j) = ((k % m) as f64, (k / m) as f64);
                    (mode * std::f64::consts::PI * (i + 1.0) / (m as f64 + 1.0)).sin()
                        * (std::f64::consts::PI * (j + 1.0) / (m as f64 + 1.0)).sin()
                })
                .collect();
            let mut b = vec![0.0; n];
            a.mul(&exact, &mut b);
            let mut x = vec![0.0; n];
            let (mut r, mut z) = (vec![0.0; n], vec![0.0; n]);
            let error = |x: &[f64]| {
                x.iter()
                    .zip(&exact)
                    .map(|(x, e)| (x - e).powi(2))
                    .sum::<f64>()
                    .sqrt()
            };
            let e0 = error(&x);
            for _ in 0..5 {
                a.residual(&b, &x, &mut r);
                amg.apply(&a, &r, &mut z);
                x.iter_mut().zip(&z).for_each(|(x, z)| *x += z);
            }
            let factor = (error(&x) / e0).powf(1.0 / 5.0);
            assert!(factor < 0.5, "mode {mode}: contraction {factor} per cycle");
        }
    }
}
