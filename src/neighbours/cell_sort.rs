//! The parallel counting sort of the particles into the cells of `Neighbours`' grid: stable,
//! each task over its own span of cells, giving the cell order the scan walks and the particles
//! are stored in.

use super::{Neighbours, SyncPtr};
use crate::buffers;
use crate::vector::Vector;
use rayon::prelude::*;

const CHUNKS_PER_THREAD: usize = 4;

/// The cells from `first` on that one task of the counting sort counts (then offsets) over.
#[derive(Debug, Default)]
pub(super) struct CellSpan {
    first: u32,
    counts: Vec<u32>,
}

impl<const D: usize> Neighbours<D> {
    /// Parallel counting sort of the particles by cell, stable. Each task counts its chunk of
    /// particles over the chunk's own span of cells: the particles are kept in cell order, so
    /// the spans barely overlap and their counters number about the cells, where a histogram of
    /// the whole grid per task (8 × 3.6 × 10⁶ counters in the 10⁶-particle dam break's tall
    /// domain) was zeroed and summed at every rebuild.
    pub(super) fn counting_sort(&mut self, positions: &[Vector<D>]) {
        let n = positions.len();
        let ncells = self.cell_count();
        let mut cell_of = std::mem::take(&mut self.cell_of);
        cell_of.resize(n, 0);
        let this = &*self;
        cell_of
            .par_iter_mut()
            .zip(positions)
            .for_each(|(id, p)| *id = this.linear(&this.cell_coords(p)) as u32);
        let chunks = (rayon::current_num_threads() * CHUNKS_PER_THREAD).max(1);
        let chunk_len = n.div_ceil(chunks).max(1);
        let mut spans = std::mem::take(&mut self.spans);
        spans.resize_with(n.div_ceil(chunk_len), Default::default);
        cell_of
            .par_chunks(chunk_len)
            .zip(spans.par_iter_mut())
            .for_each(|(ids, span)| {
                let (low, high) = ids
                    .iter()
                    .fold((u32::MAX, 0), |(l, h), &id| (l.min(id), h.max(id)));
                span.first = low;
                span.counts.clear();
                span.counts.resize((high - low + 1) as usize, 0);
                // The first sort, of particles not yet in cell order, spans the whole grid.
                buffers::trim(&mut span.counts);
                for &id in ids {
                    span.counts[(id - low) as usize] += 1;
                }
            });
        // The particles of each cell, then their exclusive prefix: where each cell starts.
        self.cell_start.clear();
        self.cell_start.resize(ncells + 1, 0);
        for span in &spans {
            let cells = &mut self.cell_start[span.first as usize..][..span.counts.len()];
            for (total, &count) in cells.iter_mut().zip(&span.counts) {
                *total += count;
            }
        }
        let mut running = 0u32;
        for start in self.cell_start.iter_mut() {
            let count = *start;
            *start = running;
            running += count;
        }
        // Within a cell, each chunk's particles follow those of the chunks before it (so that
        // the sort is stable): the chunks in order take their offsets from the cell's next
        // free slot, which `cell_start` holds meanwhile; that leaves each cell's entry at the
        // next cell's start, and one shift restores the starts.
        for span in spans.iter_mut() {
            let next = &mut self.cell_start[span.first as usize..][..span.counts.len()];
            for (next, slot) in next.iter_mut().zip(span.counts.iter_mut()) {
                let count = *slot;
                *slot = *next;
                *next += count;
            }
        }
        self.cell_start.copy_within(0..ncells, 1);
        self.cell_start[0] = 0;
        self.sorted.resize(n, 0);
        let out = SyncPtr(self.sorted.as_mut_ptr());
        let out = &out;
        cell_of
            .par_chunks(chunk_len)
            .zip(spans.par_iter_mut())
            .enumerate()
            .for_each(|(chunk, (ids, span))| {
                for (local, &id) in ids.iter().enumerate() {
                    let offset = &mut span.counts[(id - span.first) as usize];
                    let slot = *offset;
                    *offset += 1;
                    // Safety: each slot is handed out once by the exclusive prefix above.
                    unsafe { out.write(slot as usize, (chunk * chunk_len + local) as u32) };
                }
            });
        self.cell_of = cell_of;
        self.spans = spans;
    }
}
