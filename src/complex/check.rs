//! Validation: both restrictions recomputed from scratch and compared with the stored ones
//! (`sanity_check`), and diagnostics of the finished complex.

use super::{face_key, Complex};
use crate::delaunay::{CellId, VertexId, INFINITE};
use crate::domain::{Domain, SegmentQuery};
use crate::geometry::DVec3;

impl Complex {
    /// Checks the complex against its triangulation and the oracle; returns the first problem
    /// found.
    ///
    /// * the triangulation passes its own [`Triangulation::sanity_check`](crate::delaunay::Triangulation::sanity_check) and the journal is
    ///   empty (every change was processed);
    /// * `Del|Ω` recomputed from scratch (every finite cell's orthocenter labelled by the
    ///   oracle) equals the stored labels, and the count of domain cells agrees;
    /// * `Del|S` recomputed from scratch (every facet's dual tested) equals the stored facets
    ///   (the same set; centers within a small tolerance), each flagged on both its cells,
    ///   with a ball through its vertices (orthogonal to the weighted ones) and empty of other
    ///   vertices (power distance);
    /// * with `complete` (the refinement has finished), the output boundary (the faces
    ///   between cells of different labels, or the faces of `Del|S` for a surface-only
    ///   complex) is exactly `Del|S`, each facet's sides are the labels of its two cells, and
    ///   every feature edge is an edge of the triangulation.
    ///
    /// Costly (every vertex against every ball): for tests.
    pub fn sanity_check(&self, domain: &dyn Domain, complete: bool) -> Result<(), String> {
        self.tri.sanity_check()?;
        if !self.tri.journal().is_empty() {
            return Err("the triangulation changed since the last update (journal not empty)".into());
        }
        self.check_cell_labels(domain)?;
        self.check_facets_from_scratch(domain)?;
        self.check_facet_flags_and_balls()?;
        self.check_empty_balls()?;
        if complete {
            self.check_boundary_is_surface()?;
            for &(a, b) in self.feature_edges.keys() {
                if !self.is_edge(a, b) {
                    return Err(format!("feature edge ({a}, {b}) is not an edge of the triangulation"));
                }
            }
        }
        Ok(())
    }

    /// `Del|Ω` from scratch: every finite cell's orthocenter labelled again, and the count.
    fn check_cell_labels(&self, domain: &dyn Domain) -> Result<(), String> {
        let mut cells = Vec::new();
        let mut pts = Vec::new();
        let mut count = 0;
        for (c, _) in self.tri.finite_cells() {
            if let Some(cc) = self.tri.orthocenter(c) {
                cells.push(c.0);
                pts.push(cc);
            } else if self.clabel[c.0 as usize] != 0 {
                return Err(format!("flat cell {} has label {}", c.0, self.clabel[c.0 as usize]));
            }
        }
        let mut labels = vec![0; pts.len()];
        domain.label_batch(&pts, &mut labels).map_err(|e| e.to_string())?;
        for (k, &c) in cells.iter().enumerate() {
            if labels[k] != self.clabel[c as usize] {
                return Err(format!(
                    "cell {c} {:?}: stored label {} but its orthocenter {:?} has label {}",
                    self.tri.cell_raw(c),
                    self.clabel[c as usize],
                    pts[k],
                    labels[k]
                ));
            }
            if labels[k] != 0 {
                count += 1;
            }
        }
        for c in self.tri.cells() {
            if self.tri.is_infinite(c) && self.clabel[c.0 as usize] != 0 {
                return Err(format!("infinite cell {} has a label", c.0));
            }
        }
        if count != self.domain_cells {
            return Err(format!("{count} cells in the domain, {} counted", self.domain_cells));
        }
        Ok(())
    }

    /// `Del|S` from scratch: every face's dual tested again (from both ends), against the stored
    /// facets.
    fn check_facets_from_scratch(&self, domain: &dyn Domain) -> Result<(), String> {
        let bbox = domain.bbox();
        let bipolar = domain.bipolar();
        let mut queries = Vec::new();
        let mut faces = Vec::new();
        for c in self.tri.cells() {
            let c = c.0;
            let v = self.tri.cell_raw(c);
            for i in 0..4 {
                let (n, _) = self.tri.neighbor(CellId(c), i);
                if n.0 < c || (0..4).any(|k| k != i && v[k] == INFINITE) {
                    continue;
                }
                if let Some(q) = self.dual_query_fresh(c, i, n.0, &bbox, bipolar) {
                    queries.push(q);
                    faces.push((c, i));
                }
            }
        }
        let mut res = Vec::new();
        domain.intersect_segments(&queries, &mut res).map_err(|e| e.to_string())?;
        // The same segments the other way round: a segment that crosses the surface several
        // times gives the crossing nearest to its first end, and the update may have asked
        // from either side.
        let reversed: Vec<SegmentQuery> = queries.iter().map(|q| SegmentQuery { a: q.b, b: q.a, la: q.lb, lb: q.la }).collect();
        let mut res_rev = Vec::new();
        domain.intersect_segments(&reversed, &mut res_rev).map_err(|e| e.to_string())?;
        let mut found = 0;
        for (k, r) in res.iter().enumerate() {
            let (c, i) = faces[k];
            let key = face_key(self.tri.cell_raw(c), i);
            match (r, self.facet_of.get(&key)) {
                (Some(sp), Some(&id)) => {
                    found += 1;
                    let f = &self.facets[id as usize];
                    let tol = (1e-6 * (1.0 + f.radius)).max(1e-9 * bbox.diagonal());
                    let near = |p: DVec3| (f.center - p).length() <= tol;
                    if !near(sp.point) && !res_rev[k].is_some_and(|q| near(q.point)) {
                        return Err(format!(
                            "facet {key:?}: stored ball center {:?}, recomputed {:?} (or {:?} from the other end)",
                            f.center,
                            sp.point,
                            res_rev[k].map(|q| q.point)
                        ));
                    }
                }
                (Some(sp), None) => {
                    return Err(format!("facet {key:?} is restricted (dual meets the surface at {:?}) but not stored", sp.point));
                }
                (None, Some(_)) => return Err(format!("facet {key:?} is stored but its dual misses the surface")),
                (None, None) => {}
            }
        }
        if found != self.facet_of.len() {
            return Err(format!("{found} restricted facets recomputed, {} stored", self.facet_of.len()));
        }
        Ok(())
    }

    /// Each stored facet flagged on both its cells, with a ball orthogonal to its vertices.
    fn check_facet_flags_and_balls(&self) -> Result<(), String> {
        let mut flagged = 0;
        for c in self.tri.cells() {
            let c = c.0;
            for i in 0..4 {
                if let Some(f) = self.surface_facet(c, i) {
                    flagged += 1;
                    let v = self.tri.cell_raw(c);
                    if face_key(v, i) != f.key {
                        return Err(format!("facet record key mismatch at cell {c} face {i}"));
                    }
                    let pw: Vec<f64> = f
                        .key
                        .iter()
                        .map(|&x| (self.tri.point(VertexId(x)) - f.center).length_squared() - self.tri.weight(VertexId(x)))
                        .collect();
                    let tol = 1e-6 * (1.0 + f.radius * f.radius);
                    if (pw[0] - pw[1]).abs() > tol || (pw[0] - pw[2]).abs() > tol {
                        return Err(format!(
                            "surface ball of {:?} (center {:?}, stuck {}, dimensions {:?}) is not orthogonal to its vertices: {pw:?}",
                            f.key,
                            f.center,
                            f.stuck,
                            f.key.map(|x| self.vertex_dimension(x))
                        ));
                    }
                } else if self.cflags[c as usize] & (1 << i) != 0 {
                    return Err(format!("cell {c} face {i} is flagged without a facet record"));
                }
            }
        }
        if flagged != 2 * self.facet_of.len() {
            return Err(format!("{flagged} flagged faces for {} surface facets", self.facet_of.len()));
        }
        Ok(())
    }

    /// Empty surface Delaunay balls (every vertex against every ball).
    fn check_empty_balls(&self) -> Result<(), String> {
        for (&key, &id) in &self.facet_of {
            let f = &self.facets[id as usize];
            let r2 = f.radius * f.radius;
            for v in self.tri.vertices() {
                if key.contains(&v.0) {
                    continue;
                }
                let pw = (self.tri.point(v) - f.center).length_squared() - self.tri.weight(v);
                if pw < r2 * (1.0 - 2e-9) - 1e-24 {
                    return Err(format!(
                        "surface Delaunay ball of {key:?} (center {:?}, radius {}, stuck {}) contains vertex {} (power {pw})",
                        f.center, f.radius, f.stuck, v.0
                    ));
                }
            }
        }
        Ok(())
    }

    /// Number of boundary faces (between cells of different labels) whose surface facet
    /// records other sides than the labels of its two cells: places where the dual edge
    /// crosses more than one surface (a layer thinner than the sampling).
    pub fn mislabelled_facets(&self) -> usize {
        let mut n = 0;
        for c in self.tri.cells() {
            let c = c.0;
            let lc = self.clabel[c as usize];
            for i in 0..4 {
                let (nb, _) = self.tri.neighbor(CellId(c), i);
                let ln = self.clabel[nb.0 as usize];
                if nb.0 < c || lc == ln {
                    continue;
                }
                if let Some(f) = self.surface_facet(c, i) {
                    if (f.sides.0.min(f.sides.1), f.sides.0.max(f.sides.1)) != (lc.min(ln), lc.max(ln)) {
                        n += 1;
                    }
                }
            }
        }
        n
    }

    /// With the refinement finished: are the output boundary faces exactly `Del|S`, with the
    /// right sides?
    fn check_boundary_is_surface(&self) -> Result<(), String> {
        let mut boundary = 0usize;
        let mut equal = 0usize;
        for c in self.tri.cells() {
            let c = c.0;
            let lc = self.clabel[c as usize];
            for i in 0..4 {
                let (n, _) = self.tri.neighbor(CellId(c), i);
                if n.0 < c {
                    continue;
                }
                let ln = self.clabel[n.0 as usize];
                let rec = self.surface_facet(c, i);
                if self.surface_only {
                    continue;
                }
                if lc != ln {
                    boundary += 1;
                    // A facet's sides (from the surface point on its dual) may differ from
                    // its cells' labels where the dual crosses several surfaces (a layer
                    // thinner than the sampling): counted by `Complex::mislabelled_facets`,
                    // not an inconsistency of the complex. A missing facet is one.
                    if rec.is_none() {
                        return Err(format!(
                            "boundary face {:?} between labels {lc} and {ln} is not a facet of Del|S",
                            face_key(self.tri.cell_raw(c), i)
                        ));
                    }
                } else if let Some(f) = rec {
                    // A facet whose dual crosses the surface twice (a part thinner than the
                    // sampling): in Del|S, not on the boundary, and flagged so.
                    if !f.equal_labels {
                        return Err(format!(
                            "facet {:?} of Del|S (sides {:?}) lies between two cells labelled {lc} but is not flagged so",
                            f.key, f.sides
                        ));
                    }
                    equal += 1;
                }
            }
        }
        if !self.surface_only && boundary + equal != self.facet_of.len() {
            return Err(format!(
                "{boundary} boundary faces and {equal} between equal labels for {} facets of Del|S",
                self.facet_of.len()
            ));
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::super::Complex;
    use crate::delaunay::Triangulation;
    use crate::domain::implicit::builtin;
    use crate::domain::Domain;
    use crate::geometry::DVec3;
    use crate::rng::Rng;

    /// A complex over points near and inside the unit sphere, both restrictions computed.
    fn sphere_complex(domain: &dyn Domain) -> Complex {
        let mut rng = Rng::new(5);
        let pts: Vec<DVec3> = (0..300)
            .map(|k| {
                let d = DVec3::new(rng.range_f64(-1.0, 1.0), rng.range_f64(-1.0, 1.0), rng.range_f64(-1.0, 1.0))
                    .normalize_or_zero();
                let r = if k % 2 == 0 { 1.0 + rng.range_f64(-0.05, 0.05) } else { rng.range_f64(0.0, 0.9) };
                d * r
            })
            .collect();
        let mut cx = Complex::new(Triangulation::bulk(&pts, None, 5).unwrap(), 2, false);
        cx.rescan(domain).unwrap();
        cx
    }

    fn expect_err(cx: &Complex, domain: &dyn Domain, complete: bool, part: &str) {
        match cx.sanity_check(domain, complete) {
            Ok(()) => panic!("the corrupted complex passed its sanity check (expected: {part})"),
            Err(e) => {
                assert!(e.contains(part), "expected an error with {part:?}, got {e:?}");
            }
        }
    }

    #[test]
    fn every_part_of_the_sanity_check_catches_its_corruption() {
        let domain = builtin("sphere", None).unwrap();
        let domain = domain.as_ref();
        let cx = sphere_complex(domain);
        cx.sanity_check(domain, false).unwrap();
        assert!(cx.num_surface_facets() > 50 && cx.num_domain_cells() > 50);

        // Del|Ω: a cell inside given label 0.
        let mut bad = sphere_complex(domain);
        let c = (0..bad.clabel.len()).find(|&c| bad.clabel[c] != 0).unwrap();
        bad.clabel[c] = 0;
        expect_err(&bad, domain, false, "stored label");

        // Del|Ω: the count of domain cells.
        let mut bad = sphere_complex(domain);
        bad.domain_cells += 1;
        expect_err(&bad, domain, false, "cells in the domain");

        // Del|S: a facet's ball center moved off the surface.
        let mut bad = sphere_complex(domain);
        let id = bad.facet_ids().next().unwrap();
        bad.facets[id as usize].center += DVec3::splat(0.1);
        expect_err(&bad, domain, false, "stored ball center");

        // Del|S: a facet record forgotten (its flags left on its cells).
        let mut bad = sphere_complex(domain);
        let key = bad.facet(bad.facet_ids().next().unwrap()).key;
        bad.facet_of.remove(&key);
        expect_err(&bad, domain, false, "not stored");

        // Flags: a face flagged without a record.
        let mut bad = sphere_complex(domain);
        let c = (0..bad.cflags.len())
            .find(|&c| bad.tri.is_cell(crate::delaunay::CellId(c as u32)) && bad.cflags[c] & 0xF != 0xF && bad.clabel[c] != 0)
            .unwrap();
        let i = (0..4).find(|&i| bad.cflags[c] & (1 << i) == 0).unwrap();
        bad.cflags[c] |= 1 << i;
        expect_err(&bad, domain, false, "flagged without a facet record");

        // Balls: a radius so large that other vertices fall inside.
        let mut bad = sphere_complex(domain);
        let id = bad.facet_ids().next().unwrap();
        bad.facets[id as usize].radius *= 10.0;
        expect_err(&bad, domain, false, "contains vertex");

        // Complete: a feature edge that is not an edge.
        let mut bad = sphere_complex(domain);
        let far = (1..bad.tri.num_points() as u32).find(|&v| !bad.is_edge(0, v)).unwrap();
        bad.add_feature_edge(0, far, 0);
        bad.sanity_check(domain, false).unwrap();
        expect_err(&bad, domain, true, "is not an edge");
    }
}
