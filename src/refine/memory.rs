//! The memory budget ([`MeshOptions::max_memory_mb`]) and the reservation of the large arrays.
//!
//! The mesher's memory is counted, not measured: [`Mesher::memory_bytes`] adds up the
//! capacities of the complex's arrays (triangulation included) and of the queues, with element
//! sizes that are the same on every target, so that a budget stops a run at the same
//! insertion natively and in WebAssembly, and every run the same way.
//!
//! The large arrays (cells, points, the complex's per-cell and per-point arrays, the cell
//! queue's positions and heap) grow only here, in steps that the mesher chooses: before an insertion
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
/// Bytes that the scratch buffers of an insertion and of the complex's update grow by per
/// new cell beyond the largest insertion so far (see
/// [`crate::delaunay::Triangulation::prepared_scratch_growth`]): measured about 280 on the
/// sphere (the first volume insertion there has a cavity of 9,276 cells), with room for
/// the buffers' doubling.
const SCRATCH_BYTES_PER_NEW_CELL: u64 = 512;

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
    /// happen on its own meanwhile, and the larger of the copy of the old cell array during
    /// its growth and the extraction of the output mesh (the latter with the queues still
    /// there, as when a page takes a snapshot of a running mesh).
    ///
    /// What grows on its own: the surface (facets, their map, the facet queue) grows with
    /// the points during surface refinement, by the ratio `r` of the new point slots to the
    /// points now, so that a vector of capacity `cap` reaches at most `k cap` with `k` the
    /// power of two at or above `r` (at least 2: one doubling in any case), and peaks at
    /// `1.5 k cap` while its last doubling copies; the grid's refinements are counted
    /// exactly. The cell queue is reserved with the cell slots (it held up to 0.84 of the
    /// cells on the sphere at 0.007: doubling it would cost more).
    fn projected_peak(&self, cells: usize, points: usize) -> u64 {
        let cx = self.complex.as_ref().expect("complex");
        let tri = cx.triangulation();
        let cells = cells.max(tri.cell_slots());
        let points = points.max(tri.point_slots());
        let grown = self.memory_bytes() + cx.slot_growth_bytes(cells, points) + self.cqueue.all_growth_bytes(cells);
        // The surface grows with the points while the surface is refined, and little after
        // (volume refinement refines only the facets that its points encroach). The cell
        // queue has room for every cell slot (it grows with them): it never grows on its own.
        let ratio = |new: usize, now: usize| (new as f64 / now.max(1) as f64).max(1.0);
        let r_surface = match self.phase {
            Phase::Init | Phase::Surface => ratio(points, tri.num_points()),
            _ => 1.0,
        };
        let k = |r: f64| ((r.ceil() as u64).next_power_of_two()).max(2);
        let extra = |bytes: u64, r: f64| bytes * (3 * k(r) / 2 - 1);
        let on_its_own = extra(cx.facet_bytes(), r_surface)
            + extra(self.fqueue.memory_bytes(), r_surface)
            + tri.grid_growth_bytes(points - tri.num_points());
        let copy = if cells > tri.cell_slots() { tri.cell_slots() as u64 * Complex::slot_bytes().0 } else { 0 };
        let triangles = (2.0 * cx.num_surface_facets() as f64 * r_surface) as usize + 1024;
        let extraction = extraction_bytes(cells, points, triangles);
        grown + on_its_own + copy.max(extraction)
    }

    /// Grows the large arrays to `cells` and `points` slots (and the cell queue's positions and heap
    /// with them).
    fn grow_to(&mut self, cells: usize, points: usize) {
        self.cqueue.reserve_all(cells);
        let cx = self.complex.as_mut().expect("complex");
        cx.reserve_slots(cells, points);
    }

    /// Checks the memory budget before the insertion prepared in the triangulation (its
    /// cavity) is committed, and makes room for its new cells (its cavity's boundary facets
    /// less the cavity's recycled cells) and its point when the arrays are full: they grow by a quarter (or to the
    /// volume estimate's size). One comparison when they are not full.
    ///
    /// # Errors
    /// [`MeshError::MemoryLimit`] when the growth would take the mesher past its budget: the
    /// prepared insertion is cancelled and the complex stays as it was (a valid partial mesh
    /// that the budget has room to extract).
    pub(super) fn make_room(&mut self) -> Result<(), MeshError> {
        let cx = self.complex.as_ref().expect("complex");
        let tri = cx.triangulation();
        let need_cells = tri.num_cells() + tri.prepared_new_cells();
        let need_points = tri.num_points() + 1;
        let (cs, ps) = (tri.cell_slots(), tri.point_slots());
        let scratch_cells = tri.prepared_scratch_growth(cx.scratch_cells());
        if need_cells <= cs && need_points <= ps && scratch_cells == 0 {
            return Ok(());
        }
        let scratch = scratch_cells as u64 * SCRATCH_BYTES_PER_NEW_CELL;
        let grow = |slots: usize, need: usize| {
            if need <= slots {
                slots
            } else {
                (slots * GROWTH_NUM / GROWTH_DEN).max(slots + MIN_GROWTH).max(need)
            }
        };
        let cells = grow(cs, need_cells);
        let points = grow(ps, need_points);
        let (cells, points) = match self.memory_limit() {
            None => (cells, points),
            // Short of a whole step, as much of it as fits: the last growth before the budget
            // stops the run uses what the budget leaves.
            Some(limit) => match self.largest_fitting((need_cells.max(cs), need_points.max(ps)), (cells, points), limit.saturating_sub(scratch)) {
                Some(grown) => grown,
                None => {
                    self.complex.as_mut().expect("complex").triangulation_mut().cancel_insertion();
                    return Err(MeshError::MemoryLimit { limit_mb: self.options.max_memory_mb.unwrap_or(0.0) });
                }
            },
        };
        self.grow_to(cells, points);
        Ok(())
    }

    /// The largest sizes between `from` and `to` (cells, points; both scaled together) whose
    /// [`Mesher::projected_peak`] fits in `limit` bytes: `to` if it fits, None if not even
    /// `from` does. A bisection (the projected peak grows with both sizes), taken only when
    /// the arrays grow.
    fn largest_fitting(&self, from: (usize, usize), to: (usize, usize), limit: u64) -> Option<(usize, usize)> {
        if self.projected_peak(to.0, to.1) <= limit {
            return Some(to);
        }
        if self.projected_peak(from.0, from.1) > limit {
            return None;
        }
        let at = |t: f64| {
            let lerp = |a: usize, b: usize| a + ((b.saturating_sub(a)) as f64 * t) as usize;
            (lerp(from.0, to.0), lerp(from.1, to.1))
        };
        let (mut lo, mut hi) = (0.0f64, 1.0f64);
        for _ in 0..24 {
            let mid = 0.5 * (lo + hi);
            let (c, p) = at(mid);
            if self.projected_peak(c, p) <= limit {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        Some(at(lo))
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
    /// refinement adds about `0.70 ∫ dV / s³` vertices over `Del|Ω` (the integral is summed
    /// over its cells, the size taken at each cell's orthocenter; for a sizing function, at
    /// most 4096 cells are sampled), and about 4.5 cells per unit of the integral (6.4 per
    /// vertex). Beyond the reservation the arrays grow by a quarter. Nothing is reserved
    /// without a cell size. When the estimate does not fit the memory budget, the arrays are
    /// reserved as large as the budget allows: the run then fills them without growing and
    /// stops at the budget (in WebAssembly, no copies and no holes left behind on the way).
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
        let (cells, points) = match self.memory_limit() {
            None => (cells, points),
            Some(limit) => {
                let now = (tri.cell_slots(), tri.point_slots());
                // Room for the scratch buffers of the first volume insertions, whose cavities
                // are large (a point inside a ball meshed only at its surface: about half the
                // cells on the sphere).
                let scratch = tri.num_cells() as u64 * SCRATCH_BYTES_PER_NEW_CELL;
                match self.largest_fitting(now, (cells.max(now.0), points.max(now.1)), limit.saturating_sub(scratch)) {
                    Some(fit) => fit,
                    None => return,
                }
            }
        };
        self.grow_to(cells, points);
    }
}
