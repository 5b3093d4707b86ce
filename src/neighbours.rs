//! Neighbour search: a uniform cell grid (cell size ≥ kernel support) with a parallel counting
//! sort, and a CSR pair list holding, for every pair, the displacement and the kernel values.
//! Every kernel sum of a step reads this list; periodic wrapping is resolved once, here.

use crate::kernel::Quintic;
use crate::particles::Kind;
use crate::vector::Vector;
use rayon::prelude::*;

/// The box particles live in, with optional periodic axes.
#[derive(Clone, Copy, Debug)]
pub struct Domain<const D: usize> {
    pub min: Vector<D>,
    pub max: Vector<D>,
    pub periodic: [bool; D],
}

impl<const D: usize> Domain<D> {
    pub fn length(&self) -> Vector<D> {
        self.max - self.min
    }

    /// r_a − r_b, by the minimum image along periodic axes.
    #[inline]
    pub fn displacement(&self, a: &Vector<D>, b: &Vector<D>) -> Vector<D> {
        let mut d = *a - *b;
        for k in 0..D {
            if self.periodic[k] {
                let l = self.max[k] - self.min[k];
                if d[k] > 0.5 * l {
                    d[k] -= l;
                } else if d[k] < -0.5 * l {
                    d[k] += l;
                }
            }
        }
        d
    }

    /// Maps a position back into the box along periodic axes.
    #[inline]
    pub fn wrap(&self, p: &mut Vector<D>) {
        for k in 0..D {
            if self.periodic[k] {
                let l = self.max[k] - self.min[k];
                while p[k] < self.min[k] {
                    p[k] += l;
                }
                while p[k] >= self.max[k] {
                    p[k] -= l;
                }
            }
        }
    }

    pub fn contains(&self, p: &Vector<D>) -> bool {
        (0..D).all(|k| p[k] >= self.min[k] && p[k] <= self.max[k])
    }
}

/// A particle outside the domain box (only possible along non-periodic axes).
#[derive(Debug, Clone, thiserror::Error)]
#[error("particle {index} at {position:?} is outside the domain box")]
pub struct OutsideDomain {
    pub index: usize,
    pub position: Vec<f64>,
}

/// Pairs (i, j) with |r_ij| < support, in CSR form: the neighbours of i are
/// `offsets[i]..offsets[i + 1]`. i itself is not in its own list.
#[derive(Default, Debug)]
pub struct PairList<const D: usize> {
    pub offsets: Vec<u32>,
    pub neighbour: Vec<u32>,
    /// r_ij = r_i − r_j (minimum image).
    pub rij: Vec<Vector<D>>,
    /// W(r_ij).
    pub w: Vec<f64>,
    /// F(r_ij) = (dW/dr)/r, so that ∇_i W_ij = F r_ij.
    pub f: Vec<f64>,
}

impl<const D: usize> PairList<D> {
    #[inline]
    pub fn range(&self, i: usize) -> std::ops::Range<usize> {
        self.offsets[i] as usize..self.offsets[i + 1] as usize
    }
    pub fn pair_count(&self) -> usize {
        self.neighbour.len()
    }

    /// The smallest |r_ij| over pairs whose both particles pass `keep` (∞ if none).
    pub fn closest(&self, keep: impl Fn(usize) -> bool + Sync) -> f64 {
        (0..self.offsets.len().saturating_sub(1))
            .into_par_iter()
            .with_min_len(1024)
            .filter(|&i| keep(i))
            .map(|i| {
                self.range(i)
                    .filter(|&k| keep(self.neighbour[k] as usize))
                    .map(|k| self.rij[k].norm_squared())
                    .fold(f64::INFINITY, f64::min)
            })
            .reduce(|| f64::INFINITY, f64::min)
            .sqrt()
    }
}

/// The cell grid and the pair list, reused between steps to avoid allocation.
#[derive(Debug)]
pub struct Neighbours<const D: usize> {
    pub domain: Domain<D>,
    cells: [usize; D],
    cell_size: Vector<D>,
    cell_of: Vec<u32>,
    /// Particle indices sorted by cell.
    sorted: Vec<u32>,
    /// Start of each cell in `sorted` (length cells + 1).
    cell_start: Vec<u32>,
    pub pairs: PairList<D>,
}

const CHUNKS_PER_THREAD: usize = 4;

struct SyncPtr<T>(*mut T);
unsafe impl<T> Sync for SyncPtr<T> {}
unsafe impl<T> Send for SyncPtr<T> {}
impl<T> SyncPtr<T> {
    /// # Safety
    /// Callers write each index from exactly one thread.
    #[inline]
    unsafe fn write(&self, i: usize, v: T) {
        unsafe { self.0.add(i).write(v) }
    }
}

impl<const D: usize> Neighbours<D> {
    /// A grid over `domain` with cells no smaller than `support`. Periodic axes need at least
    /// three cells so that the minimum image is unique.
    pub fn new(domain: Domain<D>, support: f64) -> Result<Self, String> {
        let len = domain.length();
        let mut cells = [1usize; D];
        let mut cell_size = Vector::zero();
        for k in 0..D {
            if len[k].is_nan() || len[k] <= 0.0 {
                return Err(format!("domain has no extent along axis {k}"));
            }
            let n = (len[k] / support).floor().max(1.0) as usize;
            if domain.periodic[k] && n < 3 {
                return Err(format!(
                    "periodic axis {k} is {:.4} long, less than three kernel supports ({:.4})",
                    len[k],
                    3.0 * support
                ));
            }
            cells[k] = n;
            cell_size[k] = len[k] / n as f64;
        }
        Ok(Self {
            domain,
            cells,
            cell_size,
            cell_of: Vec::new(),
            sorted: Vec::new(),
            cell_start: Vec::new(),
            pairs: PairList::default(),
        })
    }

    pub fn cell_count(&self) -> usize {
        self.cells.iter().product()
    }

    fn cell_coords(&self, p: &Vector<D>) -> [usize; D] {
        std::array::from_fn(|k| {
            let c = ((p[k] - self.domain.min[k]) / self.cell_size[k]).floor();
            (c.max(0.0) as usize).min(self.cells[k] - 1)
        })
    }

    fn linear(&self, c: &[usize; D]) -> usize {
        let mut id = 0;
        for k in (0..D).rev() {
            id = id * self.cells[k] + c[k];
        }
        id
    }

    /// Particle indices in cell order: the order to store particles in for locality.
    pub fn cell_order(&self) -> &[u32] {
        &self.sorted
    }

    /// Sorts particles into cells (parallel counting sort) and builds the pair list for every
    /// particle whose kind is not `Dummy` (dummies need no sums of their own).
    pub fn rebuild(
        &mut self,
        positions: &[Vector<D>],
        kinds: &[Kind],
        kernel: &Quintic<D>,
    ) -> Result<(), OutsideDomain> {
        let n = positions.len();
        if let Some(index) = positions.iter().position(|p| !self.domain.contains(p)) {
            return Err(OutsideDomain {
                index,
                position: positions[index].0.to_vec(),
            });
        }
        self.counting_sort(positions);
        self.build_pairs(positions, kinds, kernel);
        debug_assert_eq!(self.pairs.offsets.len(), n + 1);
        Ok(())
    }

    fn counting_sort(&mut self, positions: &[Vector<D>]) {
        let n = positions.len();
        let ncells = self.cell_count();
        self.cell_of.resize(n, 0);
        let this = &*self;
        let ids: Vec<u32> = positions
            .par_iter()
            .map(|p| this.linear(&this.cell_coords(p)) as u32)
            .collect();
        self.cell_of = ids;

        let chunks = (rayon::current_num_threads() * CHUNKS_PER_THREAD).max(1);
        let chunk_len = n.div_ceil(chunks).max(1);
        let cell_of = &self.cell_of;
        // Per-chunk histograms, in parallel.
        let mut hist: Vec<Vec<u32>> = cell_of
            .par_chunks(chunk_len)
            .map(|c| {
                let mut h = vec![0u32; ncells];
                for &id in c {
                    h[id as usize] += 1;
                }
                h
            })
            .collect();
        // Exclusive prefix over (cell, chunk) so that the sort is stable.
        self.cell_start.clear();
        self.cell_start.resize(ncells + 1, 0);
        let mut running = 0u32;
        for cell in 0..ncells {
            self.cell_start[cell] = running;
            for h in hist.iter_mut() {
                let count = h[cell];
                h[cell] = running;
                running += count;
            }
        }
        self.cell_start[ncells] = running;
        self.sorted.resize(n, 0);
        let out = SyncPtr(self.sorted.as_mut_ptr());
        let out = &out;
        self.cell_of
            .par_chunks(chunk_len)
            .zip(hist.par_iter_mut())
            .enumerate()
            .for_each(|(chunk, (ids, offsets))| {
                for (local, &id) in ids.iter().enumerate() {
                    let slot = offsets[id as usize];
                    offsets[id as usize] += 1;
                    // Safety: each slot is handed out once by the exclusive prefix above.
                    unsafe { out.write(slot as usize, (chunk * chunk_len + local) as u32) };
                }
            });
    }

    /// The cells around `cell` (itself included), each once, with the shift that puts their
    /// particles at the minimum image: r_ij = (r_i − r_j) + shift, the shift non-zero only
    /// across a periodic boundary. `new` gives a periodic axis at least three cells, so no two
    /// offsets land on one cell.
    fn stencil(&self, cell: [usize; D], mut visit: impl FnMut(usize, Vector<D>)) {
        let period = self.domain.length();
        'offsets: for combo in 0..3usize.pow(D as u32) {
            let mut rem = combo;
            let mut neighbour = [0usize; D];
            let mut shift = Vector::zero();
            for k in 0..D {
                let v = cell[k] as i64 + (rem % 3) as i64 - 1;
                rem /= 3;
                let n = self.cells[k] as i64;
                neighbour[k] = if v < 0 || v >= n {
                    if !self.domain.periodic[k] {
                        continue 'offsets;
                    }
                    // Below the first cell lies the last one, a period away: r_i − r_j ≈ −L.
                    shift[k] = if v < 0 { period[k] } else { -period[k] };
                    v.rem_euclid(n) as usize
                } else {
                    v as usize
                };
            }
            visit(self.linear(&neighbour), shift);
        }
    }

    /// The grid coordinates of a cell's linear index.
    fn coords(&self, mut cell: usize) -> [usize; D] {
        std::array::from_fn(|k| {
            let c = cell % self.cells[k];
            cell /= self.cells[k];
            c
        })
    }

    /// Calls `sink(i, pairs)` for every particle i that is not a dummy, with its pairs
    /// (j, r_ij, |r_ij|²) within `support`, cell by cell in parallel: the positions of a cell's
    /// stencil are gathered once into a contiguous buffer that all its particles scan. The pairs
    /// of i come in a fixed order (stencil cells, then cell order), whatever the thread count.
    fn for_each_particle_pairs(
        &self,
        positions: &[Vector<D>],
        kinds: &[Kind],
        support: f64,
        sink: impl Fn(usize, &[(u32, Vector<D>, f64)]) + Sync,
    ) {
        let support2 = support * support;
        (0..self.cell_count())
            .into_par_iter()
            .with_min_len(16)
            .for_each_init(CellScan::<D>::default, |scan, cell| {
                let members = &self.sorted
                    [self.cell_start[cell] as usize..self.cell_start[cell + 1] as usize];
                if members.iter().all(|&i| kinds[i as usize] == Kind::Dummy) {
                    return;
                }
                scan.gather(self, cell, positions);
                for &i in members {
                    let i = i as usize;
                    if kinds[i] != Kind::Dummy {
                        scan.pairs_of(i, positions[i], support2);
                        sink(i, &scan.hits);
                    }
                }
            });
    }

    fn build_pairs(&mut self, positions: &[Vector<D>], kinds: &[Kind], kernel: &Quintic<D>) {
        let n = positions.len();
        let mut offsets = std::mem::take(&mut self.pairs.offsets);
        offsets.clear();
        offsets.resize(n + 1, 0);
        // Counts first, at offsets[i + 1], then their running sum.
        let counts = SyncPtr(offsets[1..].as_mut_ptr());
        let counts = &counts;
        self.for_each_particle_pairs(positions, kinds, kernel.support(), |i, hits| {
            // Safety: each particle belongs to one cell, visited once.
            unsafe { counts.write(i, hits.len() as u32) }
        });
        for i in 0..n {
            offsets[i + 1] += offsets[i];
        }
        let total = offsets[n] as usize;
        let pairs = &mut self.pairs;
        pairs.neighbour.resize(total, 0);
        pairs.rij.resize(total, Vector::zero());
        pairs.w.resize(total, 0.0);
        pairs.f.resize(total, 0.0);
        let nb = SyncPtr(pairs.neighbour.as_mut_ptr());
        let rij = SyncPtr(pairs.rij.as_mut_ptr());
        let w = SyncPtr(pairs.w.as_mut_ptr());
        let f = SyncPtr(pairs.f.as_mut_ptr());
        let (nb, rij, w, f) = (&nb, &rij, &w, &f);
        let offsets_ref = &offsets;
        self.for_each_particle_pairs(positions, kinds, kernel.support(), |i, hits| {
            let first = offsets_ref[i] as usize;
            for (slot, &(j, d, r2)) in (first..).zip(hits) {
                let (kernel_w, kernel_f) = kernel.w_and_f(r2.sqrt());
                // Safety: slots offsets[i]..offsets[i+1] belong to particle i alone.
                unsafe {
                    nb.write(slot, j);
                    rij.write(slot, d);
                    w.write(slot, kernel_w);
                    f.write(slot, kernel_f);
                }
            }
        });
        self.pairs.offsets = offsets;
    }
}

/// One thread's buffers for scanning a cell: the positions and indices of its stencil's
/// particles (shifted to their minimum image) and the pairs of the particle being scanned.
#[derive(Default)]
struct CellScan<const D: usize> {
    positions: Vec<Vector<D>>,
    indices: Vec<u32>,
    /// End in `positions` of each stencil cell, with that cell's periodic shift.
    segments: Vec<(usize, Vector<D>)>,
    hits: Vec<(u32, Vector<D>, f64)>,
}

impl<const D: usize> CellScan<D> {
    fn gather(&mut self, grid: &Neighbours<D>, cell: usize, positions: &[Vector<D>]) {
        self.positions.clear();
        self.indices.clear();
        self.segments.clear();
        grid.stencil(grid.coords(cell), |c, shift| {
            let members =
                &grid.sorted[grid.cell_start[c] as usize..grid.cell_start[c + 1] as usize];
            self.positions
                .extend(members.iter().map(|&j| positions[j as usize]));
            self.indices.extend_from_slice(members);
            self.segments.push((self.positions.len(), shift));
        });
    }

    /// The gathered particles within the support of particle i at `at`, into `hits`.
    fn pairs_of(&mut self, i: usize, at: Vector<D>, support2: f64) {
        self.hits.clear();
        let mut begin = 0;
        for &(end, shift) in &self.segments {
            for (&j, &r) in self.indices[begin..end]
                .iter()
                .zip(&self.positions[begin..end])
            {
                let d = (at - r) + shift;
                let r2 = d.norm_squared();
                if r2 < support2 && j as usize != i {
                    self.hits.push((j, d, r2));
                }
            }
            begin = end;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn lattice(nx: usize, ny: usize, dx: f64) -> Vec<Vector<2>> {
        let mut v = Vec::new();
        for j in 0..ny {
            for i in 0..nx {
                v.push(Vector([(i as f64 + 0.5) * dx, (j as f64 + 0.5) * dx]));
            }
        }
        v
    }

    fn brute_force(p: &[Vector<2>], domain: &Domain<2>, support: f64) -> Vec<Vec<usize>> {
        (0..p.len())
            .map(|i| {
                let mut v: Vec<usize> = (0..p.len())
                    .filter(|&j| j != i && domain.displacement(&p[i], &p[j]).norm() < support)
                    .collect();
                v.sort();
                v
            })
            .collect()
    }

    #[test]
    fn matches_brute_force_with_and_without_periodicity() {
        let dx = 0.1;
        let kernel = Quintic::<2>::new(1.3 * dx);
        let mut pos = lattice(20, 15, dx);
        // Jitter deterministically so that distances are not all on the lattice.
        for (k, p) in pos.iter_mut().enumerate() {
            p[0] += 0.02 * ((k * 7919) % 13) as f64 / 13.0;
            p[1] += 0.02 * ((k * 104729) % 11) as f64 / 11.0;
        }
        for periodic in [[false, false], [true, false], [true, true]] {
            let domain = Domain {
                min: Vector([0.0, 0.0]),
                max: Vector([2.0, 1.5]),
                periodic,
            };
            let kinds = vec![Kind::Fluid; pos.len()];
            let mut nb = Neighbours::new(domain, kernel.support()).unwrap();
            nb.rebuild(&pos, &kinds, &kernel).unwrap();
            let reference = brute_force(&pos, &domain, kernel.support());
            for (i, expected) in reference.iter().enumerate() {
                let mut got: Vec<usize> = nb
                    .pairs
                    .range(i)
                    .map(|s| nb.pairs.neighbour[s] as usize)
                    .collect();
                got.sort();
                assert_eq!(&got, expected, "particle {i}, periodic {periodic:?}");
            }
            let order = nb.cell_order();
            let mut sorted = order.to_vec();
            sorted.sort();
            assert_eq!(sorted, (0..pos.len() as u32).collect::<Vec<_>>());
        }
    }

    #[test]
    fn interior_lattice_particle_has_44_neighbours() {
        let dx = 1.0;
        let kernel = Quintic::<2>::new(1.3 * dx);
        let pos = lattice(21, 21, dx);
        let domain = Domain {
            min: Vector([0.0, 0.0]),
            max: Vector([21.0, 21.0]),
            periodic: [false; 2],
        };
        let mut nb = Neighbours::new(domain, kernel.support()).unwrap();
        nb.rebuild(&pos, &vec![Kind::Fluid; pos.len()], &kernel)
            .unwrap();
        let centre = 10 * 21 + 10;
        assert_eq!(nb.pairs.range(centre).len(), 44);
    }

    #[test]
    fn particle_outside_the_box_is_reported() {
        let kernel = Quintic::<2>::new(0.13);
        let domain = Domain {
            min: Vector([0.0, 0.0]),
            max: Vector([1.0, 1.0]),
            periodic: [false; 2],
        };
        let mut nb = Neighbours::new(domain, kernel.support()).unwrap();
        let err = nb
            .rebuild(
                &[Vector([0.5, 0.5]), Vector([1.5, 0.5])],
                &[Kind::Fluid; 2],
                &kernel,
            )
            .unwrap_err();
        assert_eq!(err.index, 1);
    }
}
