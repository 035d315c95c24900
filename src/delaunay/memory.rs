//! What the triangulation's arrays hold in memory, and reserving them ahead of growth (the
//! memory budget of [`crate::refine::MeshOptions::max_memory_mb`]).
//!
//! Bytes are counted from capacities (what the allocator handed out, used or not) times
//! element sizes that are the same on every target, so that the count, and every decision
//! taken from it, is the same natively and in WebAssembly.

use super::{Bnd, Cell, EdgeSlot, Triangulation};
use crate::geometry::DVec3;
use std::mem::size_of;

/// `capacity * size_of::<T>()` of a vector, as `u64` (wasm32's `usize` cannot count 4 GiB).
#[inline]
pub(crate) fn vec_bytes<T>(v: &Vec<T>) -> u64 {
    v.capacity() as u64 * size_of::<T>() as u64
}

/// Bytes per point slot: position, weight, incident cell, visit mark.
pub(crate) const POINT_SLOT_BYTES: u64 = (size_of::<DVec3>() + size_of::<f64>() + 2 * size_of::<u32>()) as u64;
/// Bytes per cell slot.
pub(crate) const CELL_SLOT_BYTES: u64 = size_of::<Cell>() as u64;

impl Triangulation {
    /// Bytes held by the triangulation's arrays (points, cells, the locate grid, the journal
    /// and the scratch buffers of insertion), from their capacities.
    pub fn memory_bytes(&self) -> u64 {
        let j = &self.journal;
        vec_bytes(&self.pts)
            + vec_bytes(&self.wts)
            + vec_bytes(&self.vcell)
            + vec_bytes(&self.cells)
            + vec_bytes(&self.tested)
            + vec_bytes(&self.ranks)
            + vec_bytes(&self.pending)
            + vec_bytes(&self.hidden)
            + vec_bytes(&self.duplicates)
            + self.grid.as_ref().map_or(0, |g| g.memory_bytes())
            + vec_bytes(&self.cavity)
            + vec_bytes(&self.cavity_from)
            + self.bnd.capacity() as u64 * size_of::<Bnd>() as u64
            + vec_bytes(&self.new_cells)
            + self.edges.slots.capacity() as u64 * size_of::<EdgeSlot>() as u64
            + vec_bytes(&self.vloc)
            + vec_bytes(&self.locs)
            + vec_bytes(&self.etable)
            + vec_bytes(&self.vmark)
            + vec_bytes(&self.newly_hidden)
            + vec_bytes(&j.destroyed)
            + vec_bytes(&j.created)
    }

    /// Cells (live or free) the cell array holds before it must grow.
    #[inline]
    pub fn cell_slots(&self) -> usize {
        self.cells.capacity()
    }

    /// Points the point arrays hold before they must grow.
    #[inline]
    pub fn point_slots(&self) -> usize {
        self.pts.capacity().min(self.wts.capacity()).min(self.vcell.capacity())
    }

    /// Grows the cell array to hold `cells` cells and the point arrays `points` points in
    /// all, exactly (no more; nothing shrinks). A caller that knows how large the
    /// triangulation will get avoids the copies of repeated growth (in WebAssembly, where
    /// memory never shrinks, each one leaves the old array behind as a hole).
    pub fn reserve_slots(&mut self, cells: usize, points: usize) {
        fn exact<T>(v: &mut Vec<T>, n: usize) {
            if n > v.capacity() {
                v.reserve_exact(n - v.len());
            }
        }
        exact(&mut self.pts, points);
        exact(&mut self.wts, points);
        exact(&mut self.vcell, points);
        exact(&mut self.vmark, points);
        exact(&mut self.cells, cells);
    }

    /// The bytes that [`Triangulation::reserve_slots`]`(cells, points)` would add.
    pub fn slot_growth_bytes(&self, cells: usize, points: usize) -> u64 {
        let grow = |cap: usize, n: usize| n.saturating_sub(cap) as u64;
        grow(self.cells.capacity(), cells) * CELL_SLOT_BYTES
            + grow(self.pts.capacity(), points) * size_of::<DVec3>() as u64
            + grow(self.wts.capacity(), points) * size_of::<f64>() as u64
            + grow(self.vcell.capacity(), points) * size_of::<u32>() as u64
            + grow(self.vmark.capacity(), points) * size_of::<u32>() as u64
    }

    /// The bytes the locate grid adds if it refines within the next `insertions`
    /// insertions (0 if it does not, or there is none).
    pub fn grid_growth_bytes(&self, insertions: usize) -> u64 {
        self.grid.as_ref().map_or(0, |g| g.growth_bytes(insertions))
    }
}

impl Triangulation {
    /// The live cells that committing the prepared insertion adds: its cavity's boundary
    /// facets (one new cell each) less the cavity's cells (recycled for the first of them).
    /// The cell array grows only if the live cells then exceed [`Triangulation::cell_slots`].
    pub fn prepared_new_cells(&self) -> usize {
        self.bnd.len().saturating_sub(self.cavity.len())
    }

    /// How many more new cells the prepared insertion makes than the scratch buffers of
    /// insertion hold (per new cell: journal entries, links...), given that the caller's own
    /// scratch buffers hold `room`: those grow to hold them.
    pub fn prepared_scratch_growth(&self, room: usize) -> usize {
        self.bnd.len().saturating_sub(self.new_cells.capacity().min(room))
    }

    /// Forgets a prepared insertion (its conflict zone and the visit marks it left), as if
    /// it had never been prepared.
    pub fn cancel_insertion(&mut self) {
        self.prepared = None;
        self.clear_marks();
    }
}
