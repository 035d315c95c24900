//! The memory budget ([`MeshOptions::max_memory_mb`]) and the reservation of the large arrays.
//!
//! The mesher's memory is counted, not measured: [`Mesher::memory_bytes`] adds up the
//! capacities of the complex's arrays (triangulation included) and of the queues, with element
//! sizes that are the same on every target, so that a budget stops a run at the same
//! insertion natively and in WebAssembly, and every run the same way.
//!
//! The large arrays (cells, points, the complex's per-cell and per-point arrays, the cell
//! queue's positions) grow only here, in steps that the mesher chooses: before an insertion
//! whose new cells or point would not fit ([`Mesher::make_room`], one comparison per
//! insertion otherwise), and once at the start of the volume phase, to the size the criteria
//! and the domain's volume predict ([`Mesher::reserve_for_volume`]). A growth that would take
//! the mesher past its budget is not made: the run stops with [`MeshError::MemoryLimit`]
//! and the partial mesh, whose extraction the budget has left room for.
//!
//! Why not let vectors double: WebAssembly's memory never shrinks and its allocator copies
//! a vector that grows, so a doubling cell array briefly holds three times its old size and
//! leaves the old one behind as a hole. Growing to a good estimate once, and by a quarter
//! after that, keeps the peak near what the mesh needs.
//!
//! [`MeshOptions::max_memory_mb`]: super::MeshOptions::max_memory_mb

use super::{MeshError, Mesher, Phase};
use crate::complex::Complex;
use crate::criteria::SizingField;
use crate::delaunay::CellId;
use crate::geometry::construct;

/// Bytes in a MB of the budget (MiB).
pub const MB: f64 = 1024.0 * 1024.0;

/// Vertices that volume refinement adds per unit of `∫ dV / cell_size³` over `Del|Ω` at the
/// cell scan: measured 0.63-0.69 on the sphere (0.05, 0.025, 0.015), tanglecube, torus,
/// elephant and liver cases of benches/ (radius-edge ratio 2 and 3), rising with the vertex
/// count (the layer along the surface counts for less). A little above, as an
/// underestimate costs more than an overestimate (a growth past the reservation).
const VERTICES_PER_SIZE_VOLUME: f64 = 0.70;
/// Cells (live, the outside's included) that volume refinement adds per unit of the same
/// integral: measured 3.87-4.39 on the same cases (6.0-6.4 per vertex added).
const CELLS_PER_SIZE_VOLUME: f64 = 4.5;
/// Growth of the arrays past the estimate (or without one): a quarter.
const GROWTH_NUM: usize = 5;
const GROWTH_DEN: usize = 4;
/// The smallest growth, in slots.
const MIN_GROWTH: usize = 1024;

/// Bytes of the output mesh extracted from a complex of at most `cells` cells (all counted as
/// tetrahedra), `points` points and `triangles` triangles, with the extraction's own
/// temporary (the new vertex ids): see [`crate::mesh::Mesh::from_complex`].
pub fn extraction_bytes(cells: usize, points: usize, triangles: usize) -> u64 {
    // Positions (3 f64), dimension (u8) and new id (u32) per point; four u32 and a label per
    // tetrahedron; three u32, two side labels and a patch id per triangle.
    points as u64 * (24 + 1 + 4) + cells as u64 * (16 + 4) + triangles as u64 * (12 + 8 + 4)
}

impl Mesher {
    /// Bytes held by the mesher's large structures: the complex (triangulation included,
    /// [`Complex::memory_bytes`]) and the refinement queues. The domain's own data (an
    /// image, a surface's search tree) is not counted.
    pub fn memory_bytes(&self) -> u64 {
        self.complex.as_ref().map_or(0, Complex::memory_bytes) + self.fqueue.memory_bytes() + self.cqueue.memory_bytes()
    }

    /// The budget in bytes, if any.
    fn memory_limit(&self) -> Option<u64> {
        self.options.max_memory_mb.map(|m| (m * MB) as u64)
    }

    /// The highest memory the mesher can reach after growing its arrays to `cells` and
    /// `points` slots and before they grow again: the arrays as grown, the growth that may
    /// happen on its own meanwhile (the surface facets, the queues' heaps and the locate
    /// grid, counted as if all doubled), and the larger of the copy of the old cell array
    /// during its growth and the extraction of the output mesh (the latter with the queues
    /// still there, as when a page takes a snapshot of a running mesh).
    fn projected_peak(&self, cells: usize, points: usize) -> u64 {
        let cx = self.complex.as_ref().expect("complex");
        let tri = cx.triangulation();
        let cells = cells.max(tri.cell_slots());
        let points = points.max(tri.point_slots());
        let grown = self.memory_bytes() + cx.slot_growth_bytes(cells, points) + self.cqueue.id_growth_bytes(cells);
        let on_its_own = cx.facet_growth_bytes()
            + 2 * self.fqueue.memory_bytes()
            + self.cqueue.heap_growth_bytes()
            + tri.grid_growth_bytes(points - tri.num_points());
        let copy = if cells > tri.cell_slots() { tri.cell_slots() as u64 * Complex::slot_bytes().0 } else { 0 };
        let triangles = 2 * cx.num_surface_facets() + 1024;
        let extraction = extraction_bytes(cells, points, triangles);
        grown + on_its_own + copy.max(extraction)
    }

    /// Grows the large arrays to `cells` and `points` slots (and the cell queue's positions
    /// with them).
    fn grow_to(&mut self, cells: usize, points: usize) {
        self.cqueue.reserve_ids(cells);
        let cx = self.complex.as_mut().expect("complex");
        cx.reserve_slots(cells, points);
    }

    /// Checks the memory budget before the insertion prepared in the triangulation (its
    /// cavity) is committed, and makes room for its new cells (at most two per cavity cell,
    /// plus two) and its point when the arrays are full: they grow by a quarter (or to the
    /// volume estimate's size). One comparison when they are not full.
    ///
    /// # Errors
    /// [`MeshError::MemoryLimit`] when the growth would take the mesher past its budget: the
    /// prepared insertion is cancelled and the complex stays as it was (a valid partial mesh
    /// that the budget has room to extract).
    pub(super) fn make_room(&mut self) -> Result<(), MeshError> {
        let cx = self.complex.as_ref().expect("complex");
        let tri = cx.triangulation();
        let need_cells = tri.num_cells() + 2 * tri.cavity().len() + 2;
        let need_points = tri.num_points() + 1;
        let (cs, ps) = (tri.cell_slots(), tri.point_slots());
        if need_cells <= cs && need_points <= ps {
            return Ok(());
        }
        let grow = |slots: usize, need: usize| {
            if need <= slots {
                slots
            } else {
                (slots * GROWTH_NUM / GROWTH_DEN).max(slots + MIN_GROWTH).max(need)
            }
        };
        let cells = grow(cs, need_cells);
        let points = grow(ps, need_points);
        if let Some(limit) = self.memory_limit() {
            if self.projected_peak(cells, points) > limit {
                self.complex.as_mut().expect("complex").triangulation_mut().cancel_insertion();
                return Err(MeshError::MemoryLimit { limit_mb: self.options.max_memory_mb.unwrap_or(0.0) });
            }
        }
        self.grow_to(cells, points);
        Ok(())
    }

    /// Checks that what initialization built fits the budget with room for its extraction.
    ///
    /// # Errors
    /// [`MeshError::MemoryLimit`].
    pub(super) fn check_initial_memory(&self) -> Result<(), MeshError> {
        if let Some(limit) = self.memory_limit() {
            let tri = self.triangulation();
            if self.projected_peak(tri.cell_slots(), tri.point_slots()) > limit {
                return Err(MeshError::MemoryLimit { limit_mb: self.options.max_memory_mb.unwrap_or(0.0) });
            }
        }
        Ok(())
    }

    /// At the start of the volume phase, reserves the large arrays for the mesh the criteria
    /// predict, so that they do not grow during refinement: with a cell size `s`, volume
    /// refinement adds about `0.73 ∫ dV / s³` vertices over `Del|Ω` (the integral is summed
    /// over its cells, the size taken at each cell's orthocenter; for a sizing function, at
    /// most 4096 cells are sampled), and about 4.5 cells per unit of the integral (6.4 per
    /// vertex). Beyond the reservation the arrays grow by a quarter. Nothing is reserved
    /// without a cell size, or when the estimate does not fit the memory budget (the arrays
    /// then grow step by step until the budget stops the run).
    pub(super) fn reserve_for_volume(&mut self) {
        if self.phase != Phase::CellScan && self.phase != Phase::Volume {
            return;
        }
        let Some(size) = self.criteria.cell_size.clone() else { return };
        let Some(cx) = self.complex.as_ref() else { return };
        let tri = cx.triangulation();
        let stride = match size {
            SizingField::Function(_) => (cx.num_domain_cells() / 4096).max(1),
            _ => 1,
        };
        let mut integral = 0.0;
        let mut k = 0usize;
        for (c, v) in tri.finite_cells() {
            let l = cx.cell_label(c.0);
            if l == 0 {
                continue;
            }
            k += 1;
            if k % stride != 0 {
                continue;
            }
            let Some(cc) = tri.orthocenter(CellId(c.0)) else { continue };
            let s = size.at(cc, l);
            if !(s.is_finite() && s > 0.0) {
                continue;
            }
            let p = v.map(|x| tri.point(crate::delaunay::VertexId(x)));
            integral += construct::tet_volume(p[0], p[1], p[2], p[3]).abs() / (s * s * s);
        }
        integral *= stride as f64;
        if !(integral.is_finite() && integral < 1e9) {
            return;
        }
        let points = tri.num_points() + (VERTICES_PER_SIZE_VOLUME * integral) as usize;
        let cells = tri.num_cells() + (CELLS_PER_SIZE_VOLUME * integral) as usize;
        if let Some(limit) = self.memory_limit() {
            if self.projected_peak(cells, points) > limit {
                return;
            }
        }
        self.grow_to(cells, points);
    }
}
