//! Neighbour search: a uniform cell grid (cells at least half the kernel support plus a 1 %
//! skin, so that the candidates are the 5 × 5 cells around a particle, 6.25 supports² in 2D
//! where cells of a whole support give 9) with a parallel counting sort (`cell_sort`), filling the CSR pair list (`pair_list`) with the kernel values of every
//! pair and the positions it was filled at, from which a pair's minimum-image displacement
//! (`domain`) is recomputed where it is used. Every kernel sum of a step reads this list.
//! Within a step the list at rⁿ⁺¹ is refreshed from the pairs the scan at r* kept, without a
//! second scan of the cells.

mod cell_sort;
mod domain;
mod pair_list;

use cell_sort::CellSpan;

pub use domain::{Domain, OutsideDomain};
pub use pair_list::PairList;

use crate::buffers;
use crate::kernel::Quintic;
use crate::particles::Kind;
use crate::vector::Vector;
use rayon::prelude::*;

/// The cell grid and the pair list, reused between steps to avoid allocation.
#[derive(Debug)]
pub struct Neighbours<const D: usize> {
    pub domain: Domain<D>,
    cells: [usize; D],
    cell_size: Vector<D>,
    cell_of: Vec<u32>,
    /// Per task of the counting sort, the counters of its span of cells.
    spans: Vec<CellSpan>,
    /// Particle indices sorted by cell.
    sorted: Vec<u32>,
    /// Start of each cell in `sorted` (length cells + 1).
    cell_start: Vec<u32>,
    pub pairs: PairList<D>,
    /// Per chunk of `PAIR_CHUNK` particles, the neighbours the last scan of the cells found
    /// within the support plus the skin, particle by particle in scan order.
    found: Vec<Vec<u32>>,
    /// How many of `found` belong to each particle.
    found_counts: Vec<u32>,
    /// Neighbour count of every particle within the support.
    counts: Vec<u32>,
    /// Positions at the last scan.
    scanned_at: Vec<Vector<D>>,
}

/// Cells per reach (the support and its skin) along an axis: the candidates of a particle are
/// the cells within `CELLS_PER_REACH` of its own.
const CELLS_PER_REACH: usize = 2;
/// Cells per axis of the stencil of candidate cells.
const STENCIL: usize = 2 * CELLS_PER_REACH + 1;

/// Particles per task of the pair build: small enough to balance two threads on 10⁴ particles.
const PAIR_CHUNK: usize = 256;

/// A scan of the cells also keeps the pairs within this share of the support beyond it, so
/// that `refresh` can rebuild the list from them alone while no particle has moved more than
/// half the skin: between the predictor and the corrector of a step the positions differ by
/// (uⁿ⁺¹ − uⁿ)Δt/2, a small fraction of dx.
pub const SKIN: f64 = 0.01;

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

    /// # Safety
    /// Callers hand out each index to one slice at a time, within the allocation.
    #[allow(clippy::mut_from_ref)]
    #[inline]
    unsafe fn slice(&self, start: usize, len: usize) -> &mut [T] {
        unsafe { std::slice::from_raw_parts_mut(self.0.add(start), len) }
    }
}

impl<const D: usize> Neighbours<D> {
    /// A grid over `domain` with cells no smaller than `support` and its skin over
    /// `CELLS_PER_REACH`. Periodic axes need at least three supports (`STENCIL` cells and
    /// more) so that the minimum image is unique and the stencil's offsets never meet.
    pub fn new(domain: Domain<D>, support: f64) -> Result<Self, String> {
        let len = domain.length();
        let mut cells = [1usize; D];
        let mut cell_size = Vector::zero();
        for k in 0..D {
            if len[k].is_nan() || len[k] <= 0.0 {
                return Err(format!("domain has no extent along axis {k}"));
            }
            let reaches = (len[k] / (support * (1.0 + SKIN))).floor();
            if domain.periodic[k] && reaches < 3.0 {
                return Err(format!(
                    "periodic axis {k} is {:.4} long, less than three kernel supports and their skin ({:.4})",
                    len[k],
                    3.0 * support * (1.0 + SKIN)
                ));
            }
            let n = (reaches * CELLS_PER_REACH as f64).max(1.0) as usize;
            cells[k] = n;
            cell_size[k] = len[k] / n as f64;
        }
        Ok(Self {
            domain,
            cells,
            cell_size,
            cell_of: Vec::new(),
            spans: Vec::new(),
            sorted: Vec::new(),
            cell_start: Vec::new(),
            pairs: PairList::new(domain),
            found: Vec::new(),
            found_counts: Vec::new(),
            counts: Vec::new(),
            scanned_at: Vec::new(),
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

    /// Particle indices in cell order as of the last `rebuild`: the order to store particles in
    /// for locality.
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
        self.check_inside(positions)?;
        self.counting_sort(positions);
        self.scan(positions, kinds, kernel);
        self.fill(positions, kernel);
        Ok(())
    }

    /// The pair list of the particles of the last `rebuild` (the same particles in the same
    /// order, with the same kinds and kernel), after they moved: from the pairs its scan kept if
    /// no particle has moved more than half the skin since (so no |r_ij| has shrunk by more than
    /// the skin), else by a new `rebuild`. The pairs are those a `rebuild` finds, in the order of
    /// the last scan. Returns whether it served.
    pub fn refresh(
        &mut self,
        positions: &[Vector<D>],
        kinds: &[Kind],
        kernel: &Quintic<D>,
    ) -> Result<bool, OutsideDomain> {
        let half_skin2 = (0.5 * SKIN * kernel.support()).powi(2);
        let domain = self.domain;
        let moved2 = if self.scanned_at.len() == positions.len() {
            positions
                .par_iter()
                .zip(&self.scanned_at)
                .map(|(now, then)| domain.displacement(now, then).norm_squared())
                .reduce(|| 0.0, f64::max)
        } else {
            f64::INFINITY
        };
        if moved2 > half_skin2 {
            self.rebuild(positions, kinds, kernel)?;
            return Ok(false);
        }
        self.check_inside(positions)?;
        let support2 = kernel.support().powi(2);
        let (found, found_counts) = (&self.found, &self.found_counts);
        self.counts
            .par_chunks_mut(PAIR_CHUNK)
            .zip(found_counts.par_chunks(PAIR_CHUNK))
            .zip(found.par_iter())
            .enumerate()
            .for_each(|(chunk, ((counts, found_counts), list))| {
                for (count, (i, kept)) in
                    counts.iter_mut().zip(kept_lists(chunk, list, found_counts))
                {
                    *count = kept
                        .iter()
                        .filter(|&&j| {
                            domain
                                .displacement(&positions[i], &positions[j as usize])
                                .norm_squared()
                                < support2
                        })
                        .count() as u32;
                }
            });
        self.fill(positions, kernel);
        Ok(true)
    }

    fn check_inside(&self, positions: &[Vector<D>]) -> Result<(), OutsideDomain> {
        match positions.iter().position(|p| !self.domain.contains(p)) {
            Some(index) => Err(OutsideDomain {
                index,
                position: positions[index].0.to_vec(),
            }),
            None => Ok(()),
        }
    }

    /// Calls `visit(j)` for every particle in the cells around `p` (each j once), cell by cell
    /// with axis 0 fastest. Axis 0 is the fastest-varying in the linear cell index, so the
    /// cells of one row are one run of `sorted` unless the row wraps around a periodic axis.
    /// Periodic axes have more than `STENCIL` cells (`new`), so the offsets never meet.
    #[inline]
    fn for_each_candidate(&self, p: &Vector<D>, mut visit: impl FnMut(usize)) {
        let c = self.cell_coords(p);
        let neighbour_coord = |k: usize, offset: i64| -> Option<usize> {
            let v = c[k] as i64 + offset;
            let nk = self.cells[k] as i64;
            if (0..nk).contains(&v) {
                Some(v as usize)
            } else if self.domain.periodic[k] {
                Some(v.rem_euclid(nk) as usize)
            } else {
                None
            }
        };
        let mut visit_cells = |first: usize, last: usize| {
            let (start, end) = (self.cell_start[first], self.cell_start[last + 1]);
            for s in start..end {
                visit(self.sorted[s as usize] as usize);
            }
        };
        let offset = |o: usize| o as i64 - CELLS_PER_REACH as i64;
        let row_xs: [Option<usize>; STENCIL] =
            std::array::from_fn(|o| neighbour_coord(0, offset(o)));
        let rows = STENCIL.pow(D as u32 - 1);
        'rows: for row in 0..rows {
            let mut rem = row;
            let mut coords = [0usize; D];
            for (k, coord) in coords.iter_mut().enumerate().skip(1) {
                match neighbour_coord(k, offset(rem % STENCIL)) {
                    Some(v) => *coord = v,
                    None => continue 'rows,
                }
                rem /= STENCIL;
            }
            // The row's cell at x = 0.
            let row_start = self.linear(&coords);
            let mut run: Option<(usize, usize)> = None;
            for x in row_xs.iter().flatten() {
                let cell = row_start + x;
                run = match run {
                    Some((first, last)) if cell == last + 1 => Some((first, cell)),
                    Some((first, last)) => {
                        visit_cells(first, last);
                        Some((cell, cell))
                    }
                    None => Some((cell, cell)),
                };
            }
            if let Some((first, last)) = run {
                visit_cells(first, last);
            }
        }
    }

    /// Scans the cells around every non-dummy particle, in chunks of `PAIR_CHUNK` particles,
    /// keeps (in `found`) the neighbours within the support plus the skin, and counts those
    /// within the support.
    fn scan(&mut self, positions: &[Vector<D>], kinds: &[Kind], kernel: &Quintic<D>) {
        let n = positions.len();
        let support2 = kernel.support().powi(2);
        let reach2 = (kernel.support() * (1.0 + SKIN)).powi(2);
        // An axis of one cell holds every particle of its range, however short.
        debug_assert!((0..D).all(|k| self.cells[k] == 1
            || self.cell_size[k] * CELLS_PER_REACH as f64
                >= kernel.support() * (1.0 + SKIN) * (1.0 - 1e-12)));
        let domain = self.domain;
        let mut found = std::mem::take(&mut self.found);
        found.resize_with(n.div_ceil(PAIR_CHUNK), Vec::new);
        let mut found_counts = std::mem::take(&mut self.found_counts);
        found_counts.resize(n, 0);
        let mut counts = std::mem::take(&mut self.counts);
        counts.resize(n, 0);
        let this = &*self;
        counts
            .par_chunks_mut(PAIR_CHUNK)
            .zip(found_counts.par_chunks_mut(PAIR_CHUNK))
            .zip(found.par_iter_mut())
            .enumerate()
            .for_each(|(chunk, ((counts, found_counts), list))| {
                list.clear();
                for (local, (count, kept)) in counts.iter_mut().zip(found_counts).enumerate() {
                    let i = chunk * PAIR_CHUNK + local;
                    let before = list.len();
                    let mut within = 0;
                    if kinds[i] != Kind::Dummy {
                        this.for_each_candidate(&positions[i], |j| {
                            if j == i {
                                return;
                            }
                            let r2 = domain
                                .displacement(&positions[i], &positions[j])
                                .norm_squared();
                            if r2 < reach2 {
                                list.push(j as u32);
                                within += u32::from(r2 < support2);
                            }
                        });
                    }
                    *kept = (list.len() - before) as u32;
                    *count = within;
                }
                buffers::trim(list);
            });
        self.counts = counts;
        self.found = found;
        self.found_counts = found_counts;
        self.scanned_at.clear();
        self.scanned_at.extend_from_slice(positions);
    }

    /// Writes the CSR pair list (W, F, and the positions r_ij is taken from) from the kept
    /// neighbours within the support, whose counts `counts` holds.
    fn fill(&mut self, positions: &[Vector<D>], kernel: &Quintic<D>) {
        let n = positions.len();
        let support2 = kernel.support().powi(2);
        let domain = self.domain;
        let mut offsets = std::mem::take(&mut self.pairs.offsets);
        offsets.clear();
        offsets.reserve(n + 1);
        let mut running = 0u32;
        offsets.push(0);
        for &c in &self.counts {
            running += c;
            offsets.push(running);
        }
        let total = running as usize;
        let pairs = &mut self.pairs;
        buffers::resize_with_headroom(&mut pairs.neighbour, total, 0);
        buffers::resize_with_headroom(&mut pairs.w, total, 0.0);
        buffers::resize_with_headroom(&mut pairs.f, total, 0.0);
        let nb = SyncPtr(pairs.neighbour.as_mut_ptr());
        let w = SyncPtr(pairs.w.as_mut_ptr());
        let f = SyncPtr(pairs.f.as_mut_ptr());
        let (nb, w, f) = (&nb, &w, &f);
        let offsets_ref = &offsets;
        self.found
            .par_iter()
            .zip(self.found_counts.par_chunks(PAIR_CHUNK))
            .enumerate()
            .for_each_init(
                || (Vec::new(), Vec::new()),
                |(within, r2s), (chunk, (list, found_counts))| {
                    for (i, kept) in kept_lists(chunk, list, found_counts) {
                        // The pairs within the support and their r², then their kernel values
                        // in a loop of their own: without the gathers and the test, it runs
                        // two pairs at a time.
                        within.clear();
                        r2s.clear();
                        for &j in kept {
                            let r2 = domain
                                .displacement(&positions[i], &positions[j as usize])
                                .norm_squared();
                            if r2 < support2 {
                                within.push(j);
                                r2s.push(r2);
                            }
                        }
                        let (first, len) = (offsets_ref[i] as usize, within.len());
                        // The counts and this filter test the same r²; the slices rely on it.
                        assert_eq!(first + len, offsets_ref[i + 1] as usize);
                        // Safety: slots offsets[i]..offsets[i+1] belong to particle i alone.
                        let (nb, w, f) = unsafe {
                            (
                                nb.slice(first, len),
                                w.slice(first, len),
                                f.slice(first, len),
                            )
                        };
                        nb.copy_from_slice(within);
                        for ((w, f), &r2) in w.iter_mut().zip(f.iter_mut()).zip(r2s.iter()) {
                            let (kernel_w, kernel_f) = kernel.w_and_f(r2.sqrt());
                            (*w, *f) = (kernel_w as f32, kernel_f as f32);
                        }
                    }
                },
            );
        self.pairs.offsets = offsets;
        self.pairs.filled_at.clear();
        self.pairs.filled_at.extend_from_slice(positions);
    }
}

/// Each particle of chunk `chunk` with its kept neighbours: its stretch of the chunk's `list`,
/// `found_counts` long.
fn kept_lists<'a>(
    chunk: usize,
    list: &'a [u32],
    found_counts: &'a [u32],
) -> impl Iterator<Item = (usize, &'a [u32])> + 'a {
    let mut cursor = 0;
    found_counts.iter().enumerate().map(move |(local, &kept)| {
        let kept_list = &list[cursor..cursor + kept as usize];
        cursor += kept as usize;
        (chunk * PAIR_CHUNK + local, kept_list)
    })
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
            // r_ij is the minimum image at the positions of the fill, F its kernel factor
            // (stored in single precision); the pairs across a periodic boundary are among them.
            let mut across = 0;
            for i in 0..pos.len() {
                for k in nb.pairs.range(i) {
                    let j = nb.pairs.neighbour[k] as usize;
                    let r = nb.pairs.rij(i, k);
                    assert_eq!(r, domain.displacement(&pos[i], &pos[j]));
                    assert_eq!(nb.pairs.f(k), f64::from(kernel.f(r.norm()) as f32));
                    across += usize::from(r != pos[i] - pos[j]);
                }
            }
            assert_eq!(across > 0, periodic.contains(&true), "{periodic:?}");
            let order = nb.cell_order();
            let mut sorted = order.to_vec();
            sorted.sort();
            assert_eq!(sorted, (0..pos.len() as u32).collect::<Vec<_>>());
        }
    }

    #[test]
    fn cell_order_is_the_stable_sort_by_cell_in_any_starting_order() {
        let dx = 0.1;
        let kernel = Quintic::<2>::new(1.3 * dx);
        let domain = Domain {
            min: Vector([0.0, 0.0]),
            max: Vector([4.0, 3.0]),
            periodic: [false, false],
        };
        let mut nb = Neighbours::new(domain, kernel.support()).unwrap();
        // Scrambled (each task's span of cells is the whole grid), then in the cell order
        // found (spans barely overlap), with two particles per cell so ties need the stable order.
        let base = lattice(38, 28, dx);
        let mut pos: Vec<Vector<2>> = (0..base.len() * 2)
            .map(|k| base[(k * 7919) % base.len()] + Vector([0.001 * (k % 2) as f64, 0.0]))
            .collect();
        for _ in 0..2 {
            let kinds = vec![Kind::Fluid; pos.len()];
            nb.rebuild(&pos, &kinds, &kernel).unwrap();
            let cell = |k: &u32| nb.linear(&nb.cell_coords(&pos[*k as usize]));
            let mut expected: Vec<u32> = (0..pos.len() as u32).collect();
            expected.sort_by_key(cell);
            assert_eq!(nb.cell_order(), &expected[..]);
            for (c, w) in nb.cell_start.windows(2).enumerate() {
                let members = &nb.cell_order()[w[0] as usize..w[1] as usize];
                assert!(members.iter().all(|k| cell(k) == c), "cell {c}");
            }
            pos = nb.cell_order().iter().map(|&k| pos[k as usize]).collect();
        }
    }

    /// Each particle's neighbours with their r_ij, W and F, sorted by neighbour index.
    fn pairs_by_particle(nb: &Neighbours<2>) -> Vec<Vec<(u32, [f64; 4])>> {
        let p = &nb.pairs;
        (0..p.offsets.len() - 1)
            .map(|i| {
                let mut v: Vec<(u32, [f64; 4])> = p
                    .range(i)
                    .map(|k| {
                        (
                            p.neighbour[k],
                            [p.rij(i, k)[0], p.rij(i, k)[1], p.w(k), p.f(k)],
                        )
                    })
                    .collect();
                v.sort_by_key(|e| e.0);
                v
            })
            .collect()
    }

    #[test]
    fn refresh_finds_the_pairs_of_a_rebuild_and_rescans_after_a_long_move() {
        let dx = 0.1;
        let kernel = Quintic::<2>::new(1.3 * dx);
        let support = kernel.support();
        let domain = Domain {
            min: Vector([0.0, 0.0]),
            max: Vector([2.0, 2.5]),
            periodic: [true, false],
        };
        let mut pos = lattice(20, 12, dx);
        // A pair just outside the support, which will close in across it.
        let gap = support * (1.0 + 0.9 * SKIN);
        pos.push(Vector([1.0 - 0.5 * gap, 2.0]));
        pos.push(Vector([1.0 + 0.5 * gap, 2.0]));
        let kinds = vec![Kind::Fluid; pos.len()];
        let mut nb = Neighbours::new(domain, support).unwrap();
        nb.rebuild(&pos, &kinds, &kernel).unwrap();
        let last = pos.len() - 1;
        assert_eq!(nb.pairs.range(last).len(), 0);
        // Every particle moves by just under half the skin: rows in opposite directions, across
        // the periodic boundary, and the pair toward each other.
        let step = 0.99 * 0.5 * SKIN * support;
        for (k, p) in pos.iter_mut().enumerate().take(last - 1) {
            let sign = if (k / 20) % 2 == 0 { 1.0 } else { -1.0 };
            p[0] = (p[0] + step * sign).rem_euclid(2.0);
        }
        pos[last - 1][0] += step;
        pos[last][0] -= step;
        let mut fresh = Neighbours::new(domain, support).unwrap();
        fresh.rebuild(&pos, &kinds, &kernel).unwrap();
        assert!(
            nb.refresh(&pos, &kinds, &kernel).unwrap(),
            "the scan should serve"
        );
        assert_eq!(nb.pairs.range(last).len(), 1, "the pair has closed in");
        assert_eq!(pairs_by_particle(&nb), pairs_by_particle(&fresh));
        // One particle moving a whole dx: the list is scanned again.
        pos[45][0] += dx;
        fresh.rebuild(&pos, &kinds, &kernel).unwrap();
        assert!(!nb.refresh(&pos, &kinds, &kernel).unwrap());
        assert_eq!(pairs_by_particle(&nb), pairs_by_particle(&fresh));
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
