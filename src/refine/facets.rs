//! The facet level: surface refinement (Rule 1, the centers of bad facets' surface Delaunay
//! balls).

use super::{MeshError, Mesher, Phase};
use crate::complex::DIM_SURFACE;
use crate::delaunay::{Prepared, Triangulation, VertexId, INFINITE};
use crate::geometry::DVec3;

/// Facets between equal labels are refined down to this fraction of the facet size.
const EQUAL_LABEL_REFINEMENT: f64 = 0.25;

impl Mesher {
    /// Refines the worst bad facet. Returns false when there is none.
    pub(super) fn refine_one_facet(&mut self) -> Result<bool, MeshError> {
        let Some((prio, id)) = self.fqueue.pop() else {
            return Ok(false);
        };
        let cx = self.complex.as_mut().expect("complex");
        let f = *cx.facet(id);
        let tri = cx.triangulation_mut();
        let hint = tri.incident_cell(VertexId(f.key[0]));
        match tri.prepare_insertion(f.center, 0.0, hint)? {
            // The center of an empty surface ball is as far from every vertex as from the
            // facet's (its radius). A vertex (nearly) at the center means the ball is not
            // empty: a degenerate dual (several cospherical cells with one circumcenter)
            // whose surface point was found again, a rounding unit from the vertex already
            // inserted there. Inserting it would make an edge of 1e-16 that the angle
            // criterion then refines around forever.
            Prepared::Cavity if nearest_cavity_vertex(tri, f.center) > 1e-3 * f.radius && outside_balls(tri, f.center) => {
                if let Err(e) = self.commit(DIM_SURFACE) {
                    // The memory budget stops before the insertion: the facet waits again.
                    if matches!(e, MeshError::MemoryLimit { .. }) {
                        self.fqueue.push(id, prio);
                    }
                    return Err(e);
                }
            }
            // The center is already a vertex (or cannot be inserted): nothing to gain; do not
            // let it block anything again.
            _ => cx.set_facet_stuck(id),
        }
        Ok(true)
    }

    pub(super) fn refine_surface(&mut self, budget: usize) -> Result<(), MeshError> {
        let start = crate::sys::now_seconds();
        for k in 0..budget {
            if !self.refine_one_facet()? {
                // With the manifold option, the surface phase ends only once the boundary is
                // manifold in a surface-only run (a volume run repairs at its end).
                if self.options.surface_only && self.manifold_repair()? {
                    continue;
                }
                self.phase = if self.options.surface_only { Phase::Done } else { Phase::CellScan };
                return Ok(());
            }
            if k % 64 == 63 {
                self.check_time(start)?;
            }
        }
        self.check_time(start)
    }

    /// The radius down to which facets between equal labels are refined (see
    /// `queue_changes`): a quarter of the facet size at `center` (of the typical spacing
    /// without one), at least `facet_min_size`.
    pub(super) fn equal_label_floor(&self, center: DVec3, sides: (crate::domain::Label, crate::domain::Label)) -> f64 {
        let size = match &self.criteria.facet_size {
            Some(s) => s.at_surface(center, sides),
            None => self.criteria.spacing_hint(&self.domain.bbox()),
        };
        crate::geometry::fmax(EQUAL_LABEL_REFINEMENT * size, self.criteria.facet_min_size.unwrap_or(0.0))
    }
}

/// Is `p` outside every protecting ball (positive power to every weighted vertex of the
/// prepared cavity)? Always true in an unweighted triangulation. A Steiner point inside a
/// ball could break the feature edge the ball protects.
pub(super) fn outside_balls(tri: &Triangulation, p: DVec3) -> bool {
    if !tri.is_weighted() {
        return true;
    }
    for &c in tri.cavity() {
        for v in tri.cell_raw(c) {
            if v != INFINITE {
                let w = tri.weight(VertexId(v));
                if w > 0.0 && (tri.point(VertexId(v)) - p).length_squared() <= w {
                    return false;
                }
            }
        }
    }
    true
}

/// Distance from `p` to the nearest vertex of the prepared cavity (the nearest vertex of the
/// triangulation: it is a neighbour of `p` once inserted).
fn nearest_cavity_vertex(tri: &Triangulation, p: DVec3) -> f64 {
    let mut best = f64::INFINITY;
    for &c in tri.cavity() {
        for v in tri.cell_raw(c) {
            if v != INFINITE {
                best = crate::geometry::fmin(best, (tri.point(VertexId(v)) - p).length_squared());
            }
        }
    }
    best.sqrt()
}
