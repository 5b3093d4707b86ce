//! Compressed sparse row matrix with u32 column indices.

use super::row_entries::{sort_nearly_sorted, sum_repeats};
use super::vectors::{BLOCK, in_order};
use crate::buffers;
use rayon::prelude::*;

#[derive(Clone, Debug, Default)]
pub struct CsrMatrix {
    pub row_start: Vec<u32>,
    pub col: Vec<u32>,
    /// Entry values in single precision: at 10⁶ particles the solve streams the matrix from
    /// memory six times an iteration, and 8 bytes an entry instead of 12 is a third less to read.
    /// Every product is summed in double precision.
    pub val: Vec<f32>,
    /// Per row of an assembled matrix (empty otherwise): what rounding its entries to single
    /// precision took from the row's sum, added back on the diagonal in double precision. A·1
    /// is then the builder's row sums: a PPE row's diagonal is −Σ of its couplings, and its
    /// rounding alone, times a hydrostatic pressure, stirred still water to 0.1 m/s in 16 s.
    /// (The multigrid's coarse levels, products of the stored entries, do without it.)
    residue: Vec<f64>,
    /// The chunks of `assemble`, kept between assemblies: their sizes place the next one.
    chunks: Vec<RowChunk>,
}

/// One chunk of rows under `assemble`. It writes its entries straight into its region of the
/// matrix's arrays (sized from its last assembly) and only what overflows into its spill, so that
/// the matrix is not held twice: copying from per-chunk buffers kept both, 0.8 KB a particle
/// beside the matrix's 0.5 KB at 10⁶ particles (docs/performance.md).
#[derive(Clone, Debug, Default)]
struct RowChunk {
    /// Entries of each row.
    lengths: Vec<u32>,
    /// Size of the region: the chunk's entries at its last assembly plus `HEADROOM`, shrinking
    /// by at most a sixteenth an assembly, so that one matrix assembled for two systems in turn
    /// (k and ε, whose wall rows differ) writes in place for both.
    region: usize,
    /// Entries written into the region.
    used: usize,
    spill_col: Vec<u32>,
    spill_val: Vec<f32>,
    /// The row being built.
    entries: Vec<(u32, f64)>,
}

/// Rows built by one task of `from_rows`.
#[derive(Default)]
struct RowPiece {
    lengths: Vec<u32>,
    col: Vec<u32>,
    val: Vec<f32>,
}

impl CsrMatrix {
    pub fn rows(&self) -> usize {
        self.row_start.len().saturating_sub(1)
    }

    pub fn nnz(&self) -> usize {
        self.val.len()
    }

    /// y = A x, rows in parallel.
    pub fn mul(&self, x: &[f64], y: &mut [f64]) {
        y.par_iter_mut()
            .with_min_len(BLOCK)
            .enumerate()
            .for_each(|(r, yr)| *yr = self.row_dot(r, x));
    }

    /// r = b − A x, rows in parallel.
    pub fn residual(&self, b: &[f64], x: &[f64], r: &mut [f64]) {
        r.par_iter_mut()
            .with_min_len(BLOCK)
            .enumerate()
            .for_each(|(row, rr)| *rr = b[row] - self.row_dot(row, x));
    }

    /// y += A x, rows in parallel.
    pub fn mul_add(&self, x: &[f64], y: &mut [f64]) {
        y.par_iter_mut()
            .with_min_len(BLOCK)
            .enumerate()
            .for_each(|(row, yr)| *yr += self.row_dot(row, x));
    }

    /// y = A x in blocks of `BLOCK` rows, and Σ_rows f(row, y_row) (K sums), added block by
    /// block in order so that it does not depend on the thread count: a product and the dot
    /// products that read it in one pass. `partials` is scratch.
    pub fn mul_sums<const K: usize>(
        &self,
        x: &[f64],
        y: &mut [f64],
        partials: &mut Vec<[f64; K]>,
        f: impl Fn(usize, f64) -> [f64; K] + Sync,
    ) -> [f64; K] {
        y.par_chunks_mut(BLOCK)
            .enumerate()
            .map(|(block, y)| {
                let mut sums = [0.0; K];
                for (k, yr) in y.iter_mut().enumerate() {
                    let row = block * BLOCK + k;
                    *yr = self.row_dot(row, x);
                    for (s, v) in sums.iter_mut().zip(f(row, *yr)) {
                        *s += v;
                    }
                }
                sums
            })
            .collect_into_vec(partials);
        in_order(partials)
    }

    /// Row r of A times x. Four partial sums: one running sum would make every product wait
    /// for the previous addition, and these rows (about 45 entries in a 2D PPE) fit in cache,
    /// so that wait, not memory, set the speed.
    #[inline]
    fn row_dot(&self, r: usize, x: &[f64]) -> f64 {
        let (a, b) = (self.row_start[r] as usize, self.row_start[r + 1] as usize);
        let (val, col) = (&self.val[a..b], &self.col[a..b]);
        let mut sums = [0.0; 4];
        let (val4, col4) = (val.chunks_exact(4), col.chunks_exact(4));
        let (val_rest, col_rest) = (val4.remainder(), col4.remainder());
        for (v, c) in val4.zip(col4) {
            for l in 0..4 {
                sums[l] += f64::from(v[l]) * x[c[l] as usize];
            }
        }
        let mut s = (sums[0] + sums[1]) + (sums[2] + sums[3]);
        for (v, &c) in val_rest.iter().zip(col_rest) {
            s += f64::from(*v) * x[c as usize];
        }
        if let Some(residue) = self.residue.get(r) {
            s += residue * x[r];
        }
        s
    }

    /// Every stored entry as f(row, column, value), row by row, and each row's residue as one
    /// more diagonal entry where it is not zero: the operator `mul` applies.
    pub fn for_each_entry(&self, mut f: impl FnMut(usize, u32, f64)) {
        for r in 0..self.rows() {
            let (a, b) = (self.row_start[r] as usize, self.row_start[r + 1] as usize);
            for (&c, &v) in self.col[a..b].iter().zip(&self.val[a..b]) {
                f(r, c, f64::from(v));
            }
            match self.residue.get(r) {
                Some(&residue) if residue != 0.0 => f(r, r as u32, residue),
                _ => {}
            }
        }
    }

    /// Adds v to the diagonal of row r of an assembled matrix (exactly: into its residue).
    pub fn add_to_diagonal(&mut self, r: usize, v: f64) {
        self.residue[r] += v;
    }

    /// Multiplies row r of an assembled matrix by `scale`, its sum exactly (the entries'
    /// new rounding goes into the residue).
    pub fn scale_row(&mut self, r: usize, scale: f64) {
        let (a, b) = (self.row_start[r] as usize, self.row_start[r + 1] as usize);
        let mut sum = self.residue[r];
        let mut stored = 0.0;
        for v in &mut self.val[a..b] {
            sum += f64::from(*v);
            *v = (f64::from(*v) * scale) as f32;
            stored += f64::from(*v);
        }
        self.residue[r] = scale * sum - stored;
    }

    /// The diagonal (zero where a row has no diagonal entry).
    pub fn diagonal(&self) -> Vec<f64> {
        let mut d = Vec::new();
        self.diagonal_into(&mut d);
        d
    }

    /// The diagonal, written into `out` (reusing its allocation).
    pub fn diagonal_into(&self, out: &mut Vec<f64>) {
        out.resize(self.rows(), 0.0);
        out.par_iter_mut().enumerate().for_each(|(r, d)| {
            let (a, b) = (self.row_start[r] as usize, self.row_start[r + 1] as usize);
            *d = (a..b)
                .find(|&k| self.col[k] as usize == r)
                .map_or(0.0, |k| f64::from(self.val[k]))
                + self.residue.get(r).copied().unwrap_or(0.0);
        });
    }

    /// Rebuilds the matrix row by row in parallel. `build_row(r, entries)` pushes the
    /// (column, value) entries of row r, in any order and with repeats (summed here, in the
    /// order pushed), and returns the row's right-hand side. One pass: rows are built once, in a
    /// few chunks per thread, each into its region of the arrays, which are then closed up.
    pub fn assemble<R, F>(&mut self, rows: usize, rhs: &mut Vec<R>, build_row: F)
    where
        R: Send + Clone + Default,
        F: Fn(usize, &mut Vec<(u32, f64)>) -> R + Sync,
    {
        let chunk = rows
            .div_ceil(8 * rayon::current_num_threads())
            .clamp(256, usize::MAX);
        let count = rows.div_ceil(chunk);
        // A chunk new to this assembly, and the last one (which gains the rows a growing
        // matrix adds), get room for a full chunk of the last matrix's mean row.
        let mean_row = self.nnz().div_ceil(self.rows().max(1));
        let full = chunk * mean_row + chunk * mean_row / buffers::HEADROOM;
        let first_new = self.chunks.len().min(count);
        self.chunks.resize_with(count, Default::default);
        for (c, buffer) in self.chunks.iter_mut().enumerate() {
            if c >= first_new || c + 1 == count {
                buffer.region = buffer.region.max(full);
            }
        }
        let total: usize = self.chunks[..count].iter().map(|c| c.region).sum();
        // The regions carry the headroom already.
        buffers::resize_within(&mut self.col, total, total, 0);
        buffers::resize_within(&mut self.val, total, total, 0.0);
        rhs.clear();
        rhs.resize(rows, R::default());
        // Every row's residue is written below.
        self.residue.resize(rows, 0.0);
        let mut regions = Vec::with_capacity(count);
        let (mut col_rest, mut val_rest) = (&mut self.col[..], &mut self.val[..]);
        for c in &self.chunks[..count] {
            let (col, col_next) = col_rest.split_at_mut(c.region);
            let (val, val_next) = val_rest.split_at_mut(c.region);
            regions.push((col, val));
            (col_rest, val_rest) = (col_next, val_next);
        }
        self.chunks[..count]
            .par_iter_mut()
            .zip(regions)
            .zip(rhs.par_chunks_mut(chunk))
            .zip(self.residue.par_chunks_mut(chunk))
            .enumerate()
            .for_each(|(c, (((buffer, (col, val)), rhs), residue))| {
                buffer.lengths.clear();
                buffer.used = 0;
                buffer.spill_col.clear();
                buffer.spill_val.clear();
                for (k, b) in rhs.iter_mut().enumerate() {
                    let e = &mut buffer.entries;
                    e.clear();
                    *b = build_row(c * chunk + k, e);
                    sort_nearly_sorted(e);
                    let len = sum_repeats(e);
                    residue[k] = e[..len].iter().map(|&(_, v)| v - f64::from(v as f32)).sum();
                    let (start, fit) = (buffer.used, len.min(col.len() - buffer.used));
                    let region = col[start..start + fit]
                        .iter_mut()
                        .zip(&mut val[start..start + fit]);
                    for ((c, v), &(column, value)) in region.zip(&e[..fit]) {
                        (*c, *v) = (column, value as f32);
                    }
                    buffer.used += fit;
                    for &(column, value) in &e[fit..len] {
                        buffer.spill_col.push(column);
                        buffer.spill_val.push(value as f32);
                    }
                    buffer.lengths.push(len as u32);
                }
            });
        self.close_up(count);
    }

    /// Closes up the regions `assemble` wrote (the spills of any that overflowed after them),
    /// sets the row starts, and sizes each region for the next assembly.
    fn close_up(&mut self, count: usize) {
        let chunks = &mut self.chunks[..count];
        self.row_start.clear();
        self.row_start.push(0);
        let mut total = 0u32;
        for &l in chunks.iter().flat_map(|c| &c.lengths) {
            total += l;
            self.row_start.push(total);
        }
        let next_regions = |c: &RowChunk| {
            let n = c.used + c.spill_col.len();
            (n + n / buffers::HEADROOM + 16).max(c.region - c.region / 16)
        };
        if chunks.iter().all(|c| c.spill_col.is_empty()) {
            // Each region moves down onto the end of the one before (never past its own start).
            let (mut to, mut from) = (0, 0);
            for c in chunks.iter_mut() {
                // The first region, and any after regions that were filled, are in place.
                if from != to {
                    self.col.copy_within(from..from + c.used, to);
                    self.val.copy_within(from..from + c.used, to);
                }
                (to, from) = (to + c.used, from + c.region);
                c.region = next_regions(c);
            }
            self.col.truncate(to);
            self.val.truncate(to);
        } else {
            // A spill would land on the next region before it has moved: copy afresh (the first
            // assembly, or a chunk that grew by more than the headroom).
            let room: usize = chunks.iter().map(next_regions).sum();
            let (mut col, mut val) = (Vec::with_capacity(room), Vec::with_capacity(room));
            let mut from = 0;
            for c in chunks.iter_mut() {
                col.extend_from_slice(&self.col[from..from + c.used]);
                val.extend_from_slice(&self.val[from..from + c.used]);
                col.extend_from_slice(&c.spill_col);
                val.extend_from_slice(&c.spill_val);
                from += c.region;
                c.region = next_regions(c);
                (c.spill_col, c.spill_val) = (Vec::new(), Vec::new());
            }
            (self.col, self.val) = (col, val);
        }
        debug_assert_eq!(self.col.len(), total as usize);
    }

    /// Replaces the rows by those of `pieces`, in order. The pieces are copied in parallel
    /// into arrays sized once: grown piece by piece, the copies of the multigrid set-up's
    /// matrices were half of that set-up at 10⁶ particles (docs/performance.md).
    fn gather(&mut self, pieces: &[RowPiece]) {
        self.row_start.clear();
        self.row_start.push(0);
        let mut total = 0u32;
        for &l in pieces.iter().flat_map(|piece| &piece.lengths) {
            total += l;
            self.row_start.push(total);
        }
        // Zeroed allocations come as fresh pages, first written by the copies themselves.
        self.col = vec![0; total as usize];
        self.val = vec![0.0; total as usize];
        let mut targets = Vec::with_capacity(pieces.len());
        let (mut col_rest, mut val_rest) = (&mut self.col[..], &mut self.val[..]);
        for piece in pieces {
            let (col, col_next) = col_rest.split_at_mut(piece.col.len());
            let (val, val_next) = val_rest.split_at_mut(piece.val.len());
            targets.push((col, val));
            (col_rest, val_rest) = (col_next, val_next);
        }
        targets
            .into_par_iter()
            .zip(pieces)
            .for_each(|((col, val), piece)| {
                col.copy_from_slice(&piece.col);
                val.copy_from_slice(&piece.val);
            });
    }

    /// Aᵀ, for a matrix with `cols` columns.
    pub fn transpose(&self, cols: usize) -> CsrMatrix {
        let mut row_start = vec![0u32; cols + 1];
        for &c in &self.col {
            row_start[c as usize + 1] += 1;
        }
        for c in 0..cols {
            row_start[c + 1] += row_start[c];
        }
        let mut next: Vec<u32> = row_start[..cols].to_vec();
        let mut col = vec![0u32; self.nnz()];
        let mut val = vec![0.0; self.nnz()];
        for r in 0..self.rows() {
            for k in self.row_start[r] as usize..self.row_start[r + 1] as usize {
                let slot = &mut next[self.col[k] as usize];
                col[*slot as usize] = r as u32;
                val[*slot as usize] = self.val[k];
                *slot += 1;
            }
        }
        CsrMatrix {
            row_start,
            col,
            val,
            ..Default::default()
        }
    }

    /// A B, for B with `b_cols` columns.
    pub fn product(&self, b: &CsrMatrix, b_cols: usize) -> CsrMatrix {
        CsrMatrix::from_rows(self.rows(), b_cols, |r, row| {
            for k in self.row_start[r] as usize..self.row_start[r + 1] as usize {
                let (j, a) = (self.col[k] as usize, f64::from(self.val[k]));
                for m in b.row_start[j] as usize..b.row_start[j + 1] as usize {
                    row.add(b.col[m], a * f64::from(b.val[m]));
                }
            }
        })
    }

    /// Builds a matrix with `cols` columns row by row, in one pass: `build_row(r, row)` adds the
    /// entries of row r (repeats summed). Rows are built in parallel, in a few chunks per thread,
    /// each with its own dense accumulator; every row's sum runs in the order its builder adds,
    /// so the result does not depend on the thread count.
    pub fn from_rows<F>(rows: usize, cols: usize, build_row: F) -> CsrMatrix
    where
        F: Fn(usize, &mut RowAccumulator) + Sync,
    {
        let chunks = (8 * rayon::current_num_threads()).min(rows.max(1));
        let chunk = rows.div_ceil(chunks).max(1);
        let pieces: Vec<RowPiece> = (0..rows.div_ceil(chunk))
            .into_par_iter()
            .map(|c| {
                let mut acc = RowAccumulator::new(cols);
                let mut piece = RowPiece::default();
                for r in c * chunk..((c + 1) * chunk).min(rows) {
                    build_row(r, &mut acc);
                    let before = piece.col.len();
                    acc.drain_into(&mut piece.col, &mut piece.val);
                    piece.lengths.push((piece.col.len() - before) as u32);
                }
                piece
            })
            .collect();
        let mut m = CsrMatrix::default();
        m.gather(&pieces);
        m
    }

    /// Builds a matrix from dense rows (tests and small examples).
    pub fn from_dense(rows: &[Vec<f64>]) -> Self {
        let mut m = CsrMatrix {
            row_start: vec![0],
            ..Default::default()
        };
        for row in rows {
            for (c, &v) in row.iter().enumerate() {
                if v != 0.0 {
                    m.col.push(c as u32);
                    m.val.push(v as f32);
                }
            }
            m.row_start.push(m.col.len() as u32);
        }
        m
    }
}

/// One row under construction: a dense accumulator over the columns with the list of those
/// touched, so that building a row costs its entries, not the matrix width.
pub struct RowAccumulator {
    value: Vec<f64>,
    seen: Vec<bool>,
    touched: Vec<u32>,
}

impl RowAccumulator {
    fn new(cols: usize) -> Self {
        Self {
            value: vec![0.0; cols],
            seen: vec![false; cols],
            touched: Vec::new(),
        }
    }

    /// Adds v to the entry in column c.
    pub fn add(&mut self, c: u32, v: f64) {
        let k = c as usize;
        if !self.seen[k] {
            self.seen[k] = true;
            self.touched.push(c);
        }
        self.value[k] += v;
    }

    /// Appends the row's entries in column order and clears it.
    fn drain_into(&mut self, col: &mut Vec<u32>, val: &mut Vec<f32>) {
        self.touched.sort_unstable();
        for &c in &self.touched {
            let k = c as usize;
            col.push(c);
            val.push(self.value[k] as f32);
            self.value[k] = 0.0;
            self.seen[k] = false;
        }
        self.touched.clear();
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn multiply_and_diagonal() {
        let m = CsrMatrix::from_dense(&[
            vec![2.0, -1.0, 0.0],
            vec![0.0, 3.0, 1.0],
            vec![1.0, 0.0, 0.0],
        ]);
        let mut y = vec![0.0; 3];
        m.mul(&[1.0, 2.0, 3.0], &mut y);
        assert_eq!(y, vec![0.0, 9.0, 1.0]);
        assert_eq!(m.diagonal(), vec![2.0, 3.0, 0.0]);
        assert_eq!(m.nnz(), 5);
    }

    #[test]
    fn assembly_sums_repeats_sorts_columns_and_can_shrink() {
        let mut m = CsrMatrix::default();
        let mut rhs: Vec<f64> = Vec::new();
        for rows in [3000, 700] {
            // Row r: 2 at (r + 1) mod rows pushed twice, 1 at r, in unsorted order.
            m.assemble(rows, &mut rhs, |r, e| {
                let next = ((r + 1) % rows) as u32;
                e.push((next, 1.0));
                e.push((r as u32, 1.0));
                e.push((next, 1.0));
                r as f64
            });
            assert_eq!(m.rows(), rows);
            assert_eq!(m.nnz(), 2 * rows);
            let mut y = vec![0.0; rows];
            let x: Vec<f64> = (0..rows).map(|k| k as f64).collect();
            m.mul(&x, &mut y);
            for r in 0..rows {
                assert_eq!(y[r], r as f64 + 2.0 * ((r + 1) % rows) as f64);
                let cols = &m.col[m.row_start[r] as usize..m.row_start[r + 1] as usize];
                assert!(cols.windows(2).all(|w| w[0] < w[1]), "row {r}: {cols:?}");
                assert_eq!(rhs[r], r as f64);
            }
        }
    }

    #[test]
    fn single_precision_entries_keep_each_rows_double_precision_sum() {
        // Laplacian-like rows: couplings that single precision cannot hold, and a diagonal
        // of minus their sum, as the PPE builds them. A constant field must map to zero.
        let rows = 500;
        let coupling = |r: usize, k: usize| 0.1 + 1.0 / (3.0 + (r * 7 + k) as f64);
        let build = |r: usize, e: &mut Vec<(u32, f64)>| {
            let mut diagonal = 0.0;
            for k in 1..=4 {
                let c = coupling(r, k);
                e.push((((r + k) % rows) as u32, c));
                diagonal -= c;
            }
            e.push((r as u32, diagonal));
        };
        let mut m = CsrMatrix::default();
        let mut rhs: Vec<()> = Vec::new();
        m.assemble(rows, &mut rhs, build);
        let stored: f64 = m.val[..5].iter().map(|&v| f64::from(v)).sum();
        assert!(
            stored.abs() > 1e-9,
            "the test needs rounded entries: {stored:e}"
        );
        let (constant, mut y) = (vec![1.0e4; rows], vec![0.0; rows]);
        m.mul(&constant, &mut y);
        assert!(y.iter().all(|v| v.abs() < 1e-11), "{:e}", y[0]);
        // The diagonal reads back in double precision, as minus the stored couplings.
        let diagonal = -(1..=4)
            .map(|k| f64::from(coupling(0, k) as f32))
            .sum::<f64>();
        assert!((m.diagonal()[0] - diagonal).abs() < 1e-15);
        // Scaled rows and a shifted diagonal keep their sums exactly too.
        m.scale_row(3, 1.0 / 7.0);
        m.add_to_diagonal(4, 0.25);
        m.mul(&constant, &mut y);
        assert!(y[3].abs() < 1e-11, "{:e}", y[3]);
        assert!((y[4] - 0.25e4).abs() < 1e-11, "{:e}", y[4]);
    }

    #[test]
    fn reassembly_in_place_survives_rows_that_grow_past_their_regions() {
        let mut m = CsrMatrix::default();
        let mut rhs: Vec<f64> = Vec::new();
        let mut largest = 0;
        // The same matrix again (written in place), wider rows (spilled), fewer rows.
        for (rows, width) in [
            (3000, 2),
            (3000, 2),
            (3000, 6),
            (3000, 6),
            (3000, 5),
            (700, 3),
        ] {
            // Row r: 1 at (r + m) mod rows for m < width, each pushed twice, backwards.
            m.assemble(rows, &mut rhs, |r, e| {
                for m in (0..width).rev() {
                    let c = ((r + m) % rows) as u32;
                    e.push((c, 0.5));
                    e.push((c, 0.5));
                }
                -(r as f64)
            });
            assert_eq!((m.rows(), m.nnz()), (rows, width * rows));
            let x: Vec<f64> = (0..rows).map(|k| k as f64).collect();
            let mut y = vec![0.0; rows];
            m.mul(&x, &mut y);
            for r in 0..rows {
                let expected: usize = (0..width).map(|m| (r + m) % rows).sum();
                assert_eq!(y[r], expected as f64, "rows {rows}, width {width}, row {r}");
                let cols = &m.col[m.row_start[r] as usize..m.row_start[r + 1] as usize];
                assert!(cols.windows(2).all(|w| w[0] < w[1]), "row {r}: {cols:?}");
                assert_eq!(rhs[r], -(r as f64));
            }
            // No more room than the headroom and the regions' margins beside the largest matrix
            // so far (a matrix a little smaller keeps the allocation).
            largest = largest.max(width * rows);
            assert!(
                m.col.capacity() <= largest * 5 / 4 + 16 * 64,
                "{}",
                m.col.capacity()
            );
        }
    }

    #[test]
    fn transpose_and_product_match_dense_arithmetic() {
        let a = CsrMatrix::from_dense(&[vec![2.0, -1.0, 0.0], vec![0.0, 3.0, 1.0]]);
        let b = CsrMatrix::from_dense(&[vec![1.0, 0.0], vec![4.0, -2.0], vec![0.0, 5.0]]);
        let t = a.transpose(3);
        assert_eq!(t.rows(), 3);
        let mut y = vec![0.0; 3];
        t.mul(&[1.0, 2.0], &mut y);
        assert_eq!(y, vec![2.0, 5.0, 2.0]);
        // A B = [[-2, 2], [12, -1]]
        let c = a.product(&b, 2);
        let mut z = vec![0.0; 2];
        c.mul(&[1.0, 0.0], &mut z);
        assert_eq!(z, vec![-2.0, 12.0]);
        c.mul(&[0.0, 1.0], &mut z);
        assert_eq!(z, vec![2.0, -1.0]);
    }
}
