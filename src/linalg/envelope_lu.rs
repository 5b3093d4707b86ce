//! The exact LU factors of a small sparse matrix, stored on its envelope in reverse
//! Cuthill–McKee order, used as a preconditioner: BiCGSTAB then converges in one iteration.
//!
//! For the stiff implicit viscous rows of a landslide (about 1,500 rows in the Lituya
//! experiment, a layer some 15 particles thick, an envelope some 55 entries wide) Jacobi needs
//! 100–150 iterations a step over both velocity components; one factorisation, shared by the
//! components, costs about as much as 15 of them (docs/performance.md). No pivoting: the systems
//! it is meant for (I − Δt V, diagonally dominant M-matrices) need none, and a pivot that is not
//! finite and non-zero is reported instead.

use super::csr::CsrMatrix;
use std::collections::VecDeque;

/// A = L U on the envelope: row k of L (unit diagonal) and column k of U hold the entries from
/// column (row) `first[k]` to k − 1, in the reordered numbering.
#[derive(Clone, Debug, Default)]
pub struct EnvelopeLu {
    /// The original row of each reordered one, and the reordered row of each original one.
    order: Vec<u32>,
    position: Vec<u32>,
    ordering: OrderingScratch,
    /// The first column of row k of L, and the first row of column k of U.
    first: Vec<u32>,
    /// Where row k of L and column k of U start in `lower` and `upper`.
    start: Vec<usize>,
    lower: Vec<f64>,
    upper: Vec<f64>,
    diagonal: Vec<f64>,
}

#[derive(Clone, Debug, thiserror::Error, PartialEq)]
pub enum FactorError {
    #[error("the LU factorisation met a pivot of {pivot:e} in row {row} (no pivoting is done)")]
    Pivot { row: usize, pivot: f64 },
    #[error("the matrix's envelope holds {entries} entries, more than the {limit} allowed")]
    TooLarge { entries: usize, limit: usize },
}

impl EnvelopeLu {
    /// Factors A, or reports why not: a vanishing pivot, or an envelope of more than
    /// `max_entries` entries (L and U together), which a direct solve should not attempt.
    pub fn new(a: &CsrMatrix, max_entries: usize) -> Result<Self, FactorError> {
        let mut lu = EnvelopeLu::default();
        lu.refactor(a, max_entries)?;
        Ok(lu)
    }

    /// Factors A in place of the factors held, reusing their memory (as `new`).
    pub fn refactor(&mut self, a: &CsrMatrix, max_entries: usize) -> Result<(), FactorError> {
        let n = a.rows();
        reverse_cuthill_mckee(a, &mut self.order, &mut self.ordering);
        let position = &mut self.position;
        position.resize(n, 0);
        for (k, &r) in self.order.iter().enumerate() {
            position[r as usize] = k as u32;
        }
        // The symmetric profile of A + Aᵀ: what L's rows and U's columns must hold.
        self.first.clear();
        self.first.extend(0..n as u32);
        let first = &mut self.first;
        a.for_each_entry(|r, c, _| {
            let (r, c) = (position[r], position[c as usize]);
            let (low, high) = if r < c { (r, c) } else { (c, r) };
            let f = &mut first[high as usize];
            *f = (*f).min(low);
        });
        self.start.clear();
        let mut total = 0;
        for (k, &f) in self.first.iter().enumerate() {
            self.start.push(total);
            total += k - f as usize;
        }
        self.start.push(total);
        if 2 * total > max_entries {
            return Err(FactorError::TooLarge {
                entries: 2 * total,
                limit: max_entries,
            });
        }
        for v in [&mut self.lower, &mut self.upper] {
            v.clear();
            v.resize(total, 0.0);
        }
        self.diagonal.clear();
        self.diagonal.resize(n, 0.0);
        let (first, start, position) = (&self.first, &self.start, &self.position);
        let (lower, upper, diagonal) = (&mut self.lower, &mut self.upper, &mut self.diagonal);
        a.for_each_entry(|r, c, v| {
            let (r, c) = (position[r] as usize, position[c as usize] as usize);
            if r == c {
                diagonal[r] += v;
            } else if r > c {
                lower[start[r] + c - first[r] as usize] += v;
            } else {
                upper[start[c] + r - first[c] as usize] += v;
            }
        });
        self.factor()
    }

    pub fn rows(&self) -> usize {
        self.diagonal.len()
    }

    /// Entries held by L and U off the diagonal.
    pub fn entries(&self) -> usize {
        self.lower.len() + self.upper.len()
    }

    /// In place, row by row (Crout): row k of L, then column k of U, then the pivot, each entry
    /// a dot product of a row of L with a column of U over the stretch both reach.
    fn factor(&mut self) -> Result<(), FactorError> {
        for k in 0..self.rows() {
            let fk = self.first[k] as usize;
            let (sk, len) = (self.start[k], k - fk);
            for j in fk..k {
                let fj = self.first[j] as usize;
                let from = fk.max(fj);
                let (row, col) = (
                    &self.lower[sk + from - fk..sk + j - fk],
                    &self.upper[self.start[j] + from - fj..self.start[j] + j - fj],
                );
                let l = (self.lower[sk + j - fk] - dot(row, col)) / self.diagonal[j];
                self.lower[sk + j - fk] = l;
            }
            for i in fk..k {
                let fi = self.first[i] as usize;
                let from = fk.max(fi);
                let (row, col) = (
                    &self.lower[self.start[i] + from - fi..self.start[i] + i - fi],
                    &self.upper[sk + from - fk..sk + i - fk],
                );
                let u = self.upper[sk + i - fk] - dot(row, col);
                self.upper[sk + i - fk] = u;
            }
            let pivot =
                self.diagonal[k] - dot(&self.lower[sk..sk + len], &self.upper[sk..sk + len]);
            if pivot == 0.0 || !pivot.is_finite() {
                return Err(FactorError::Pivot {
                    row: self.order[k] as usize,
                    pivot,
                });
            }
            self.diagonal[k] = pivot;
        }
        Ok(())
    }

    /// z = (LU)⁻¹ r; `work` holds the reordered vector.
    pub fn apply(&self, r: &[f64], z: &mut [f64], work: &mut Vec<f64>) {
        work.clear();
        work.extend(self.order.iter().map(|&o| r[o as usize]));
        let y = work;
        for k in 0..y.len() {
            let (fk, sk) = (self.first[k] as usize, self.start[k]);
            y[k] -= dot(&self.lower[sk..sk + k - fk], &y[fk..k]);
        }
        for k in (0..y.len()).rev() {
            let (fk, sk) = (self.first[k] as usize, self.start[k]);
            let x = y[k] / self.diagonal[k];
            y[k] = x;
            for (yi, u) in y[fk..k].iter_mut().zip(&self.upper[sk..sk + k - fk]) {
                *yi -= u * x;
            }
        }
        for (&y, &o) in y.iter().zip(&self.order) {
            z[o as usize] = y;
        }
    }
}

/// Eight partial sums, so that the additions do not wait on each other: the Lituya slide's
/// factorisation took 1.8 ms with them against 2.1 ms with four.
#[inline]
fn dot(a: &[f64], b: &[f64]) -> f64 {
    let n = a.len().min(b.len());
    let (a, b) = (&a[..n], &b[..n]);
    let mut sums = [0.0; 8];
    let (a8, b8) = (a.chunks_exact(8), b.chunks_exact(8));
    let rest: f64 = a8
        .remainder()
        .iter()
        .zip(b8.remainder())
        .map(|(x, y)| x * y)
        .sum();
    for (x, y) in a8.zip(b8) {
        let (x, y): (&[f64; 8], &[f64; 8]) = (x.try_into().unwrap(), y.try_into().unwrap());
        for l in 0..8 {
            sums[l] += x[l] * y[l];
        }
    }
    let pairs = [
        sums[0] + sums[4],
        sums[1] + sums[5],
        sums[2] + sums[6],
        sums[3] + sums[7],
    ];
    (pairs[0] + pairs[2]) + (pairs[1] + pairs[3]) + rest
}

/// The reverse Cuthill–McKee order of A's graph (its rows' columns): a breadth-first numbering
/// from a far node of each connected part, neighbours by rising degree, then reversed. It keeps
/// a row's neighbours close to it in the numbering, so the envelope stays narrow: for a layer of
/// particles, about its thickness times the kernel's reach.
fn reverse_cuthill_mckee(a: &CsrMatrix, order: &mut Vec<u32>, w: &mut OrderingScratch) {
    let n = a.rows();
    w.degree.clear();
    w.degree
        .extend((0..n).map(|r| a.row_start[r + 1] - a.row_start[r]));
    let degree = &w.degree;
    let neighbours = |r: usize| {
        let (s, e) = (a.row_start[r] as usize, a.row_start[r + 1] as usize);
        a.col[s..e]
            .iter()
            .map(|&c| c as usize)
            .filter(move |&c| c != r)
    };
    order.clear();
    w.placed.clear();
    w.placed.resize(n, false);
    w.level.clear();
    w.level.resize(n, u32::MAX);
    w.queue.clear();
    w.by_degree.clear();
    w.by_degree.extend(0..n as u32);
    // The keys are distinct, so an unstable sort gives the stable order (without its buffer).
    w.by_degree
        .sort_unstable_by_key(|&r| (degree[r as usize], r));
    let (placed, level, queue, scratch) =
        (&mut w.placed, &mut w.level, &mut w.queue, &mut w.neighbours);
    for &seed in &w.by_degree {
        if placed[seed as usize] {
            continue;
        }
        // A pseudo-peripheral start: from the part's lowest-degree node, the lowest-degree node
        // of the last level, while the part's depth keeps growing.
        let mut start = seed as usize;
        let mut depth = 0;
        loop {
            let (last, d) = last_level(start, &neighbours, degree, level, scratch);
            if d <= depth {
                break;
            }
            (start, depth) = (last, d);
        }
        placed[start] = true;
        queue.push_back(start);
        while let Some(r) = queue.pop_front() {
            order.push(r as u32);
            scratch.clear();
            scratch.extend(neighbours(r).filter(|&c| !placed[c]).map(|c| c as u32));
            scratch.sort_unstable_by_key(|&c| (degree[c as usize], c));
            scratch.dedup();
            for &c in scratch.iter() {
                placed[c as usize] = true;
                queue.push_back(c as usize);
            }
        }
    }
    order.reverse();
}

/// The work arrays of `reverse_cuthill_mckee`, kept between factorisations.
#[derive(Clone, Debug, Default)]
struct OrderingScratch {
    degree: Vec<u32>,
    placed: Vec<bool>,
    level: Vec<u32>,
    queue: VecDeque<usize>,
    neighbours: Vec<u32>,
    by_degree: Vec<u32>,
}

/// Breadth-first levels from `start`: the lowest-degree node of the deepest level, and its depth.
fn last_level<I: Iterator<Item = usize>>(
    start: usize,
    neighbours: &impl Fn(usize) -> I,
    degree: &[u32],
    level: &mut [u32],
    visited: &mut Vec<u32>,
) -> (usize, u32) {
    visited.clear();
    visited.push(start as u32);
    level[start] = 0;
    let mut head = 0;
    while head < visited.len() {
        let r = visited[head] as usize;
        head += 1;
        for c in neighbours(r) {
            if level[c] == u32::MAX {
                level[c] = level[r] + 1;
                visited.push(c as u32);
            }
        }
    }
    let depth = level[*visited.last().unwrap() as usize];
    let far = visited
        .iter()
        .map(|&r| r as usize)
        .filter(|&r| level[r] == depth)
        .min_by_key(|&r| (degree[r], r))
        .unwrap();
    for &r in visited.iter() {
        level[r as usize] = u32::MAX;
    }
    (far, depth)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::linalg::test_matrices::laplacian;

    /// A right-hand side with no structure.
    fn scrambled(n: usize) -> Vec<f64> {
        (0..n)
            .map(|k| ((k * 7919) % 101) as f64 / 101.0 - 0.5)
            .collect()
    }

    /// The largest |b − A x| where x is solved for with A's factors.
    fn residual_of_solve(a: &CsrMatrix, b: &[f64]) -> f64 {
        let lu = EnvelopeLu::new(a, usize::MAX).unwrap();
        let mut x = vec![0.0; b.len()];
        lu.apply(b, &mut x, &mut Vec::new());
        let mut r = vec![0.0; b.len()];
        a.residual(b, &x, &mut r);
        r.iter().fold(0.0, |m, v| m.max(v.abs()))
    }

    #[test]
    fn solves_a_nonsymmetric_laplacian_to_rounding() {
        let residual = residual_of_solve(&laplacian(30, 0.2), &scrambled(900));
        assert!(residual < 1e-12, "max residual {residual}");
    }

    #[test]
    fn the_rows_residues_are_part_of_the_operator() {
        // Diagonal dominance from the residue alone: without it the rows would sum to zero.
        let mut a = CsrMatrix::default();
        let b = scrambled(400);
        a.assemble(400, &mut vec![0.0; 400], |r, entries| {
            let (i, j) = (r % 20, r / 20);
            for (c, ok) in [
                (r.wrapping_sub(1), i > 0),
                (r + 1, i < 19),
                (r.wrapping_sub(20), j > 0),
                (r + 20, j < 19),
            ] {
                if ok {
                    entries.push((c as u32, -0.1));
                    entries.push((r as u32, 0.1));
                }
            }
            entries.push((r as u32, 1.0 / 3.0));
            0.0
        });
        let residual = residual_of_solve(&a, &b);
        assert!(residual < 1e-12, "max residual {residual}");
    }

    #[test]
    fn the_reordering_keeps_a_scrambled_strip_narrow() {
        // A 4 × 200 strip numbered across its length: the natural order's envelope is 200 wide,
        // the reverse Cuthill–McKee one about the strip's width.
        let (w, l) = (4, 200);
        let scramble = |r: usize| (r * 37) % (w * l);
        let mut dense_rows = vec![Vec::new(); w * l];
        for i in 0..w {
            for j in 0..l {
                let r = scramble(i * l + j);
                let mut row = vec![0.0; w * l];
                row[r] = 4.5;
                for (di, dj) in [(0i64, 1i64), (0, -1), (1, 0), (-1, 0)] {
                    let (ni, nj) = (i as i64 + di, j as i64 + dj);
                    if (0..w as i64).contains(&ni) && (0..l as i64).contains(&nj) {
                        row[scramble(ni as usize * l + nj as usize)] = -1.0;
                    }
                }
                dense_rows[r] = row;
            }
        }
        let a = CsrMatrix::from_dense(&dense_rows);
        let lu = EnvelopeLu::new(&a, usize::MAX).unwrap();
        assert!(
            lu.entries() <= 2 * 2 * w * w * l,
            "{} entries",
            lu.entries()
        );
        assert!(residual_of_solve(&a, &scrambled(w * l)) < 1e-12);
    }

    #[test]
    fn refuses_a_large_envelope_and_a_zero_pivot() {
        let a = laplacian(30, 0.0);
        let err = EnvelopeLu::new(&a, 1000).unwrap_err();
        assert!(
            matches!(err, FactorError::TooLarge { limit: 1000, .. }),
            "{err:?}"
        );
        let singular = CsrMatrix::from_dense(&[vec![1.0, 1.0], vec![1.0, 1.0]]);
        let err = EnvelopeLu::new(&singular, usize::MAX).unwrap_err();
        assert!(
            matches!(err, FactorError::Pivot { pivot, .. } if pivot == 0.0),
            "{err:?}"
        );
    }
}
