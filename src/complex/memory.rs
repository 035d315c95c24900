//! What the complex holds in memory, and reserving its per-cell and per-vertex arrays with the
//! triangulation's (see [`crate::delaunay::Triangulation::memory_bytes`]: capacities times
//! element sizes, the same on every target).

use super::Complex;
use crate::util::FixedMap;
use crate::delaunay::memory::{vec_bytes, CELL_SLOT_BYTES, POINT_SLOT_BYTES};
use crate::domain::Label;
use std::mem::size_of;

/// Bytes of a hash map's table, from its length (not its capacity, which counts the
/// tombstones of removed entries: their number depends on the SIMD group width, 16 natively
/// and 8 in WebAssembly, and the count must be the same on every target): the buckets
/// (a power of two, at least 8/7 of the entries) of one entry and one control byte each,
/// doubled, as a table that has grown by doubling can be up to twice that (it never
/// shrinks).
pub(crate) fn map_bytes<K, V>(m: &FixedMap<K, V>) -> u64 {
    let n = m.len() as u64;
    let buckets = if n == 0 {
        0
    } else if n < 7 {
        8
    } else {
        (n * 8 / 7 + 1).next_power_of_two()
    };
    2 * buckets * (size_of::<(K, V)>() as u64 + 1)
}

/// Bytes of the complex's arrays per cell slot: label, flags, scan position.
pub(crate) const SIDE_BYTES_PER_CELL: u64 = (size_of::<Label>() + size_of::<u8>() + size_of::<u32>()) as u64;
/// Bytes of the complex's arrays per point slot: dimension, feature index.
pub(crate) const SIDE_BYTES_PER_POINT: u64 = (size_of::<u8>() + size_of::<i32>()) as u64;

impl Complex {
    /// Bytes held by the complex: its triangulation ([`crate::delaunay::Triangulation::memory_bytes`]),
    /// the per-cell and per-vertex arrays, the surface facets and their map, the feature
    /// edges, the change lists and the scratch buffers of updates.
    pub fn memory_bytes(&self) -> u64 {
        let ch = &self.changes;
        self.tri.memory_bytes()
            + vec_bytes(&self.clabel)
            + vec_bytes(&self.cflags)
            + vec_bytes(&self.vdim)
            + vec_bytes(&self.vfeature)
            + vec_bytes(&self.facets)
            + vec_bytes(&self.free_facets)
            + map_bytes(&self.facet_of)
            + map_bytes(&self.feature_edges)
            + vec_bytes(&ch.removed_cells)
            + vec_bytes(&ch.removed_facets)
            + vec_bytes(&ch.new_cells)
            + vec_bytes(&ch.new_cell_centers)
            + vec_bytes(&ch.new_facets)
            + vec_bytes(&self.new_pts)
            + vec_bytes(&self.cell_pos)
            + vec_bytes(&self.new_labels)
            + vec_bytes(&self.queries)
            + vec_bytes(&self.query_facets)
            + vec_bytes(&self.results)
    }

    /// The bytes of the arrays that grow with the surface (the facets, their map, the free
    /// list): those grow on their own, by doubling, between the reservations of
    /// [`Complex::reserve_slots`].
    pub fn facet_bytes(&self) -> u64 {
        vec_bytes(&self.facets) + vec_bytes(&self.free_facets) + map_bytes(&self.facet_of)
    }

    /// The new cells that the scratch buffers of an update hold without growing (they are
    /// trimmed after an unusually large insertion: see `Complex::update`).
    pub fn scratch_cells(&self) -> usize {
        self.changes.new_cell_centers.capacity().min(self.changes.new_cells.capacity())
    }

    /// Reserves room for `cells` cells and `points` points in all, in the triangulation
    /// ([`crate::delaunay::Triangulation::reserve_slots`]) and in the complex's own arrays
    /// (exactly, so that they never grow by doubling up to these counts).
    pub fn reserve_slots(&mut self, cells: usize, points: usize) {
        fn exact<T>(v: &mut Vec<T>, n: usize) {
            if n > v.capacity() {
                v.reserve_exact(n - v.len());
            }
        }
        // The side arrays first and the cell array last: the array reallocated last ends
        // up at the top of the heap.
        exact(&mut self.clabel, cells);
        exact(&mut self.cflags, cells);
        exact(&mut self.cell_pos, cells);
        exact(&mut self.vdim, points);
        exact(&mut self.vfeature, points);
        self.tri.reserve_slots(cells, points);
    }

    /// The bytes that [`Complex::reserve_slots`]`(cells, points)` would add.
    pub fn slot_growth_bytes(&self, cells: usize, points: usize) -> u64 {
        let grow = |cap: usize, n: usize| n.saturating_sub(cap) as u64;
        self.tri.slot_growth_bytes(cells, points)
            + grow(self.clabel.capacity(), cells) * size_of::<Label>() as u64
            + grow(self.cflags.capacity(), cells) * size_of::<u8>() as u64
            + grow(self.cell_pos.capacity(), cells) * size_of::<u32>() as u64
            + grow(self.vdim.capacity(), points) * size_of::<u8>() as u64
            + grow(self.vfeature.capacity(), points) * size_of::<i32>() as u64
    }

    /// Bytes per cell slot and per point slot, triangulation and complex together (what
    /// [`Complex::reserve_slots`] costs per slot).
    pub fn slot_bytes() -> (u64, u64) {
        (CELL_SLOT_BYTES + SIDE_BYTES_PER_CELL, POINT_SLOT_BYTES + SIDE_BYTES_PER_POINT)
    }
}
