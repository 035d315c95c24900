//! The cell level: the cell scan and volume refinement (Rule 1 before Rule 2, with the
//! encroachment test).

use super::facets::outside_balls;
use super::{MeshError, Mesher, Phase};
use crate::complex::{Complex, DIM_VOLUME};
use crate::criteria::{Criteria, CriteriaError};
use crate::delaunay::{CellId, Prepared, VertexId};
use crate::geometry::DVec3;

impl Mesher {
    /// Queues the bad cells, in slot order, up to `budget * 32` cells per step and checking
    /// the clock as it goes (sizing functions may be slow callbacks): returns whether the
    /// scan is over.
    pub(super) fn cell_scan(&mut self, budget: usize) -> Result<bool, MeshError> {
        let start = crate::sys::now_seconds();
        let cx = self.complex.as_ref().expect("complex");
        let tri = cx.triangulation();
        let cap = tri.cell_capacity();
        let end = cap.min(self.scan_next.saturating_add(budget.saturating_mul(32)));
        let mut err = None;
        while self.scan_next < end {
            let c = CellId(self.scan_next as u32);
            self.scan_next += 1;
            if !tri.is_cell(c) || tri.is_infinite(c) {
                continue;
            }
            if let Some(cc) = tri.orthocenter(c) {
                match cell_priority(&self.criteria, cx, c.0, cc) {
                    Ok(Some(prio)) => self.cqueue.push(c.0, prio),
                    Ok(None) => {}
                    Err(e) => {
                        err = Some(e);
                        break;
                    }
                }
            }
            if self.scan_next % 256 == 0 {
                self.check_time(start)?;
            }
        }
        match err {
            Some(e) => Err(self.fail(MeshError::Criteria(e))),
            None => Ok(self.scan_next >= cap),
        }
    }

    pub(super) fn refine_volume(&mut self, budget: usize) -> Result<(), MeshError> {
        let start = crate::sys::now_seconds();
        let mut k = 0;
        while k < budget {
            k += 1;
            if k % 64 == 0 {
                self.check_time(start)?;
            }
            // Rule 1: facets first.
            if self.refine_one_facet()? {
                continue;
            }
            // Rule 2.
            let Some((prio, c)) = self.cqueue.pop() else {
                if self.manifold_repair()? {
                    continue;
                }
                self.phase = Phase::Done;
                return Ok(());
            };
            let cx = self.complex.as_mut().expect("complex");
            let Some(p) = cx.triangulation().orthocenter(CellId(c)) else { continue };
            match cx.triangulation_mut().prepare_insertion(p, 0.0, Some(CellId(c)))? {
                Prepared::Cavity if outside_balls(cx.triangulation(), p) => {}
                _ => continue,
            }
            // Encroachment: is p inside the surface Delaunay ball of a facet it would destroy?
            let mut encroached = false;
            let cx = self.complex.as_ref().expect("complex");
            for &cc in cx.triangulation().cavity() {
                let fl = cx.surface_faces(cc);
                if fl == 0 {
                    continue;
                }
                for i in 0..4 {
                    if fl & (1 << i) == 0 {
                        continue;
                    }
                    if let Some(id) = cx.surface_facet_id(cc, i) {
                        let f = cx.facet(id);
                        if !f.stuck && (p - f.center).length_squared() < f.radius * f.radius {
                            self.fqueue.push(id, f.radius);
                            encroached = true;
                        }
                    }
                }
            }
            if encroached {
                self.cqueue.push(c, prio);
                continue;
            }
            if let Err(e) = self.commit(DIM_VOLUME) {
                // The memory budget stops before the insertion: the cell waits again.
                if matches!(e, MeshError::MemoryLimit { .. }) {
                    self.cqueue.push(c, prio);
                }
                return Err(e);
            }
        }
        Ok(())
    }
}

/// The refinement priority of cell `c` (orthocenter `cc`) when it is in `Del|Ω` and fails
/// the cell criteria.
pub(super) fn cell_priority(criteria: &Criteria, cx: &Complex, c: u32, cc: DVec3) -> Result<Option<f64>, CriteriaError> {
    let l = cx.cell_label(c);
    if l == 0 {
        return Ok(None);
    }
    let tri = cx.triangulation();
    let v = tri.cell_raw(c);
    let tet = v.map(|x| tri.point(VertexId(x)));
    let w0 = tri.weight(VertexId(v[0]));
    let r = if w0 == 0.0 {
        (cc - tet[0]).length()
    } else {
        // The radius of the orthogonal sphere; none (the orthocenter lies inside the
        // protecting balls of all four vertices) means nothing to refine.
        let p2 = (cc - tet[0]).length_squared() - w0;
        if p2 <= 0.0 {
            return Ok(None);
        }
        p2.sqrt()
    };
    Ok(criteria.check_cell(&tet, cc, r, l)?.map(|(prio, _)| prio))
}
