//! Polyhedral domains: the inside of closed triangle surfaces (CGAL's `Polyhedral_mesh_domain_3`
//! and, with several surfaces, `Polyhedral_complex_mesh_domain_3`).
//!
//! * A bounding volume hierarchy over the triangles (`obvhs`, single precision) finds
//!   candidate triangles; boxes are widened so that rounding never loses a candidate, and every
//!   decision is made in double precision with exact orientation predicates.
//! * Segment queries return the crossing nearest to the segment's first end, with the labels of
//!   the two sides of the crossed triangle (each surface carries the subdomains on its two
//!   sides: in front of its outward normal and behind it).
//! * The inside test casts rays in several directions; the side of the nearest crossed
//!   triangle gives the label; rays that graze an edge or vertex are replaced, and the answer
//!   is a majority vote. The mesher also passes, with each point, a nearby point of known
//!   label: when the segment between them touches no triangle (exact test), the label is
//!   inherited, which keeps labels consistent with the segment queries and avoids most rays.
//! * Input checks before meshing: boundary (open) edges, non-manifold edges, degenerate
//!   triangles and self-intersections; inconsistent orientation is fixed by propagation across
//!   edges, inside-out components by their signed volume.

use crate::util::sort::CompactSort;
use super::*;
use crate::geometry::predicates::{orient3d, Sign};
use crate::geometry::{fclamp, fmax, fmin, vmax, vmin};
use crate::model::TriangleMesh;
use obvhs::aabb::Aabb as FAabb;
use obvhs::bvh2::Bvh2;
use super::bvh::build_sah_bvh;
use obvhs::ray::Ray;
use glam::Vec3A;

mod exact;
mod grid;
mod query;
mod repair;

use exact::*;
use grid::*;
use query::*;
pub use repair::*;

/// A polyhedral (complex) domain. See the module documentation.
pub struct PolyhedralDomain {
    verts: Vec<DVec3>,
    tris: Vec<[u32; 3]>,
    /// (inside, outside) labels of each triangle's surface.
    sides: Vec<(Label, Label)>,
    patches: Vec<i32>,
    bvh: Bvh2,
    grid: OccupancyGrid,
    cache: std::cell::RefCell<SegmentCache>,
    bbox: Aabb,
    name: String,
    /// The defects found (empty unless accepted).
    pub defects: SurfaceDefects,
    /// Each subdomain's enclosed volume (closed surfaces only).
    volumes: Option<Vec<(Label, f64)>>,
    /// Are the patches the faces of the input (one surface given with ids)?
    face_ids: bool,
    /// Names of patches and subdomains (see [`PolyhedralDomain::set_names`]).
    names: (crate::model::PatchNames, crate::model::PatchNames),
}

/// Why a polyhedral domain could not be built.
#[derive(Clone, Debug, PartialEq)]
pub struct PolyhedralError {
    /// What is wrong and where.
    pub message: String,
    /// The defects found, when that is the reason.
    pub defects: Option<SurfaceDefects>,
}

impl std::fmt::Display for PolyhedralError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.message)
    }
}

impl std::error::Error for PolyhedralError {}

impl PolyhedralDomain {
    /// The domain inside one closed surface (subdomain 1; patches from the input).
    ///
    /// # Errors
    /// A [`PolyhedralError`] describing the surface's defects (unless `accept_defects`), or
    /// an empty or non-finite input.
    pub fn new(mesh: TriangleMesh, accept_defects: bool, name: &str) -> Result<Self, PolyhedralError> {
        Self::complex(vec![Surface { mesh, inside: 1, outside: 0 }], accept_defects, name)
    }

    /// A polyhedral complex: several closed surfaces, each with the subdomains on its sides.
    ///
    /// # Errors
    /// As [`PolyhedralDomain::new`], for the first surface with defects.
    pub fn complex(surfaces: Vec<Surface>, accept_defects: bool, name: &str) -> Result<Self, PolyhedralError> {
        Self::complex_with_hint(surfaces, accept_defects, name, "--accept-defects")
    }

    /// As [`PolyhedralDomain::complex`], with `accept_hint` naming the option that accepts
    /// defects in the caller's terms (the CLI's `--accept-defects`, the JavaScript
    /// `acceptDefects: true`), for the defect error's "how to fix".
    ///
    /// # Errors
    /// As [`PolyhedralDomain::complex`].
    pub fn complex_with_hint(
        surfaces: Vec<Surface>,
        accept_defects: bool,
        name: &str,
        accept_hint: &str,
    ) -> Result<Self, PolyhedralError> {
        let mut verts = Vec::new();
        let mut tris = Vec::new();
        let mut sides = Vec::new();
        let mut patches = Vec::new();
        let mut surface_of: Vec<u32> = Vec::new();
        let mut all = SurfaceDefects::default();
        // One surface with face ids: its ids are the patches, unchanged. Otherwise (no ids, or
        // a complex) patch ids are 1 + the input's id + 1000 per surface.
        let face_ids = surfaces.len() == 1 && !surfaces[0].mesh.patches.is_empty();
        for (si, mut s) in surfaces.into_iter().enumerate() {
            if s.mesh.triangles.is_empty() {
                return Err(PolyhedralError {
                    message: format!("{name}: surface {} has no triangles", si + 1),
                    defects: None,
                });
            }
            if let Some(i) = s.mesh.vertices.iter().position(|p| !crate::geometry::is_valid_point(*p)) {
                return Err(PolyhedralError {
                    message: format!("{name}: vertex {i} is not finite or exceeds 1e30"),
                    defects: None,
                });
            }
            if s.inside == s.outside {
                return Err(PolyhedralError {
                    message: format!("{name}: surface {} has the same subdomain ({}) on both sides", si + 1, s.inside),
                    defects: None,
                });
            }
            let d = check_and_orient(&mut s.mesh);
            if d.is_blocking() && !accept_defects {
                return Err(PolyhedralError {
                    message: format!(
                        "{name}{}: {}. Repair the surface, or pass {accept_hint} to mesh it anyway",
                        if si > 0 { format!(" (surface {})", si + 1) } else { String::new() },
                        d.describe(&s.mesh.vertices)
                    ),
                    defects: Some(d),
                });
            }
            let base = verts.len() as u32;
            verts.extend_from_slice(&s.mesh.vertices);
            for (k, t) in s.mesh.triangles.iter().enumerate() {
                // A degenerate triangle (accepted) has no area and no plane: it bounds
                // nothing, and a segment in its line would "cross" it anywhere.
                if d.degenerate_triangles.binary_search(&(k as u32)).is_ok() {
                    continue;
                }
                tris.push([t[0] + base, t[1] + base, t[2] + base]);
                sides.push((s.inside, s.outside));
                surface_of.push(si as u32);
                let id = s.mesh.patches.get(k).copied().unwrap_or(0);
                patches.push(if face_ids { id } else { id + 1000 * si as i32 + 1 });
            }
            all.boundary_edges.extend(d.boundary_edges);
            all.nonmanifold_edges.extend(d.nonmanifold_edges);
            all.degenerate_triangles.extend(d.degenerate_triangles);
            all.self_intersections.extend(d.self_intersections);
            all.reoriented += d.reoriented;
            all.inverted_components += d.inverted_components;
        }
        if tris.is_empty() {
            return Err(PolyhedralError {
                message: format!("{name}: every triangle is degenerate (zero area): nothing to mesh"),
                defects: Some(all),
            });
        }
        check_sides(&verts, &tris, &sides, &surface_of, name)?;
        // The volume of each subdomain (for the check of the result), when the surfaces are
        // closed: each triangle, oriented outward from its inside, adds to its inside and
        // takes from its outside.
        let volumes = if all.is_blocking() {
            None
        } else {
            let o = verts[tris[0][0] as usize];
            let mut by: std::collections::BTreeMap<Label, f64> = Default::default();
            for (t, &(i, out)) in tris.iter().zip(&sides) {
                let (a, b, c) = (verts[t[0] as usize] - o, verts[t[1] as usize] - o, verts[t[2] as usize] - o);
                let v = a.dot(b.cross(c)) / 6.0;
                *by.entry(i).or_insert(0.0) += v;
                *by.entry(out).or_insert(0.0) -= v;
            }
            by.remove(&0);
            Some(by.into_iter().collect::<Vec<_>>())
        };
        let mut lo = DVec3::splat(f64::INFINITY);
        let mut hi = DVec3::splat(f64::NEG_INFINITY);
        for p in &verts {
            lo = lo.min(*p);
            hi = hi.max(*p);
        }
        let diag = (hi - lo).length().max(f64::MIN_POSITIVE);
        let bbox = Aabb::new(lo, hi).inflated(0.05 * diag);
        let joined = TriangleMesh { vertices: verts.clone(), triangles: tris.clone(), patches: patches.clone() };
        let (bvh, _) = build_bvh(&joined, 1e-6 * diag);
        let corners: Vec<[DVec3; 3]> = tris.iter().map(|t| t.map(|i| verts[i as usize])).collect();
        let grid = OccupancyGrid::new(&bbox, &corners);
        Ok(PolyhedralDomain {
            verts,
            tris,
            sides,
            patches,
            bvh,
            grid,
            cache: Default::default(),
            bbox,
            name: name.to_string(),
            defects: all,
            volumes,
            face_ids,
            names: Default::default(),
        })
    }

    /// Detects the sharp features of the surfaces (see [`super::features::detect`]; `angle`
    /// in degrees, CGAL's default is 60) and renumbers the patches so that patches separated
    /// by feature curves get distinct ids (1, 2, ...). Returns the feature graph, with the
    /// new patch ids around each curve.
    pub fn detect_features(&mut self, angle_deg: f64) -> super::features::FeatureGraph {
        self.detect_features_with(Some(angle_deg), false)
    }

    /// Detects the features of the surfaces ([`super::detect::detect_with`]): creases when an
    /// angle is given (degrees), and with `face_borders` the curves where the input's faces
    /// meet (one surface given with face ids). With face ids the patches stay the input's ids
    /// (a crease inside a face does not split it); otherwise they are renumbered by crease
    /// (1, 2, ...). Returns the feature graph, with the patch ids around each curve.
    pub fn detect_features_with(&mut self, angle_deg: Option<f64>, face_borders: bool) -> super::features::FeatureGraph {
        let faces = self.face_ids.then(|| super::detect::FaceIds { ids: &self.patches, borders: face_borders });
        let d = super::detect::detect_with(&self.verts, &self.tris, &self.sides, angle_deg, faces);
        self.patches = d.patches;
        d.graph
    }

    /// Sets the names of patch ids and of subdomains (sorted by id) that
    /// [`Domain::patch_names`] and [`Domain::subdomain_names`] give.
    pub fn set_names(&mut self, patches: crate::model::PatchNames, subdomains: crate::model::PatchNames) {
        self.names = (patches, subdomains);
    }

    /// Does the domain keep the input's face ids as its patches (one surface given with ids)?
    pub fn has_face_ids(&self) -> bool {
        self.face_ids
    }

    /// The distinct face ids (patches), sorted.
    pub fn distinct_patches(&self) -> Vec<i32> {
        let mut p = self.patches.clone();
        p.compact_sort();
        p.dedup();
        p
    }

    /// The triangles' patch ids (after [`PolyhedralDomain::detect_features`], the feature
    /// patches).
    pub fn patches(&self) -> &[i32] {
        &self.patches
    }

}

impl Domain for PolyhedralDomain {
    fn bbox(&self) -> Aabb {
        self.bbox
    }

    fn label(&self, p: DVec3) -> Result<Label, DomainError> {
        Ok(self.cast_label(p))
    }

    fn label_batch(&self, points: &[DVec3], out: &mut [Label]) -> Result<(), DomainError> {
        for (p, o) in points.iter().zip(out.iter_mut()) {
            *o = self.cast_label(*p);
        }
        Ok(())
    }

    fn uses_label_hints(&self) -> bool {
        true
    }

    fn label_batch_near(&self, points: &[DVec3], known: &[(DVec3, Label)], out: &mut [Label]) -> Result<(), DomainError> {
        // One test for the whole batch (the new cells of one insertion): when no triangle is
        // near the region of all the points and hints, every segment from a point to its hint
        // touches nothing and the point has its hint's label (as `label_along` would say).
        if self.region_is_empty(points.iter().copied().chain(known.iter().map(|k| k.0))) {
            for ((p, (_, lq)), o) in points.iter().zip(known).zip(out.iter_mut()) {
                *o = if self.bbox.contains(*p) { *lq } else { 0 };
            }
            return Ok(());
        }
        let mut s = Vec::new();
        for ((p, (q, lq)), o) in points.iter().zip(known).zip(out.iter_mut()) {
            *o = if !self.bbox.contains(*p) {
                0
            } else {
                match self.label_along(*p, *q, *lq, &mut s) {
                    Some(l) => l,
                    None => self.cast_label(*p),
                }
            };
        }
        Ok(())
    }

    fn intersect_segment(&self, q: &SegmentQuery) -> Result<Option<SurfacePoint>, DomainError> {
        let mut s = Vec::new();
        let Some((t, tri, a_front)) = self.nearest_crossing(q.a, q.b, &mut s) else {
            return Ok(None);
        };
        let (inside, outside) = self.sides[tri as usize];
        // From the end nearer the plane, for precision when the other end is far.
        let p = self.tri(tri as usize);
        let n = (p[1] - p[0]).cross(p[2] - p[0]);
        let (da, db) = (n.dot(q.a - p[0]), n.dot(q.b - p[0]));
        let point = if da.abs() > db.abs() && da != db {
            q.b + (q.a - q.b) * fclamp(db / (db - da), 0.0, 1.0)
        } else {
            q.a + (q.b - q.a) * t
        };
        let sides = if a_front { (outside, inside) } else { (inside, outside) };
        Ok(Some(SurfacePoint { point, sides, patch: self.patches[tri as usize] }))
    }

    fn intersect_segments(&self, qs: &[SegmentQuery], out: &mut Vec<Option<SurfacePoint>>) -> Result<(), DomainError> {
        out.clear();
        // One test for the whole batch (the new facets of one insertion), as for labels.
        if self.region_is_empty(qs.iter().flat_map(|q| [q.a, q.b])) {
            out.resize(qs.len(), None);
            return Ok(());
        }
        for q in qs {
            out.push(self.intersect_segment(q)?);
        }
        Ok(())
    }

    /// A point inside each triangle (near its centroid, randomly moved by `seed` so that
    /// symmetric inputs do not give cospherical points), thinned to about `2.5 * size`
    /// apart, with at least 4 per connected component of the surface, spanning 3D.
    fn initial_points(&self, size: f64, seed: u64) -> Result<Vec<SurfacePoint>, DomainError> {
        let nt = self.tris.len();
        // The point of triangle `i`: barycentric coordinates in [0.25, 0.42], normalized.
        let centroid = |i: usize| {
            let p = self.tri(i);
            let mut r = crate::rng::Rng::new(seed ^ (i as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15));
            let w = [0; 3].map(|_| r.range_f64(0.25, 0.42));
            (p[0] * w[0] + p[1] * w[1] + p[2] * w[2]) / (w[0] + w[1] + w[2])
        };
        // Components by shared vertices (union-find).
        let mut parent: Vec<usize> = (0..self.verts.len()).collect();
        fn root(p: &mut [usize], mut x: usize) -> usize {
            while p[x] != x {
                p[x] = p[p[x]];
                x = p[x];
            }
            x
        }
        for t in &self.tris {
            let a = root(&mut parent, t[0] as usize);
            for &k in &t[1..] {
                let b = root(&mut parent, k as usize);
                if a != b {
                    parent[a.max(b)] = a.min(b);
                }
            }
        }
        let mut comps: std::collections::BTreeMap<usize, Vec<usize>> = std::collections::BTreeMap::new();
        for i in 0..nt {
            let r = root(&mut parent, self.tris[i][0] as usize);
            comps.entry(r).or_default().push(i);
        }
        let dmin = 2.5 * size;
        let cell = dmin.max(f64::MIN_POSITIVE);
        let mut out = Vec::new();
        for (_, list) in comps {
            let mut grid: std::collections::HashMap<(i64, i64, i64), Vec<DVec3>> = std::collections::HashMap::new();
            let mut kept: Vec<(DVec3, usize)> = Vec::new();
            for &i in &list {
                let c = centroid(i);
                let g = ((c - self.bbox.min) / cell).floor();
                let (gx, gy, gz) = (g.x as i64, g.y as i64, g.z as i64);
                let mut near = false;
                'outer: for dx in -1..=1 {
                    for dy in -1..=1 {
                        for dz in -1..=1 {
                            if let Some(v) = grid.get(&(gx + dx, gy + dy, gz + dz)) {
                                if v.iter().any(|q| (*q - c).length() < dmin) {
                                    near = true;
                                    break 'outer;
                                }
                            }
                        }
                    }
                }
                if !near {
                    grid.entry((gx, gy, gz)).or_default().push(c);
                    kept.push((c, i));
                }
            }
            while kept.len() < 4 && kept.len() < list.len() {
                let far = list
                    .iter()
                    .map(|&i| {
                        let c = centroid(i);
                        (kept.iter().map(|k| (k.0 - c).length()).fold(f64::INFINITY, f64::min), c, i)
                    })
                    .filter(|x| x.0 > 0.0)
                    .max_by(|a, b| a.0.partial_cmp(&b.0).unwrap());
                match far {
                    Some((_, c, i)) => kept.push((c, i)),
                    None => break,
                }
            }
            // The kept points must span 3D (a symmetric surface such as a cube split along
            // its face diagonals has 4 far-apart centroids in one plane, whose triangulation
            // is flat): when the kept points are (nearly) collinear, then (nearly) coplanar,
            // compared with the component's other points, add the one farthest from their
            // line, then from their plane.
            for dim in [1usize, 2] {
                if kept.is_empty() {
                    break;
                }
                // The line through the first kept point and the kept point farthest from it;
                // the plane through that line and the kept point farthest from it.
                let p0 = kept[0].0;
                let p1 = kept.iter().map(|k| k.0).max_by(|a, b| (*a - p0).length().total_cmp(&(*b - p0).length())).unwrap();
                let u = p1 - p0;
                let from_line = |c: DVec3| if u == DVec3::ZERO { (c - p0).length() } else { u.cross(c - p0).length() / u.length() };
                let p2 = kept.iter().map(|k| k.0).max_by(|a, b| from_line(*a).total_cmp(&from_line(*b))).unwrap();
                let n = u.cross(p2 - p0);
                let dist = |c: DVec3| -> f64 {
                    if dim == 1 || n == DVec3::ZERO {
                        from_line(c)
                    } else {
                        (c - p0).dot(n).abs() / n.length()
                    }
                };
                let kept_spread = kept.iter().map(|k| dist(k.0)).fold(0.0, f64::max);
                let far = list.iter().map(|&i| (dist(centroid(i)), i)).max_by(|a, b| a.0.total_cmp(&b.0));
                if let Some((d, i)) = far {
                    if d > 0.0 && kept_spread < 0.25 * d && !kept.iter().any(|k| k.1 == i) {
                        kept.push((centroid(i), i));
                    }
                }
            }
            for (c, i) in kept {
                out.push(SurfacePoint { point: c, sides: self.sides[i], patch: self.patches[i] });
            }
        }
        Ok(out)
    }

    fn max_patch_id(&self) -> i32 {
        self.patches.iter().copied().max().unwrap_or(0).max(0)
    }

    fn bipolar(&self) -> bool {
        false
    }

    fn patch_names(&self) -> crate::model::PatchNames {
        self.names.0.clone()
    }

    fn subdomain_names(&self) -> crate::model::PatchNames {
        self.names.1.clone()
    }

    fn known_volumes(&self) -> Option<Vec<(Label, f64)>> {
        self.volumes.clone()
    }

    fn thickness(&self, cap: f64, max_samples: usize) -> Option<super::thickness::ThicknessField> {
        let tris: Vec<[DVec3; 3]> = (0..self.tris.len()).map(|i| self.tri(i)).collect();
        let mut scratch = Vec::new();
        Some(super::thickness::ThicknessField::sample(&tris, cap, max_samples, |src, p, d, len| {
            self.facing_hit(src, p, d, len, &mut scratch)
        }))
    }

    fn describe(&self) -> String {
        self.name.clone()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A cube [0,1]^3 as 12 outward triangles.
    fn cube() -> TriangleMesh {
        let v: Vec<DVec3> = (0..8).map(|i| DVec3::new((i & 1) as f64, ((i >> 1) & 1) as f64, ((i >> 2) & 1) as f64)).collect();
        let quads = [[0, 2, 3, 1], [4, 5, 7, 6], [0, 1, 5, 4], [2, 6, 7, 3], [0, 4, 6, 2], [1, 3, 7, 5]];
        let mut t = Vec::new();
        for q in quads {
            t.push([q[0], q[1], q[2]]);
            t.push([q[0], q[2], q[3]]);
        }
        let n = t.len();
        TriangleMesh { vertices: v, triangles: t, patches: vec![0; n] }
    }

    #[test]
    fn cube_labels_and_crossings() {
        let d = PolyhedralDomain::new(cube(), false, "cube").unwrap();
        assert_eq!(d.defects.reoriented, 0);
        assert_eq!(d.defects.inverted_components, 0);
        assert_eq!(d.label(DVec3::splat(0.5)).unwrap(), 1);
        assert_eq!(d.label(DVec3::new(1.5, 0.5, 0.5)).unwrap(), 0);
        assert_eq!(d.label(DVec3::new(0.999, 0.001, 0.5)).unwrap(), 1);
        let q = SegmentQuery { a: DVec3::splat(0.5), b: DVec3::new(2.0, 0.5, 0.5), la: 1, lb: 0 };
        let s = d.intersect_segment(&q).unwrap().unwrap();
        assert!((s.point - DVec3::new(1.0, 0.5, 0.5)).length() < 1e-12);
        assert_eq!(s.sides, (1, 0));
        let r = SegmentQuery { a: DVec3::new(2.0, 0.3, 0.4), b: DVec3::new(0.6, 0.3, 0.4), la: 0, lb: 1 };
        assert_eq!(d.intersect_segment(&r).unwrap().unwrap().sides, (0, 1));
        let none = SegmentQuery { a: DVec3::splat(0.4), b: DVec3::splat(0.6), la: 1, lb: 1 };
        assert!(d.intersect_segment(&none).unwrap().is_none());
    }

    #[test]
    fn inside_out_and_inconsistent_orientation_are_fixed() {
        let mut m = cube();
        for t in &mut m.triangles {
            t.swap(1, 2);
        }
        let d = PolyhedralDomain::new(m, false, "inverted").unwrap();
        assert_eq!(d.defects.inverted_components, 1);
        assert_eq!(d.label(DVec3::splat(0.5)).unwrap(), 1);
        let mut m = cube();
        m.triangles[3].swap(1, 2);
        m.triangles[7].swap(0, 1);
        let d = PolyhedralDomain::new(m, false, "mixed").unwrap();
        assert_eq!(d.defects.reoriented, 2);
        assert_eq!(d.label(DVec3::splat(0.5)).unwrap(), 1);
    }

    #[test]
    fn defects_are_reported() {
        let mut open = cube();
        open.triangles.pop();
        open.patches.pop();
        let e = PolyhedralDomain::new(open, false, "open").err().unwrap();
        assert_eq!(e.defects.as_ref().unwrap().boundary_edges.len(), 3);
        assert!(e.message.contains("boundary edges"), "{}", e.message);
        let mut nm = cube();
        nm.triangles.push([0, 2, 3]);
        nm.patches.push(0);
        let e = PolyhedralDomain::new(nm, false, "non-manifold").err().unwrap();
        assert!(!e.defects.unwrap().nonmanifold_edges.is_empty());
        let mut two = cube();
        // A second cube shifted by (0.5, 0.5, 0.5): the surfaces cross.
        let base = two.vertices.len() as u32;
        let c2 = cube();
        two.vertices.extend(c2.vertices.iter().map(|p| *p + DVec3::splat(0.5)));
        two.triangles.extend(c2.triangles.iter().map(|t| [t[0] + base, t[1] + base, t[2] + base]));
        two.patches.extend(c2.patches);
        let e = PolyhedralDomain::new(two, false, "crossing").err().unwrap();
        assert!(!e.defects.unwrap().self_intersections.is_empty(), "{}", e.message);
        let mut deg = cube();
        deg.vertices.push(DVec3::new(0.5, 0.0, 0.0));
        deg.triangles.push([0, 8, 1]);
        deg.patches.push(0);
        let e = PolyhedralDomain::new(deg, false, "degenerate").err().unwrap();
        assert_eq!(e.defects.unwrap().degenerate_triangles, vec![12]);
    }

    #[test]
    fn hinted_labels_agree_with_ray_casting() {
        let d = PolyhedralDomain::new(cube(), false, "cube").unwrap();
        let mut r = crate::rng::Rng::new(4);
        let pts: Vec<DVec3> = (0..500).map(|_| DVec3::new(r.range_f64(-0.2, 1.2), r.range_f64(-0.2, 1.2), r.range_f64(-0.2, 1.2))).collect();
        let known: Vec<(DVec3, Label)> = pts
            .iter()
            .map(|p| {
                let q = *p + DVec3::new(r.range_f64(-0.3, 0.3), r.range_f64(-0.3, 0.3), r.range_f64(-0.3, 0.3));
                (q, d.label(q).unwrap())
            })
            .collect();
        let mut a = vec![0; pts.len()];
        let mut b = vec![0; pts.len()];
        d.label_batch(&pts, &mut a).unwrap();
        d.label_batch_near(&pts, &known, &mut b).unwrap();
        assert_eq!(a, b);
        let inside = |p: &DVec3| (0.0..1.0).contains(&p.x) && (0.0..1.0).contains(&p.y) && (0.0..1.0).contains(&p.z);
        for (p, l) in pts.iter().zip(&a) {
            assert_eq!(*l, inside(p) as Label, "{p:?}");
        }
    }
}

