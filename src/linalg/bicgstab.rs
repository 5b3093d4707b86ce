//! BiCGSTAB (van der Vorst 1992), right-preconditioned (Jacobi or one multigrid V-cycle) so that
//! the residual tested is the true residual ‖b − A x‖.

use super::amg::Amg;
use super::csr::CsrMatrix;
use super::envelope_lu::EnvelopeLu;
use super::vectors::{BLOCK, dot, in_order, norm};
use rayon::prelude::*;
use std::sync::Arc;

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SolveReport {
    pub iterations: usize,
    /// ‖b − A x‖ / ‖b‖ at exit (0 when b = 0).
    pub relative_residual: f64,
}

#[derive(Clone, Debug, thiserror::Error, PartialEq)]
pub enum SolveError {
    #[error(
        "BiCGSTAB did not converge: relative residual {relative_residual:.3e} after {iterations} iterations (tolerance {tolerance:.1e})"
    )]
    NoConvergence {
        iterations: usize,
        relative_residual: f64,
        tolerance: f64,
    },
    #[error(
        "BiCGSTAB broke down (ρ or ω vanished) at iteration {iteration}, relative residual {relative_residual:.3e}"
    )]
    Breakdown {
        iteration: usize,
        relative_residual: f64,
    },
    #[error("the matrix has a zero on its diagonal in row {row}")]
    ZeroDiagonal { row: usize },
}

/// The preconditioner M of a solve.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Preconditioner {
    /// M = diag(A): cheapest per iteration; iterations grow like 1/dx. The default of the
    /// viscous and k-ε solves (M-matrices, few iterations); the PPE's is set by
    /// `solver.preconditioner`, `amg` unless a case says otherwise.
    #[default]
    Jacobi,
    /// M⁻¹ = one smoothed-aggregation V-cycle (`amg`), rebuilt for every matrix: dearer per
    /// iteration, but the iterations grow slowly with the resolution (8 → 15 from 1.8 × 10⁴ to
    /// 10⁶ particles in the dam break, where Jacobi's grow like 1/dx).
    Amg,
    /// M = A's exact LU factors on its envelope (`envelope_lu`): one iteration when fresh,
    /// more when kept while the matrix drifts. For small stiff systems (the slide's implicit
    /// viscous rows); where the envelope would hold more than `LU_ENVELOPE_PER_ENTRY` entries
    /// per matrix entry, or a pivot vanishes, the solve falls back to Jacobi.
    Lu,
}

/// The largest envelope the LU preconditioner builds, per entry of the matrix: a guard against
/// wide systems, whose factors' memory and work grow with the width where their entries do not
/// (the Lituya slide's: about 3 per entry).
pub const LU_ENVELOPE_PER_ENTRY: usize = 16;

/// The factors a preconditioner built from the matrix. LU factors are shared: the solvers of
/// the components of one system each hold them (`BiCgStab::adopt_lu`).
#[derive(Debug)]
enum Factors {
    Amg(Amg),
    Lu(Arc<EnvelopeLu>),
}

/// z = M⁻¹ r where M has factors (Jacobi's is fused into the passes that feed it).
fn apply(
    factors: &mut Option<Factors>,
    a: &CsrMatrix,
    r: &[f64],
    z: &mut [f64],
    work: &mut Vec<f64>,
) {
    match factors {
        Some(Factors::Amg(h)) => h.apply(a, r, z),
        Some(Factors::Lu(lu)) => lu.apply(r, z, work),
        None => {}
    }
}

/// A's LU factors, or none where they should not be built (`Preconditioner::Lu`), in the
/// memory of the factors held where no other solver shares them.
fn lu_factors(held: Option<Factors>, a: &CsrMatrix) -> Option<Arc<EnvelopeLu>> {
    let mut lu = match held {
        Some(Factors::Lu(lu)) => Arc::try_unwrap(lu).unwrap_or_default(),
        _ => EnvelopeLu::default(),
    };
    lu.refactor(a, LU_ENVELOPE_PER_ENTRY * a.nnz())
        .ok()
        .map(|()| Arc::new(lu))
}

/// Work vectors kept between solves so the time loop does not allocate.
#[derive(Default, Debug)]
pub struct BiCgStab {
    pub preconditioner: Preconditioner,
    /// Keep the multigrid hierarchy of the previous solve, only its finest smoother refreshed,
    /// when the matrix has the same size: for a matrix whose rows stand for the same unknowns
    /// and which changed little (the next step's PPE). Cleared by every solve.
    pub reuse_hierarchy: bool,
    factors: Option<Factors>,
    /// The permuted vector of an LU solve.
    lu_work: Vec<f64>,
    r: Vec<f64>,
    r_hat: Vec<f64>,
    p: Vec<f64>,
    v: Vec<f64>,
    s: Vec<f64>,
    t: Vec<f64>,
    y: Vec<f64>,
    z: Vec<f64>,
    inv_diag: Vec<f64>,
    /// Per-block partial sums of the fused passes.
    partials: Vec<[f64; 2]>,
}

impl BiCgStab {
    /// Builds A's LU factors for this solver's next solve (as `reuse_hierarchy`) and returns
    /// them for the solvers of the system's other components (`adopt_lu`); none where
    /// `Preconditioner::Lu` would not build them, and the solve then falls back to Jacobi.
    pub fn factor_lu(&mut self, a: &CsrMatrix) -> Option<Arc<EnvelopeLu>> {
        let lu = lu_factors(self.factors.take(), a);
        self.adopt_lu(lu.clone());
        lu
    }

    /// Solves the next system with these LU factors (Jacobi if none). `adopt_lu(None)` also lets
    /// go of the factors held, so that the solver that built them can rebuild them in place.
    pub fn adopt_lu(&mut self, lu: Option<Arc<EnvelopeLu>>) {
        self.preconditioner = if lu.is_some() {
            Preconditioner::Lu
        } else {
            Preconditioner::Jacobi
        };
        self.factors = lu.map(Factors::Lu);
        self.reuse_hierarchy = true;
    }

    /// Solves A x = b starting from the given x (warm start). Converged when
    /// ‖b − A x‖ ≤ tolerance ‖b‖.
    pub fn solve(
        &mut self,
        a: &CsrMatrix,
        b: &[f64],
        x: &mut [f64],
        tolerance: f64,
        max_iterations: usize,
    ) -> Result<SolveReport, SolveError> {
        let n = a.rows();
        assert_eq!(b.len(), n);
        assert_eq!(x.len(), n);
        for w in [
            &mut self.r,
            &mut self.r_hat,
            &mut self.p,
            &mut self.v,
            &mut self.s,
            &mut self.t,
            &mut self.y,
            &mut self.z,
        ] {
            w.clear();
            w.resize(n, 0.0);
        }
        a.diagonal_into(&mut self.inv_diag);
        if let Some(row) = self
            .inv_diag
            .iter()
            .position(|&d| d == 0.0 || !d.is_finite())
        {
            return Err(SolveError::ZeroDiagonal { row });
        }
        self.inv_diag.par_iter_mut().for_each(|d| *d = 1.0 / *d);
        let reuse = std::mem::take(&mut self.reuse_hierarchy);
        self.factors = match (self.preconditioner, self.factors.take()) {
            (Preconditioner::Jacobi, _) => None,
            (Preconditioner::Amg, Some(Factors::Amg(mut kept))) if reuse && kept.rows() == n => {
                kept.refresh_smoother(a);
                Some(Factors::Amg(kept))
            }
            (Preconditioner::Amg, _) => Some(Factors::Amg(Amg::new(a))),
            (Preconditioner::Lu, Some(Factors::Lu(kept))) if reuse && kept.rows() == n => {
                Some(Factors::Lu(kept))
            }
            (Preconditioner::Lu, held) => lu_factors(held, a).map(Factors::Lu),
        };

        let b_norm = norm(b);
        if b_norm == 0.0 {
            x.iter_mut().for_each(|v| *v = 0.0);
            return Ok(SolveReport {
                iterations: 0,
                relative_residual: 0.0,
            });
        }
        // r = b − A x
        a.residual(b, x, &mut self.r);
        let mut res = norm(&self.r) / b_norm;
        if res <= tolerance {
            return Ok(SolveReport {
                iterations: 0,
                relative_residual: res,
            });
        }
        self.r_hat.copy_from_slice(&self.r);
        let (mut rho, mut alpha, mut omega) = (1.0, 1.0, 1.0);
        let mut rho_new = dot(&self.r_hat, &self.r);
        let mut restarts = 0;
        let (mut best, mut best_iteration) = (res, 0);
        // Each pass below fuses the vector updates with the products and the dot products that
        // read them, in blocks of `BLOCK` rows; with Jacobi the preconditioner joins the update
        // before it. Five passes an iteration instead of fourteen: at 10⁴ unknowns each pass
        // costs more in thread hand-offs than in arithmetic.
        let jacobi = self.factors.is_none();
        for it in 1..=max_iterations {
            // Stagnation (no new lowest residual for a long stretch) is cured by a fresh shadow
            // residual as a breakdown is; it does not count once the restarts are used up.
            let stagnated = it - best_iteration >= STAGNATION && restarts < MAX_RESTARTS;
            if stagnated {
                best_iteration = it;
            }
            if rho_new == 0.0 || omega == 0.0 || stagnated {
                // A breakdown of the recurrence, not of the problem.
                self.restart(a, b, x, &mut restarts, it, res)?;
                (rho, alpha, omega) = (1.0, 1.0, 1.0);
                rho_new = dot(&self.r_hat, &self.r);
            }
            let beta = (rho_new / rho) * (alpha / omega);
            rho = rho_new;
            // p = r + β (p − ω v); y = M⁻¹ p
            self.p
                .par_chunks_mut(BLOCK)
                .zip(self.y.par_chunks_mut(BLOCK))
                .zip(self.r.par_chunks(BLOCK))
                .zip(self.v.par_chunks(BLOCK))
                .zip(self.inv_diag.par_chunks(BLOCK))
                .for_each(|((((p, y), r), v), d)| {
                    for k in 0..p.len() {
                        p[k] = r[k] + beta * (p[k] - omega * v[k]);
                        if jacobi {
                            y[k] = p[k] * d[k];
                        }
                    }
                });
            apply(
                &mut self.factors,
                a,
                &self.p,
                &mut self.y,
                &mut self.lu_work,
            );
            // v = A y, r̂·v
            let r_hat = &self.r_hat;
            let [rv, _] = a.mul_sums(&self.y, &mut self.v, &mut self.partials, |row, v| {
                [r_hat[row] * v, 0.0]
            });
            if rv == 0.0 {
                self.restart(a, b, x, &mut restarts, it, res)?;
                (rho, alpha, omega) = (1.0, 1.0, 1.0);
                rho_new = dot(&self.r_hat, &self.r);
                continue;
            }
            alpha = rho / rv;
            // s = r − α v, s·s; z = M⁻¹ s
            self.s
                .par_chunks_mut(BLOCK)
                .zip(self.z.par_chunks_mut(BLOCK))
                .zip(self.r.par_chunks(BLOCK))
                .zip(self.v.par_chunks(BLOCK))
                .zip(self.inv_diag.par_chunks(BLOCK))
                .map(|((((s, z), r), v), d)| {
                    let mut ss = 0.0;
                    for k in 0..s.len() {
                        s[k] = r[k] - alpha * v[k];
                        ss += s[k] * s[k];
                        if jacobi {
                            z[k] = s[k] * d[k];
                        }
                    }
                    [ss, 0.0]
                })
                .collect_into_vec(&mut self.partials);
            let s_norm = in_order(&self.partials)[0].sqrt() / b_norm;
            if s_norm <= tolerance {
                x.par_iter_mut()
                    .zip(&self.y)
                    .for_each(|(x, y)| *x += alpha * y);
                return Ok(SolveReport {
                    iterations: it,
                    relative_residual: s_norm,
                });
            }
            apply(
                &mut self.factors,
                a,
                &self.s,
                &mut self.z,
                &mut self.lu_work,
            );
            // t = A z, t·t, t·s
            let s_vec = &self.s;
            let [tt, ts] = a.mul_sums(&self.z, &mut self.t, &mut self.partials, |row, t| {
                [t * t, t * s_vec[row]]
            });
            omega = if tt > 0.0 { ts / tt } else { 0.0 };
            // x += α y + ω z; r = s − ω t; r·r and r̂·r (the next ρ)
            x.par_chunks_mut(BLOCK)
                .zip(self.r.par_chunks_mut(BLOCK))
                .zip(self.y.par_chunks(BLOCK))
                .zip(self.z.par_chunks(BLOCK))
                .zip(self.s.par_chunks(BLOCK))
                .zip(self.t.par_chunks(BLOCK))
                .zip(self.r_hat.par_chunks(BLOCK))
                .map(|((((((x, r), y), z), s), t), r_hat)| {
                    let (mut rr, mut rhat_r) = (0.0, 0.0);
                    for k in 0..x.len() {
                        x[k] += alpha * y[k] + omega * z[k];
                        r[k] = s[k] - omega * t[k];
                        rr += r[k] * r[k];
                        rhat_r += r_hat[k] * r[k];
                    }
                    [rr, rhat_r]
                })
                .collect_into_vec(&mut self.partials);
            let [rr, rhat_r] = in_order(&self.partials);
            res = rr.sqrt() / b_norm;
            rho_new = rhat_r;
            if res < best {
                (best, best_iteration) = (res, it);
            }
            if !res.is_finite() {
                return Err(SolveError::Breakdown {
                    iteration: it,
                    relative_residual: res,
                });
            }
            if res <= tolerance {
                return Ok(SolveReport {
                    iterations: it,
                    relative_residual: res,
                });
            }
        }
        Err(SolveError::NoConvergence {
            iterations: max_iterations,
            relative_residual: res,
            tolerance,
        })
    }
}

impl BiCgStab {
    /// Restarts after a breakdown, at most `MAX_RESTARTS` times per solve: r = b − A x, search
    /// directions cleared, and a new shadow vector, r plus a deterministic perturbation of half
    /// its size (r̂ = r alone would repeat a breakdown that happens before x has moved).
    fn restart(
        &mut self,
        a: &CsrMatrix,
        b: &[f64],
        x: &[f64],
        restarts: &mut usize,
        iteration: usize,
        relative_residual: f64,
    ) -> Result<(), SolveError> {
        if *restarts == MAX_RESTARTS {
            return Err(SolveError::Breakdown {
                iteration,
                relative_residual,
            });
        }
        *restarts += 1;
        let restart = *restarts;
        a.residual(b, x, &mut self.r);
        let scale = 0.5 * norm(&self.r) / (self.r.len() as f64).sqrt();
        self.r_hat
            .par_iter_mut()
            .zip(&self.r)
            .enumerate()
            .for_each(|(i, (h, r))| {
                // A fixed hash of (row, restart) mapped to [−1, 1].
                let k = (i as u64 ^ (restart as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15))
                    .wrapping_mul(0xBF58_476D_1CE4_E5B9);
                let unit = (k >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0;
                *h = r + scale * unit;
            });
        self.p.iter_mut().for_each(|v| *v = 0.0);
        self.v.iter_mut().for_each(|v| *v = 0.0);
        Ok(())
    }
}

/// Restarts allowed after a breakdown of the recurrence before the solve is reported as failed.
const MAX_RESTARTS: usize = 5;
/// Iterations without a new lowest residual after which the solve restarts.
const STAGNATION: usize = 400;

#[cfg(test)]
mod breakdown_tests {
    use super::*;

    #[test]
    fn a_breakdown_of_the_recurrence_restarts_instead_of_failing() {
        // With b = (1, 1), r̂·A M⁻¹ r = 0 exactly at the first iteration.
        let a = CsrMatrix::from_dense(&[vec![1.0, -2.0], vec![0.0, 1.0]]);
        let b = [1.0, 1.0];
        let mut x = [0.0, 0.0];
        let report = BiCgStab::default()
            .solve(&a, &b, &mut x, 1e-12, 50)
            .expect("restarted and converged");
        assert!(report.relative_residual <= 1e-12);
        assert!(
            (x[0] - 3.0).abs() < 1e-10 && (x[1] - 1.0).abs() < 1e-10,
            "{x:?}"
        );
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::linalg::test_matrices::laplacian;

    #[test]
    fn solves_a_nonsymmetric_poisson_problem_to_tolerance() {
        let a = laplacian(40, 0.2);
        let exact: Vec<f64> = (0..1600).map(|k| ((k as f64) * 0.01).sin()).collect();
        let mut b = vec![0.0; 1600];
        a.mul(&exact, &mut b);
        let mut x = vec![0.0; 1600];
        let rep = BiCgStab::default()
            .solve(&a, &b, &mut x, 1e-10, 1000)
            .unwrap();
        let err = exact
            .iter()
            .zip(&x)
            .map(|(e, x)| (e - x).abs())
            .fold(0.0, f64::max);
        assert!(err < 1e-7, "max error {err}, {rep:?}");
        assert!(rep.relative_residual <= 1e-10);
        // Warm start from the solution converges at once.
        let rep2 = BiCgStab::default()
            .solve(&a, &b, &mut x, 1e-8, 1000)
            .unwrap();
        assert_eq!(rep2.iterations, 0);
    }

    fn iterations(m: usize, preconditioner: Preconditioner) -> usize {
        let a = laplacian(m, 0.1);
        let n = m * m;
        let b: Vec<f64> = (0..n)
            .map(|k| ((k * 7919) % 101) as f64 / 101.0 - 0.5)
            .collect();
        let mut x = vec![0.0; n];
        let mut solver = BiCgStab {
            preconditioner,
            ..Default::default()
        };
        let rep = solver.solve(&a, &b, &mut x, 1e-8, 5000).unwrap();
        let mut r = vec![0.0; n];
        a.mul(&x, &mut r);
        let true_res = r
            .iter()
            .zip(&b)
            .map(|(r, b)| (r - b).powi(2))
            .sum::<f64>()
            .sqrt()
            / b.iter().map(|b| b * b).sum::<f64>().sqrt();
        assert!(
            true_res <= 1e-8,
            "{preconditioner:?}: true residual {true_res}"
        );
        rep.iterations
    }

    #[test]
    fn multigrid_iterations_barely_grow_with_the_problem_size() {
        let (jacobi_small, jacobi_large) = (
            iterations(40, Preconditioner::Jacobi),
            iterations(160, Preconditioner::Jacobi),
        );
        let (amg_small, amg_large) = (
            iterations(40, Preconditioner::Amg),
            iterations(160, Preconditioner::Amg),
        );
        // 16× the unknowns: Jacobi's count grows 2–4× (1/dx asymptotically), the V-cycle's far less.
        assert!(
            jacobi_large > 2 * jacobi_small,
            "{jacobi_small} → {jacobi_large}"
        );
        assert!(
            2 * amg_large <= 3 * amg_small.max(4),
            "{amg_small} → {amg_large}"
        );
        assert!(
            amg_large * 5 < jacobi_large,
            "{amg_large} vs {jacobi_large}"
        );
    }

    #[test]
    fn reports_non_convergence_and_zero_diagonal() {
        let a = laplacian(40, 0.0);
        let b = vec![1.0; 1600];
        let mut x = vec![0.0; 1600];
        let err = BiCgStab::default()
            .solve(&a, &b, &mut x, 1e-12, 3)
            .unwrap_err();
        assert!(matches!(
            err,
            SolveError::NoConvergence { iterations: 3, .. }
        ));
        let z = CsrMatrix::from_dense(&[vec![0.0, 1.0], vec![1.0, 1.0]]);
        let err = BiCgStab::default()
            .solve(&z, &[1.0, 1.0], &mut [0.0, 0.0], 1e-8, 10)
            .unwrap_err();
        assert_eq!(err, SolveError::ZeroDiagonal { row: 0 });
    }

    #[test]
    fn lu_factors_solve_in_one_iteration_and_serve_another_solver() {
        let a = laplacian(30, 0.2);
        let b: Vec<f64> = (0..900)
            .map(|k| ((k * 7919) % 101) as f64 / 101.0 - 0.5)
            .collect();
        let mut first = BiCgStab {
            preconditioner: Preconditioner::Lu,
            ..Default::default()
        };
        let mut x = vec![0.0; 900];
        let rep = first.solve(&a, &b, &mut x, 1e-10, 100).unwrap();
        assert_eq!(rep.iterations, 1, "{rep:?}");
        let lu = first.factor_lu(&a);
        assert!(lu.is_some());
        let mut second = BiCgStab::default();
        second.adopt_lu(lu);
        let mut y = vec![0.0; 900];
        let rep = second.solve(&a, &b, &mut y, 1e-10, 100).unwrap();
        assert_eq!(rep.iterations, 1, "{rep:?}");
        assert_eq!(second.preconditioner, Preconditioner::Lu);
    }

    #[test]
    fn lu_falls_back_to_jacobi_where_the_envelope_is_too_wide() {
        // A 60 × 60 lattice: its envelope, about 60 wide, holds some 2 × 60³ entries, more
        // than `LU_ENVELOPE_PER_ENTRY` times the matrix's 5 × 60².
        let lu = iterations(60, Preconditioner::Lu);
        let jacobi = iterations(60, Preconditioner::Jacobi);
        assert_eq!(lu, jacobi);
        let a = laplacian(60, 0.1);
        assert!(BiCgStab::default().factor_lu(&a).is_none());
        // A 10 × 10 one is factored.
        assert_eq!(iterations(10, Preconditioner::Lu), 1);
    }

    #[test]
    fn a_kept_multigrid_hierarchy_still_solves_the_next_matrix() {
        // The next "step": the same pattern, values changed by 10 %, and one row turned into a
        // Dirichlet row (a particle now at the free surface).
        let a = laplacian(60, 0.1);
        let mut next = a.clone();
        for (k, v) in next.val.iter_mut().enumerate() {
            *v *= 1.0 + 0.1 * ((k * 37 % 11) as f32 / 10.0 - 0.5);
        }
        for k in next.row_start[1000] as usize..next.row_start[1001] as usize {
            next.val[k] = if next.col[k] == 1000 { 1.0 } else { 0.0 };
        }
        let n = 3600;
        let b: Vec<f64> = (0..n)
            .map(|k| ((k * 7919) % 101) as f64 / 101.0 - 0.5)
            .collect();
        let mut solver = BiCgStab {
            preconditioner: Preconditioner::Amg,
            ..Default::default()
        };
        let mut x = vec![0.0; n];
        solver.solve(&a, &b, &mut x, 1e-8, 500).unwrap();
        let fresh = BiCgStab {
            preconditioner: Preconditioner::Amg,
            ..Default::default()
        }
        .solve(&next, &b, &mut vec![0.0; n], 1e-8, 500)
        .unwrap();
        solver.reuse_hierarchy = true;
        let mut x = vec![0.0; n];
        let kept = solver.solve(&next, &b, &mut x, 1e-8, 500).unwrap();
        assert!(kept.relative_residual <= 1e-8);
        assert!(
            kept.iterations <= fresh.iterations + 2,
            "kept {} against fresh {} iterations",
            kept.iterations,
            fresh.iterations
        );
        assert!(!solver.reuse_hierarchy, "the flag serves one solve");
    }
}
