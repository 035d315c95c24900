//! Three-dimensional Delaunay and regular (weighted Delaunay) triangulations.
//!
//! * Storage: flat arrays, four vertex ids and four neighbour links per cell, one infinite
//!   vertex ([`INFINITE`]) so that the convex hull is covered by infinite cells and needs no
//!   special case, a free list of dead cells, and visit stamps instead of clearing marks.
//!   Cell `c` has vertices `cv[c] = [v0, v1, v2, v3]`; face `i` is the face opposite `v_i`; the
//!   neighbour across face `i` is stored as `(cell << 2) | j`, where `j` is the index of the
//!   same face in the neighbour ("mirror index"), so crossing a face costs no search.
//!   Finite cells are positively oriented ([`crate::geometry::predicates::orient3d`]); an
//!   infinite cell is positively oriented when any point strictly beyond its hull facet, put in
//!   place of the infinite vertex, gives a positive finite cell.
//! * Insertion: Bowyer-Watson (Bowyer 1981, Watson 1981): locate by a remembering stochastic
//!   visibility walk (Devillers, Pion, Teillaud, "Walking in a triangulation", 2002), grow the
//!   conflict zone from the located cell, star it from the new point. For weighted points the
//!   cells are those of the regular triangulation (power diagram dual); a point whose power
//!   cell is empty is *hidden* (kept aside, not a vertex), and vertices swallowed by a new
//!   point become hidden.
//! * Degeneracies: exact predicates with Simulation of Simplicity by vertex id (see
//!   [`crate::geometry::predicates`]), so regular grids, cospherical and coplanar sets are
//!   triangulated like generic ones and the result does not depend on insertion order.
//!   Duplicates are reported and not inserted.
//! * Removal: the hole left by a vertex is filled with the cells of the triangulation of its
//!   link that lie inside the hole (Devillers and Teillaud, "Perturbations and vertex removal in
//!   a 3D Delaunay triangulation", SODA 2003); the same perturbation makes the fill unique.
//! * Bulk construction: Biased Randomized Insertion Order (Amenta, Choi, Rote 2003) with each
//!   round sorted along a Hilbert curve.
//!
//! Cell and vertex ids are `u32`. Cell ids are invalidated by any modification (cells are
//! recycled); vertex ids are stable: vertex `i` is the `i`-th point given.

mod bulk;
mod check;
mod grid;
mod insert;
pub(crate) mod memory;
mod remove;

pub use bulk::{brio_order, hilbert_sort, random_order, random_points};

use crate::util::sort::CompactSort;
use crate::error::TriangulationError;
use crate::geometry::{construct, DVec3};

/// The infinite vertex, shared by all infinite cells.
pub const INFINITE: u32 = u32::MAX;
/// "No cell".
pub const NO_CELL: u32 = u32::MAX;

/// Marks a dead cell in `cv[c][0]`; its `cn[c][0]` then links the free list.
const DEAD: u32 = u32::MAX - 1;

// Vertex states stored in `vcell` in place of an incident cell.
const V_PENDING: u32 = u32::MAX;
const V_HIDDEN: u32 = u32::MAX - 1;
const V_DUPLICATE: u32 = u32::MAX - 2;
const V_REMOVED: u32 = u32::MAX - 3;
/// Cell ids stay below this so that `cell << 2 | mirror` leaves bit 31 of every link free.
const MAX_CELLS: usize = 1 << 29;

/// Bit 31 of a link: a visit mark. On `n[0]`: "in the conflict zone being computed" (or "in
/// the star being collected"); on `n[1]`: "tested, not in conflict". Marks only exist while
/// a conflict zone is computed or prepared and are cleared before anything else reads the
/// links ([`Triangulation::clear_marks`]); code that may run while they exist masks links
/// with [`LINK`].
const FLAG: u32 = 1 << 31;
/// Mask of the link part of a neighbour entry.
const LINK: u32 = !FLAG;

/// A vertex id: the index of the point in the order it was given.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub struct VertexId(pub u32);

impl VertexId {
    /// The infinite vertex.
    pub const INFINITE: VertexId = VertexId(INFINITE);

    /// Is this the infinite vertex?
    #[inline]
    pub fn is_infinite(self) -> bool {
        self.0 == INFINITE
    }
}

/// A cell id. Invalidated by any modification of the triangulation.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub struct CellId(pub u32);

/// What became of a point given to the triangulation.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum VertexState {
    /// A vertex of the triangulation.
    Vertex,
    /// Stored, waiting until four non-coplanar points make the triangulation 3D.
    Pending,
    /// A weighted point whose power cell is empty: not a vertex, kept aside.
    Hidden,
    /// Exactly equal (position and weight) to an earlier vertex; not inserted.
    Duplicate,
    /// Removed by [`Triangulation::remove`].
    Removed,
}

/// The result of inserting one point.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Insertion {
    /// The point is the new vertex with this id.
    Inserted(VertexId),
    /// The point equals the existing vertex `existing`; it got the id `id` but is not a
    /// vertex.
    Duplicate {
        /// The id the point was given.
        id: VertexId,
        /// The vertex at the same position.
        existing: VertexId,
    },
    /// The weighted point is hidden (redundant): kept aside under this id.
    Hidden(VertexId),
    /// The triangulation is not yet 3D; the point is kept and inserted as soon as it is.
    Pending(VertexId),
}

impl Insertion {
    /// The id the point was given, whatever its state.
    pub fn id(self) -> VertexId {
        match self {
            Insertion::Inserted(v) | Insertion::Hidden(v) | Insertion::Pending(v) => v,
            Insertion::Duplicate { id, .. } => id,
        }
    }
}

/// The dual (Voronoi / power diagram) of a facet.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Dual {
    /// Between the orthocenters of two finite cells.
    Segment(DVec3, DVec3),
    /// From the orthocenter of the finite cell, away from the hull facet (unit direction).
    Ray(DVec3, DVec3),
    /// Degenerate (the construction overflowed); never produced for well-shaped cells.
    None,
}

/// The cells that triangulation operations destroyed and created, recorded while the journal
/// is on ([`Triangulation::set_journal`]) so that structures built on the triangulation (the
/// mesh complex) can update themselves from one list whatever changed it: insertion, removal,
/// moves, weight changes and rebuilds.
///
/// Cell ids are recycled: a destroyed cell's id may belong to a created cell (or to a cell
/// created and destroyed again) by the time the journal is read. Process every `destroyed`
/// entry (with the vertices it had) before the `created` ones, and skip created ids that are
/// no longer cells ([`Triangulation::is_cell`]) or repeated.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct Journal {
    /// Destroyed cells with the vertices they had when they were destroyed. A cell whose
    /// vertices moved (an in-place vertex move) or whose weights changed is listed here and
    /// in `created` with the same id.
    pub destroyed: Vec<(u32, [u32; 4])>,
    /// Created cells, in creation order.
    pub created: Vec<u32>,
    /// The triangulation was rebuilt or first became 3D: every cell is new and the lists
    /// above are empty.
    pub rebuilt: bool,
    /// Number of elementary changes recorded (a cavity starred, a hole filled, a star
    /// moved). With one, the created ids are distinct and all still cells.
    pub ops: u32,
}

impl Journal {
    /// Is there nothing recorded?
    pub fn is_empty(&self) -> bool {
        self.destroyed.is_empty() && self.created.is_empty() && !self.rebuilt
    }

    /// Empties the journal, keeping its allocations.
    pub fn clear(&mut self) {
        self.destroyed.clear();
        self.created.clear();
        self.rebuilt = false;
        self.ops = 0;
    }
}

/// The cells a point would destroy and the facets bounding them.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct ConflictZone {
    /// Cells in conflict.
    pub cells: Vec<CellId>,
    /// Boundary facets as (conflicting cell, face index); the cell across is not in conflict.
    pub boundary: Vec<(CellId, u8)>,
    /// Vertices that the point would hide (weighted triangulations only).
    pub hidden_vertices: Vec<VertexId>,
}

/// The outcome of [`Triangulation::prepare_insertion`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Prepared {
    /// The point would be a new vertex; its conflict zone is ready.
    Cavity,
    /// The point equals this vertex.
    Duplicate(VertexId),
    /// The weighted point would be hidden.
    Hidden,
    /// The triangulation is not 3D yet (insert with [`Triangulation::insert`]).
    NotThreeDimensional,
}

/// Where a point lies.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Location {
    /// In the closure of this finite cell.
    Cell(CellId),
    /// Strictly outside the convex hull, beyond the hull facet of this infinite cell.
    OutsideHull(CellId),
    /// The triangulation is not 3D yet.
    NotThreeDimensional,
}

/// One cell: its vertices and its neighbour links, in one 32-byte block (one or two cache
/// lines per visit). Not over-aligned on purpose: with `align(32)` the system allocator
/// cannot grow the cell array in place (Rust's realloc of over-aligned blocks allocates,
/// copies and frees), so the peak memory of a growing mesh held the array twice; aligning
/// made no measurable difference to speed.
#[derive(Clone, Copy, Debug)]
#[repr(C)]
struct Cell {
    /// Vertex ids; `v[0] == DEAD` for a cell on the free list.
    v: [u32; 4],
    /// `n[i] = (neighbour << 2) | mirror index` across face `i`; on the free list `n[0]`
    /// links the next free cell.
    n: [u32; 4],
}

/// A boundary facet of a cavity while it is being starred.
#[derive(Clone, Copy, Debug)]
struct Bnd {
    /// The new cell's vertices: the old cell's with the new point at index `j`.
    verts: [u32; 4],
    /// Link to the outer cell, `(cell << 2) | mirror`.
    outer: u32,
    j: u8,
}

/// A tiny open-addressing map from an (unordered) edge to a new cell's face, cleared by
/// generation counting. Used to link the new cells of a cavity to each other. (`Default` is
/// an empty placeholder, only used while the map is temporarily moved out.)
#[derive(Clone, Debug, Default)]
struct EdgeMap {
    slots: Vec<EdgeSlot>,
    cur: u32,
}

#[derive(Clone, Copy, Debug, Default)]
struct EdgeSlot {
    key: u64,
    val: u32,
    gen: u32,
}

impl EdgeMap {
    fn new() -> Self {
        EdgeMap {
            slots: vec![EdgeSlot::default(); 256],
            cur: 1,
        }
    }

    /// Starts a new cavity of at most `entries` edges.
    #[inline]
    fn reset(&mut self, entries: usize) {
        if entries * 2 > self.slots.len() {
            let n = (entries * 2).next_power_of_two();
            self.slots = vec![EdgeSlot::default(); n];
            self.cur = 0;
        }
        self.cur = self.cur.wrapping_add(1);
        if self.cur == 0 {
            self.slots.iter_mut().for_each(|s| s.gen = 0);
            self.cur = 1;
        }
    }

    /// Returns the value stored for `key` (and frees its slot) or stores `val`.
    #[inline]
    fn take_or_put(&mut self, key: u64, val: u32) -> Option<u32> {
        let mask = self.slots.len() - 1;
        let mut h = ((key as u32) ^ ((key >> 32) as u32).wrapping_mul(0x9E37_79B1)) as usize & mask;
        loop {
            debug_assert!(h < self.slots.len());
            // SAFETY: h is masked to the (power of two) table size.
            let s = unsafe { self.slots.get_unchecked_mut(h) };
            if s.gen != self.cur {
                *s = EdgeSlot { key, val, gen: self.cur };
                return None;
            }
            if s.key == key {
                // Each boundary edge is shared by exactly two new cells: the slot is done.
                s.key = u64::MAX;
                return Some(s.val);
            }
            h = (h + 1) & mask;
        }
    }
}

#[inline]
fn edge_key(a: u32, b: u32) -> u64 {
    let (lo, hi) = if a < b { (a, b) } else { (b, a) };
    ((hi as u64) << 32) | lo as u64
}

/// A 3D Delaunay / regular triangulation. See the module documentation.
#[derive(Clone, Debug)]
pub struct Triangulation {
    pts: Vec<DVec3>,
    wts: Vec<f64>,
    /// Per vertex: an incident cell, or one of the `V_*` states. The cells are only
    /// guaranteed when `vcell_fresh`; bulk construction skips their upkeep and
    /// [`Triangulation::ensure_incident_cells`] restores them.
    vcell: Vec<u32>,
    vcell_fresh: bool,
    cells: Vec<Cell>,
    /// Modification counter: changes whenever a conflict zone is computed (checked between
    /// prepare and commit).
    stamp: u32,
    /// Cells marked "tested, not in conflict" by the last conflict-zone computation.
    tested: Vec<u32>,
    /// Do the cells in `cavity` and `tested` carry marks?
    marked: bool,
    free_head: u32,
    live_cells: usize,
    finite_cells: usize,
    live_vertices: usize,
    weighted: bool,
    /// A box containing every stored point (and the point being inserted), and the static
    /// insphere filter bound for it.
    box_lo: DVec3,
    box_hi: DVec3,
    static_bound: f64,
    static_orient: f64,
    /// Symbolic-perturbation rank per vertex while a bulk construction works on reordered
    /// points; empty when the rank is the id.
    ranks: Vec<u32>,
    pending: Vec<u32>,
    hidden: Vec<u32>,
    duplicates: Vec<(u32, u32)>,
    walk_rng: u32,
    last_cell: u32,
    /// Point-location accelerator used when no hint is given (see [`Triangulation::enable_locate_grid`]).
    grid: Option<grid::LocateGrid>,
    // Scratch buffers, kept to avoid allocation per insertion.
    cavity: Vec<u32>,
    /// For each cavity cell after the first, its face towards the cell it was reached from.
    cavity_from: Vec<u8>,
    bnd: Vec<Bnd>,
    new_cells: Vec<u32>,
    edges: EdgeMap,
    /// `stamp << 8 | local index` of the vertices of the current cavity boundary, at
    /// vertex id + 1 (the infinite vertex at 0).
    vloc: Vec<u32>,
    lstamp: u32,
    /// Local boundary-vertex numbers of each boundary facet's vertices.
    locs: Vec<[u8; 4]>,
    /// Dense half-edge table indexed by local vertex numbers (64 x 64).
    etable: Vec<u32>,
    vmark: Vec<u32>,
    vstamp: u32,
    newly_hidden: Vec<u32>,
    /// A prepared insertion: point, weight and the stamp of its cavity.
    prepared: Option<(DVec3, f64, u32)>,
    /// Is the journal recording?
    journal_on: bool,
    journal: Journal,
}

impl Default for Triangulation {
    fn default() -> Self {
        Self::new()
    }
}

impl Triangulation {
    /// An empty triangulation.
    pub fn new() -> Self {
        Triangulation {
            pts: Vec::new(),
            wts: Vec::new(),
            vcell: Vec::new(),
            vcell_fresh: true,
            cells: Vec::new(),
            stamp: 0,
            tested: Vec::new(),
            marked: false,
            free_head: NO_CELL,
            live_cells: 0,
            finite_cells: 0,
            live_vertices: 0,
            weighted: false,
            box_lo: DVec3::splat(f64::INFINITY),
            box_hi: DVec3::splat(f64::NEG_INFINITY),
            static_bound: 0.0,
            static_orient: 0.0,
            ranks: Vec::new(),
            pending: Vec::new(),
            hidden: Vec::new(),
            duplicates: Vec::new(),
            walk_rng: 0x2545_F491,
            last_cell: NO_CELL,
            grid: None,
            cavity: Vec::new(),
            cavity_from: Vec::new(),
            bnd: Vec::new(),
            new_cells: Vec::new(),
            edges: EdgeMap::new(),
            vloc: Vec::new(),
            lstamp: 0,
            locs: Vec::new(),
            etable: Vec::new(),
            vmark: Vec::new(),
            vstamp: 0,
            newly_hidden: Vec::new(),
            prepared: None,
            journal_on: false,
            journal: Journal::default(),
        }
    }

    /// An empty triangulation with room for about `n` vertices.
    pub fn with_capacity(n: usize) -> Self {
        let mut t = Self::new();
        t.reserve(n);
        t
    }

    /// Reserves room for `n` more vertices (and the ~6.7 cells per vertex of a typical
    /// Delaunay triangulation).
    pub fn reserve(&mut self, n: usize) {
        self.pts.reserve(n);
        self.wts.reserve(n);
        self.vcell.reserve(n);
        let cells = n * 27 / 4 + 64;
        self.cells.reserve(cells);
    }

    /// Speeds up insertions and locations that get no hint (e.g. points in random order) with
    /// a grid of recent vertices over the box `[lo, hi]` (points outside it still work).
    pub fn enable_locate_grid(&mut self, lo: DVec3, hi: DVec3) {
        let mut g = grid::LocateGrid::new(lo, hi);
        if let Some(c) = self.cells().next() {
            g.record(c.0, lo);
        }
        self.grid = Some(g);
    }

    // ----- journal ---------------------------------------------------------------------

    /// Starts (or stops) recording the cells every operation destroys and creates in the
    /// [`Journal`]. Off by default (plain triangulations pay nothing for it).
    pub fn set_journal(&mut self, on: bool) {
        self.journal_on = on;
        if !on {
            self.journal.clear();
        }
    }

    /// Is the journal recording?
    #[inline]
    pub fn journal_is_on(&self) -> bool {
        self.journal_on
    }

    /// The changes recorded since the journal was last taken.
    #[inline]
    pub fn journal(&self) -> &Journal {
        &self.journal
    }

    /// Takes the recorded changes out (the triangulation's journal is left empty). Give the
    /// journal back with [`Triangulation::recycle_journal`] to reuse its allocations.
    pub fn take_journal(&mut self) -> Journal {
        std::mem::take(&mut self.journal)
    }

    /// Returns a journal taken by [`Triangulation::take_journal`] after its changes were
    /// processed: it is cleared and keeps its allocations for the next operations. Changes
    /// recorded in between (if any) are kept.
    pub fn recycle_journal(&mut self, mut j: Journal) {
        if self.journal.is_empty() {
            j.clear();
            self.journal = j;
        }
    }

    /// Records that every cell is new (a rebuild).
    #[inline]
    fn journal_rebuilt(&mut self) {
        if self.journal_on {
            self.journal.clear();
            self.journal.rebuilt = true;
        }
    }

    // ----- accessors -------------------------------------------------------------------

    /// Number of point ids handed out (vertices, hidden, duplicate, pending, removed).
    #[inline]
    pub fn num_points(&self) -> usize {
        self.pts.len()
    }

    /// Number of (finite) vertices of the triangulation.
    #[inline]
    pub fn num_vertices(&self) -> usize {
        self.live_vertices
    }

    /// Number of finite cells (tetrahedra).
    #[inline]
    pub fn num_finite_cells(&self) -> usize {
        self.finite_cells
    }

    /// Number of cells including infinite ones.
    #[inline]
    pub fn num_cells(&self) -> usize {
        self.live_cells
    }

    /// Is the triangulation three-dimensional (does it have cells)?
    #[inline]
    pub fn is_3d(&self) -> bool {
        self.live_cells > 0
    }

    /// Does the triangulation hold weighted points (is it a regular triangulation)?
    #[inline]
    pub fn is_weighted(&self) -> bool {
        self.weighted
    }

    /// Position of point `v` (any state).
    #[inline]
    pub fn point(&self, v: VertexId) -> DVec3 {
        self.pts[v.0 as usize]
    }

    /// Weight of point `v` (0 for unweighted points).
    #[inline]
    pub fn weight(&self, v: VertexId) -> f64 {
        self.wts[v.0 as usize]
    }

    /// All point positions, indexed by vertex id.
    #[inline]
    pub fn points(&self) -> &[DVec3] {
        &self.pts
    }

    /// All weights, indexed by vertex id.
    #[inline]
    pub fn weights(&self) -> &[f64] {
        &self.wts
    }

    /// What became of point `v`.
    pub fn vertex_state(&self, v: VertexId) -> VertexState {
        match self.vcell[v.0 as usize] {
            V_PENDING => VertexState::Pending,
            V_HIDDEN => VertexState::Hidden,
            V_DUPLICATE => VertexState::Duplicate,
            V_REMOVED => VertexState::Removed,
            _ => VertexState::Vertex,
        }
    }

    /// Is `v` a vertex of the triangulation?
    #[inline]
    pub fn is_vertex(&self, v: VertexId) -> bool {
        (v.0 as usize) < self.vcell.len() && self.vcell[v.0 as usize] < V_REMOVED
    }

    /// Ids of the currently hidden points.
    pub fn hidden_points(&self) -> Vec<VertexId> {
        self.hidden
            .iter()
            .filter(|&&v| self.vcell[v as usize] == V_HIDDEN)
            .map(|&v| VertexId(v))
            .collect()
    }

    /// Number of currently hidden points.
    pub fn num_hidden(&self) -> usize {
        self.hidden.iter().filter(|&&v| self.vcell[v as usize] == V_HIDDEN).count()
    }

    /// Pairs (duplicate point, vertex it equals), in the order they were found.
    pub fn duplicates(&self) -> impl Iterator<Item = (VertexId, VertexId)> + '_ {
        self.duplicates.iter().map(|&(d, v)| (VertexId(d), VertexId(v)))
    }

    /// Number of duplicate points found.
    pub fn num_duplicates(&self) -> usize {
        self.duplicates.len()
    }

    /// The four vertices of cell `c` (one may be [`VertexId::INFINITE`]).
    #[inline]
    pub fn cell_vertices(&self, c: CellId) -> [VertexId; 4] {
        let v = self.cells[c.0 as usize].v;
        [VertexId(v[0]), VertexId(v[1]), VertexId(v[2]), VertexId(v[3])]
    }

    /// Raw vertex ids of cell `c`.
    #[inline]
    pub fn cell_raw(&self, c: u32) -> [u32; 4] {
        self.cells[c as usize].v
    }

    /// The cell across face `i` of `c`, and the index of that face in it.
    #[inline]
    pub fn neighbor(&self, c: CellId, i: usize) -> (CellId, usize) {
        let n = self.cells[c.0 as usize].n[i] & LINK;
        (CellId(n >> 2), (n & 3) as usize)
    }

    /// Is cell `c` alive (not recycled)?
    #[inline]
    pub fn is_cell(&self, c: CellId) -> bool {
        (c.0 as usize) < self.cells.len() && self.cells[c.0 as usize].v[0] != DEAD
    }

    /// Is cell `c` infinite?
    #[inline]
    pub fn is_infinite(&self, c: CellId) -> bool {
        self.cells[c.0 as usize].v.contains(&INFINITE)
    }

    /// One cell incident to vertex `v`, if `v` is a vertex.
    #[inline]
    pub fn incident_cell(&mut self, v: VertexId) -> Option<CellId> {
        if self.is_vertex(v) {
            self.ensure_incident_cells();
            Some(CellId(self.vcell[v.0 as usize]))
        } else {
            None
        }
    }

    /// One cell incident to vertex `v`, without restoring the incident cells after a bulk
    /// construction (`None` then, or when `v` is not a vertex).
    #[inline]
    pub fn incident_cell_ref(&self, v: VertexId) -> Option<CellId> {
        (self.is_vertex(v) && self.vcell_fresh).then(|| CellId(self.vcell[v.0 as usize]))
    }

    /// Upper bound (exclusive) on cell ids, for per-cell side arrays.
    #[inline]
    pub fn cell_capacity(&self) -> usize {
        self.cells.len()
    }

    /// Iterates over the live cells (finite and infinite).
    pub fn cells(&self) -> impl Iterator<Item = CellId> + '_ {
        self.cells
            .iter()
            .map(|c| &c.v)
            .enumerate()
            .filter(|(_, v)| v[0] != DEAD)
            .map(|(i, _)| CellId(i as u32))
    }

    /// Iterates over the finite cells with their vertices.
    pub fn finite_cells(&self) -> impl Iterator<Item = (CellId, [u32; 4])> + '_ {
        self.cells
            .iter()
            .map(|c| &c.v)
            .enumerate()
            .filter(|(_, v)| v[0] != DEAD && !v.contains(&INFINITE))
            .map(|(i, v)| (CellId(i as u32), *v))
    }

    /// Iterates over the vertices of the triangulation.
    pub fn vertices(&self) -> impl Iterator<Item = VertexId> + '_ {
        self.vcell
            .iter()
            .enumerate()
            .filter(|(_, &c)| c < V_REMOVED)
            .map(|(i, _)| VertexId(i as u32))
    }

    /// The cells incident to vertex `v` (finite and infinite).
    pub fn incident_cells(&mut self, v: VertexId) -> Result<Vec<CellId>, TriangulationError> {
        let star = self.star(v.0)?;
        Ok(star.into_iter().map(CellId).collect())
    }

    /// The vertices adjacent to `v` (its link), excluding the infinite vertex.
    pub fn adjacent_vertices(&mut self, v: VertexId) -> Result<Vec<VertexId>, TriangulationError> {
        let star = self.star(v.0)?;
        let mut out: Vec<u32> = star
            .iter()
            .flat_map(|&c| self.cells[c as usize].v)
            .filter(|&u| u != v.0 && u != INFINITE)
            .collect();
        out.compact_sort();
        out.dedup();
        Ok(out.into_iter().map(VertexId).collect())
    }

    /// Restores the incident cell of every vertex after a bulk construction (one pass over
    /// the cells); later insertions keep them up to date.
    pub fn ensure_incident_cells(&mut self) {
        if self.vcell_fresh {
            return;
        }
        for (c, t) in self.cells.iter().map(|c| &c.v).enumerate() {
            if t[0] == DEAD {
                continue;
            }
            for &x in t {
                if x != INFINITE {
                    self.vcell[x as usize] = c as u32;
                }
            }
        }
        self.vcell_fresh = true;
    }

    /// Cells incident to vertex `v`, by a flood fill across faces containing `v`.
    fn star(&mut self, v: u32) -> Result<Vec<u32>, TriangulationError> {
        if !self.is_vertex(VertexId(v)) {
            return Err(TriangulationError::NotAVertex { vertex: v });
        }
        self.clear_marks();
        self.ensure_incident_cells();
        self.next_stamp();
        let start = self.vcell[v as usize];
        let mut out = vec![start];
        self.cells[start as usize].n[0] |= FLAG;
        let mut k = 0;
        while k < out.len() {
            let c = out[k] as usize;
            k += 1;
            let vs = self.cells[c].v;
            for i in 0..4 {
                if vs[i] == v {
                    continue;
                }
                let n = ((self.cells[c].n[i] & LINK) >> 2) as usize;
                if self.cells[n].n[0] & FLAG == 0 {
                    self.cells[n].n[0] |= FLAG;
                    out.push(n as u32);
                }
            }
        }
        for &c in &out {
            self.cells[c as usize].n[0] &= LINK;
        }
        Ok(out)
    }

    /// The dual of face `i` of cell `c`: a Voronoi (power diagram) segment or ray.
    pub fn dual(&self, c: CellId, i: usize) -> Dual {
        let (n, _) = self.neighbor(c, i);
        let fc = !self.is_infinite(c);
        let fnb = !self.is_infinite(n);
        match (fc, fnb) {
            (true, true) => match (self.orthocenter(c), self.orthocenter(n)) {
                (Some(a), Some(b)) => Dual::Segment(a, b),
                _ => Dual::None,
            },
            (true, false) | (false, true) => {
                let (fin, inf) = if fc { (c, n) } else { (n, c) };
                let Some(o) = self.orthocenter(fin) else {
                    return Dual::None;
                };
                // The hull facet is the finite face of the infinite cell; the ray points to
                // where a point would be in conflict with the infinite cell.
                let v = self.cells[inf.0 as usize].v;
                let k = v.iter().position(|&x| x == INFINITE).unwrap();
                let f: Vec<DVec3> = (0..4).filter(|&j| j != k).map(|j| self.pts[v[j] as usize]).collect();
                let mut nrm = (f[1] - f[0]).cross(f[2] - f[0]).normalize_or_zero();
                // Orientation: the cell with a point beyond put at k is positive.
                let mut t = [DVec3::ZERO; 4];
                for j in 0..4 {
                    t[j] = if j == k { f[0] + nrm } else { self.pts[v[j] as usize] };
                }
                if construct::tet_volume(t[0], t[1], t[2], t[3]) < 0.0 {
                    nrm = -nrm;
                }
                Dual::Ray(o, nrm)
            }
            (false, false) => Dual::None,
        }
    }

    /// Orthocenter (circumcenter when unweighted) of a finite cell, accurate on nearly flat
    /// cells too ([`construct::orthocenter_checked`]); `None` for an infinite cell or an
    /// exactly flat one (whose orthocenter is at infinity: four coplanar vertices, kept by the
    /// symbolic perturbation).
    pub fn orthocenter(&self, c: CellId) -> Option<DVec3> {
        let v = self.cells[c.0 as usize].v;
        if v.contains(&INFINITE) {
            return None;
        }
        let p = |i: usize| self.pts[v[i] as usize];
        let w = |i: usize| self.wts[v[i] as usize];
        construct::orthocenter_checked(p(0), w(0), p(1), w(1), p(2), w(2), p(3), w(3))
    }

    // ----- internal helpers ------------------------------------------------------------

    /// Grows the point box to contain `p` (and updates the static filter bound).
    #[inline]
    pub(super) fn cover(&mut self, p: DVec3) {
        if p.cmplt(self.box_lo).any() || p.cmpgt(self.box_hi).any() {
            self.box_lo = self.box_lo.min(p);
            self.box_hi = self.box_hi.max(p);
            self.static_bound = crate::geometry::predicates::insphere_static_bound(self.box_hi - self.box_lo);
            self.static_orient = crate::geometry::predicates::orient3d_static_bound(self.box_hi - self.box_lo);
        }
    }

    /// Bumps the modification counter.
    #[inline]
    fn next_stamp(&mut self) -> u32 {
        self.stamp = self.stamp.wrapping_add(1);
        self.stamp
    }

    /// Removes the visit marks left by a conflict-zone computation that was not committed.
    #[inline]
    pub(super) fn clear_marks(&mut self) {
        if !self.marked {
            return;
        }
        for &c in &self.cavity {
            self.cells[c as usize].n[0] &= LINK;
        }
        for &c in &self.tested {
            self.cells[c as usize].n[1] &= LINK;
        }
        self.marked = false;
    }

    #[inline]
    fn next_vstamp(&mut self) -> u32 {
        if self.vmark.len() < self.pts.len() {
            self.vmark.resize(self.pts.len(), 0);
        }
        if self.vstamp == u32::MAX {
            self.vmark.iter_mut().for_each(|m| *m = 0);
            self.vstamp = 0;
        }
        self.vstamp += 1;
        self.vstamp
    }

    #[inline]
    fn alloc_cell(&mut self) -> Result<u32, TriangulationError> {
        if self.free_head != NO_CELL {
            let c = self.free_head;
            self.free_head = self.cells[c as usize].n[0];
            self.live_cells += 1;
            return Ok(c);
        }
        let c = self.cells.len();
        if c >= MAX_CELLS {
            return Err(TriangulationError::TooLarge);
        }
        self.cells.push(Cell {
            v: [DEAD; 4],
            n: [NO_CELL; 4],
        });
        self.live_cells += 1;
        Ok(c as u32)
    }

    #[inline]
    fn free_cell(&mut self, c: u32) {
        if !self.cells[c as usize].v.contains(&INFINITE) {
            self.finite_cells -= 1;
        }
        self.cells[c as usize].v = [DEAD; 4];
        self.cells[c as usize].n[0] = self.free_head;
        self.free_head = c;
        self.live_cells -= 1;
    }

    /// Sets the vertices of a freshly allocated cell.
    #[inline]
    fn set_cell(&mut self, c: u32, v: [u32; 4]) {
        if !v.contains(&INFINITE) {
            self.finite_cells += 1;
        }
        self.cells[c as usize].v = v;
    }

    #[inline]
    fn link(&mut self, a: u32, i: usize, b: u32, j: usize) {
        self.cells[a as usize].n[i] = (b << 2) | j as u32;
        self.cells[b as usize].n[j] = (a << 2) | i as u32;
    }

    /// Any live cell, used when no hint is given.
    fn any_cell(&self) -> u32 {
        if self.last_cell != NO_CELL
            && (self.last_cell as usize) < self.cells.len()
            && self.cells[self.last_cell as usize].v[0] != DEAD
        {
            return self.last_cell;
        }
        self.cells
            .iter()
            .map(|c| &c.v)
            .position(|v| v[0] != DEAD)
            .map(|i| i as u32)
            .unwrap_or(NO_CELL)
    }

    /// Stores a new point and returns its id.
    fn push_point(&mut self, p: DVec3, w: f64) -> Result<u32, TriangulationError> {
        let id = self.pts.len();
        if id >= V_REMOVED as usize {
            return Err(TriangulationError::TooLarge);
        }
        if !crate::geometry::is_valid_point(p) {
            return Err(TriangulationError::InvalidPoint {
                index: id,
                point: p.to_array(),
            });
        }
        if !(w.is_finite() && (0.0..=1e60).contains(&w)) {
            return Err(TriangulationError::InvalidWeight { index: id, weight: w });
        }
        if w != 0.0 {
            self.weighted = true;
        }
        self.cover(p);
        self.pts.push(p);
        self.wts.push(w);
        self.vcell.push(V_PENDING);
        Ok(id as u32)
    }
}
