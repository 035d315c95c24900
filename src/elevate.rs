//! Second-order (10-node) tetrahedra from a mesh and its domain.
//!
//! Every edge of the mesh gets a node: an interior edge at its midpoint; a boundary edge (an
//! edge of the boundary or interface triangles) on the domain's surface, found by a segment
//! query through the oracle along the surface's normal at the midpoint (the polyhedral
//! domain's exact crossing with the input triangles, the polished zero of a function, the
//! label boundary of an image); a feature edge (between consecutive protecting balls) on its
//! polyline of the feature graph, at the middle of the arc between its ends. Each element's
//! Jacobian determinant is then evaluated at its ten nodes (the isoparametric map of the
//! quadratic tetrahedron, whose determinant is a polynomial of degree 3); where a curved edge
//! leaves an element's determinant non-positive somewhere, its curved edges are made straight
//! again (node at the midpoint), until every element is valid: a straight tetrahedron of the
//! output is positively oriented, so this ends. Such edges are counted
//! ([`Order2::straight_edges`]).
//!
//! Node numbering: the mesh's vertices first, then one node per edge in sorted order of the
//! edge's vertex pair. Connectivity follows Gmsh's node order (`MSH` types 11, 9 and 8):
//! tetrahedron `v0 v1 v2 v3 e01 e12 e02 e03 e23 e13`, triangle `v0 v1 v2 e01 e12 e20`, line
//! `v0 v1 e01`. See P. G. Ciarlet and P.-A. Raviart, "Interpolation theory over curved
//! elements, with applications to finite element methods" (1972) for the isoparametric
//! elements.

use crate::util::sort::CompactSort;
use crate::domain::features::{point_segment_distance, Curve, FeatureGraph};
use crate::domain::{Domain, DomainError, Label, SegmentQuery};
use crate::geometry::DVec3;
use crate::mesh::Mesh;

/// A mesh's second-order nodes and elements (see the module documentation).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Order2 {
    /// The vertex pair (sorted) of each edge node, stride 2.
    pub edges: Vec<u32>,
    /// The edge nodes' coordinates, stride 3; edge node `k` is node `num_vertices + k`.
    pub edge_nodes: Vec<f64>,
    /// The dimension of the feature each edge node lies on: 1 on a feature curve, 2 on a
    /// surface, 3 inside.
    pub edge_dimensions: Vec<u8>,
    /// 10-node tetrahedra (Gmsh order), stride 10, in the order of the mesh's tetrahedra.
    pub tetrahedra10: Vec<u32>,
    /// 6-node triangles (Gmsh order), stride 6, in the order of the mesh's triangles.
    pub triangles6: Vec<u32>,
    /// 3-node lines of the feature edges (ends, then the edge node), stride 3.
    pub lines3: Vec<u32>,
    /// Boundary and feature edges left straight: because their curved node made an element's
    /// Jacobian determinant non-positive at one of its nodes, or (`unplaced_edges` of them)
    /// because no surface point was found near their midpoint.
    pub straight_edges: usize,
    /// Boundary edges whose surface point was not found near the midpoint (left straight;
    /// counted in `straight_edges` too).
    pub unplaced_edges: usize,
}

impl Order2 {
    /// Number of edge nodes.
    pub fn num_edge_nodes(&self) -> usize {
        self.edge_nodes.len() / 3
    }

    /// Edge node `k`.
    pub fn edge_node(&self, k: usize) -> DVec3 {
        DVec3::new(self.edge_nodes[3 * k], self.edge_nodes[3 * k + 1], self.edge_nodes[3 * k + 2])
    }

    /// The warning to report when some boundary edges stayed straight.
    pub fn warning(&self) -> Option<String> {
        if self.straight_edges == 0 && self.unplaced_edges == 0 {
            return None;
        }
        let mut s = String::new();
        let inverting = self.straight_edges - self.unplaced_edges;
        if inverting > 0 {
            s.push_str(&format!(
                "{inverting} boundary edges of the second-order mesh stay straight: curved, they would make an element's \
                 Jacobian determinant non-positive (a finer mesh near the surface avoids it)"
            ));
        }
        if self.unplaced_edges > 0 {
            if !s.is_empty() {
                s.push_str("; ");
            }
            s.push_str(&format!(
                "{} boundary edges of the second-order mesh stay straight: no surface point was found near their midpoint",
                self.unplaced_edges
            ));
        }
        Some(s)
    }
}

/// Gmsh's edge order of the 10-node tetrahedron: nodes 4..9 lie on these corner pairs.
pub const TET10_EDGES: [(usize, usize); 6] = [(0, 1), (1, 2), (0, 2), (0, 3), (2, 3), (1, 3)];

/// Gmsh's edge order of the 6-node triangle.
pub const TRI6_EDGES: [(usize, usize); 3] = [(0, 1), (1, 2), (2, 0)];

/// The edges of a mesh (of its tetrahedra, triangles and feature edges) in sorted order of
/// their vertex pairs: row `a` lists the larger vertices `b > a` of the edges `(a, b)`,
/// sorted; edge `k` is the `k`-th entry.
struct EdgeTable {
    /// Row starts, one per vertex and one more.
    start: Vec<u32>,
    /// The larger vertex of each edge.
    other: Vec<u32>,
    /// The smaller vertex of each edge.
    first: Vec<u32>,
}

impl EdgeTable {
    fn new(mesh: &Mesh) -> EdgeTable {
        let nv = mesh.num_vertices();
        let pairs = || {
            let tets = mesh.tetrahedra.chunks_exact(4).flat_map(|t| TET10_EDGES.iter().map(move |&(i, j)| (t[i], t[j])));
            let tris = mesh.triangles.chunks_exact(3).flat_map(|t| TRI6_EDGES.iter().map(move |&(i, j)| (t[i], t[j])));
            let lines = mesh.feature_edges.chunks_exact(2).map(|e| (e[0], e[1]));
            tets.chain(tris).chain(lines).map(|(a, b)| if a < b { (a, b) } else { (b, a) })
        };
        // Rows with repeats, then each sorted and made distinct in place.
        let mut start = vec![0u32; nv + 1];
        for (a, _) in pairs() {
            start[a as usize + 1] += 1;
        }
        for v in 0..nv {
            start[v + 1] += start[v];
        }
        let mut fill = start.clone();
        let mut other = vec![0u32; start[nv] as usize];
        for (a, b) in pairs() {
            other[fill[a as usize] as usize] = b;
            fill[a as usize] += 1;
        }
        let mut w = 0usize;
        let mut first = Vec::new();
        for v in 0..nv {
            let (lo, hi) = (start[v] as usize, start[v + 1] as usize);
            other[lo..hi].compact_sort();
            start[v] = w as u32;
            let mut prev = None;
            for k in lo..hi {
                let b = other[k];
                if prev != Some(b) {
                    other[w] = b;
                    first.push(v as u32);
                    w += 1;
                    prev = Some(b);
                }
            }
        }
        start[nv] = w as u32;
        other.truncate(w);
        EdgeTable { start, other, first }
    }

    fn len(&self) -> usize {
        self.other.len()
    }

    /// The number of the edge `(a, b)` (either order).
    ///
    /// # Panics
    /// When it is not an edge of the mesh (a caller's bug).
    #[inline]
    fn index(&self, a: u32, b: u32) -> u32 {
        let (a, b) = if a < b { (a, b) } else { (b, a) };
        let (lo, hi) = (self.start[a as usize] as usize, self.start[a as usize + 1] as usize);
        lo as u32 + self.other[lo..hi].iter().position(|&x| x == b).expect("an edge of the mesh") as u32
    }

    /// The vertices of edge `k`, smaller first.
    #[inline]
    fn ends(&self, k: usize) -> (u32, u32) {
        (self.first[k], self.other[k])
    }
}

/// The determinant of the 10-node tetrahedron's Jacobian at each of its nodes (Gmsh order:
/// the corners, then the edge nodes of [`TET10_EDGES`]), for corner positions `x[0..4]` and
/// edge node positions `x[4..10]`.
pub fn tet10_jacobians(x: &[DVec3; 10]) -> [f64; 10] {
    // Edge node of corners (i, j).
    let mut e = [[DVec3::ZERO; 4]; 4];
    for (k, &(i, j)) in TET10_EDGES.iter().enumerate() {
        e[i][j] = x[4 + k];
        e[j][i] = x[4 + k];
    }
    // With barycentric coordinates L0..L3 (L0 = 1 - u - v - w), the shape functions are
    // Li (2 Li - 1) and 4 Li Lj; D_i = d x / d Li = (4 Li - 1) x_i + sum_j 4 Lj x_ij, and the
    // Jacobian's columns are D_a - D_0.
    let det_at = |l: [f64; 4]| -> f64 {
        let mut d = [DVec3::ZERO; 4];
        for i in 0..4 {
            let mut s = x[i] * (4.0 * l[i] - 1.0);
            for j in 0..4 {
                if j != i && l[j] != 0.0 {
                    s += e[i][j] * (4.0 * l[j]);
                }
            }
            d[i] = s;
        }
        let (g1, g2, g3) = (d[1] - d[0], d[2] - d[0], d[3] - d[0]);
        g1.dot(g2.cross(g3))
    };
    let mut out = [0.0; 10];
    for (k, o) in out.iter_mut().enumerate().take(4) {
        let mut l = [0.0; 4];
        l[k] = 1.0;
        *o = det_at(l);
    }
    for (k, &(i, j)) in TET10_EDGES.iter().enumerate() {
        let mut l = [0.0; 4];
        l[i] = 0.5;
        l[j] = 0.5;
        out[4 + k] = det_at(l);
    }
    out
}

/// An element is kept curved when its smallest Jacobian determinant at the nodes is above
/// this fraction of the straight element's (six times its volume).
pub const MIN_JACOBIAN_RATIO: f64 = 1e-6;

/// The side pair of a boundary edge whose triangles have different side pairs (a junction:
/// it stays straight).
const JUNCTION: (Label, Label) = (Label::MIN, Label::MIN);

/// The mesh's second-order nodes and elements (see the module documentation). `features`:
/// the feature graph the mesh was protected with (its curves are the polylines of the
/// feature edges' `edge_labels`); without it feature edges stay straight.
///
/// # Errors
/// A [`DomainError`] from the domain's oracle.
pub fn elevate(mesh: &Mesh, domain: &dyn Domain, features: Option<&FeatureGraph>) -> Result<Order2, DomainError> {
    // Every edge, numbered in sorted order of its vertex pair: the larger vertices of the
    // edges of each smaller vertex, sorted and distinct (compressed rows by smaller vertex).
    let edges = EdgeTable::new(mesh);
    let ne = edges.len();
    let index = |a: u32, b: u32| edges.index(a, b);
    // The edges of each tetrahedron, in Gmsh's order.
    let tet_edge_ids: Vec<[u32; 6]> = mesh.tetrahedra.chunks_exact(4).map(|t| TET10_EDGES.map(|(i, j)| index(t[i], t[j]))).collect();
    let mut nodes: Vec<DVec3> = (0..ne).map(|k| edge_midpoint(mesh, &edges, k)).collect();
    let mut dims = vec![3u8; ne];
    let (normal, sides) = boundary_edges(mesh, &edges, &mut dims);
    let mut curved = vec![false; ne];
    place_feature_nodes(mesh, &edges, features, &mut dims, &mut nodes, &mut curved);
    let unplaced = place_surface_nodes(mesh, domain, &edges, &dims, &normal, &sides, &mut nodes, &mut curved)?;
    let straight = straighten_invalid(mesh, &edges, &tet_edge_ids, &mut nodes, &mut curved);
    Ok(assemble(mesh, &edges, &tet_edge_ids, &nodes, dims, straight, unplaced))
}

/// The midpoint of edge `k`'s chord.
fn edge_midpoint(mesh: &Mesh, edges: &EdgeTable, k: usize) -> DVec3 {
    let (a, b) = edges.ends(k);
    (mesh.vertex(a) + mesh.vertex(b)) * 0.5
}

/// Marks the boundary edges (dimension 2) and gives, per edge, the sum of its triangles'
/// area normals (out of the first side) and its side pair ([`JUNCTION`] where triangles of
/// different side pairs meet).
fn boundary_edges(mesh: &Mesh, edges: &EdgeTable, dims: &mut [u8]) -> (Vec<DVec3>, Vec<Option<(Label, Label)>>) {
    let ne = edges.len();
    let mut normal = vec![DVec3::ZERO; ne];
    let mut sides: Vec<Option<(Label, Label)>> = vec![None; ne];
    for (t, s) in mesh.triangles.chunks_exact(3).zip(mesh.triangle_subdomains.chunks_exact(2)) {
        let p = [mesh.vertex(t[0]), mesh.vertex(t[1]), mesh.vertex(t[2])];
        let n = (p[1] - p[0]).cross(p[2] - p[0]);
        for &(i, j) in &TRI6_EDGES {
            let k = edges.index(t[i], t[j]) as usize;
            dims[k] = 2;
            normal[k] += n;
            let pair = (s[0], s[1]);
            sides[k] = match sides[k] {
                None => Some(pair),
                Some(q) if q == pair => Some(q),
                Some(_) => Some(JUNCTION),
            };
        }
    }
    (normal, sides)
}

/// Feature edges (dimension 1): their nodes at the arc midpoint of their polylines.
fn place_feature_nodes(
    mesh: &Mesh,
    edges: &EdgeTable,
    features: Option<&FeatureGraph>,
    dims: &mut [u8],
    nodes: &mut [DVec3],
    curved: &mut [bool],
) {
    for (e, &label) in mesh.feature_edges.chunks_exact(2).zip(&mesh.edge_labels) {
        let k = edges.index(e[0], e[1]) as usize;
        dims[k] = 1;
        let curve = features.and_then(|g| usize::try_from(label - 1).ok().and_then(|c| g.curves.get(c)));
        if let Some(c) = curve {
            if let Some(p) = arc_midpoint(c, mesh.vertex(e[0]), mesh.vertex(e[1])) {
                curved[k] = p != nodes[k];
                nodes[k] = p;
            }
        }
    }
}

/// Boundary edges on the surface: one label batch (bipolar domains) and one segment batch
/// along the edges' normals. Returns the number of boundary edges left unplaced.
#[allow(clippy::too_many_arguments)]
fn place_surface_nodes(
    mesh: &Mesh,
    domain: &dyn Domain,
    edges: &EdgeTable,
    dims: &[u8],
    normal: &[DVec3],
    sides: &[Option<(Label, Label)>],
    nodes: &mut [DVec3],
    curved: &mut [bool],
) -> Result<usize, DomainError> {
    let ne = edges.len();
    let boundary: Vec<usize> = (0..ne).filter(|&k| dims[k] == 2 && sides[k].is_some_and(|s| s != JUNCTION)).collect();
    let bipolar = domain.bipolar();
    let mut probe = Vec::with_capacity(3 * boundary.len());
    let mut reach = Vec::with_capacity(boundary.len());
    for &k in &boundary {
        let (a, b) = edges.ends(k);
        let r = 0.5 * (mesh.vertex(b) - mesh.vertex(a)).length();
        let n = normal[k].normalize_or_zero();
        let m = nodes[k];
        probe.extend_from_slice(&[m, m + n * r, m - n * r]);
        reach.push(r);
    }
    let mut labels = vec![0 as Label; probe.len()];
    if bipolar {
        domain.label_batch(&probe, &mut labels)?;
    }
    let mut queries = Vec::with_capacity(2 * boundary.len());
    let mut owner = Vec::with_capacity(2 * boundary.len());
    for (i, _) in boundary.iter().enumerate() {
        let (m, lm) = (probe[3 * i], labels[3 * i]);
        for end in 1..3 {
            let (p, l) = (probe[3 * i + end], labels[3 * i + end]);
            if !bipolar || l != lm {
                queries.push(SegmentQuery { a: m, b: p, la: lm, lb: l });
                owner.push(i);
            }
        }
    }
    let mut found = Vec::with_capacity(queries.len());
    domain.intersect_segments(&queries, &mut found)?;
    let mut best: Vec<Option<(f64, DVec3)>> = vec![None; boundary.len()];
    for ((q, f), &i) in queries.iter().zip(&found).zip(&owner) {
        let Some(sp) = f else { continue };
        let (s0, s1) = sides[boundary[i]].expect("a boundary edge");
        let same = (sp.sides == (s0, s1)) || (sp.sides == (s1, s0));
        let d = (sp.point - q.a).length();
        if same && d <= reach[i] && best[i].is_none_or(|(bd, _)| d < bd) {
            best[i] = Some((d, sp.point));
        }
    }
    let mut unplaced = 0;
    for (i, &k) in boundary.iter().enumerate() {
        match best[i] {
            Some((_, p)) => {
                curved[k] = p != nodes[k];
                nodes[k] = p;
            }
            None => unplaced += 1,
        }
    }
    Ok(unplaced)
}

/// Validity: straightens the curved edges of elements whose Jacobian determinant is not
/// positive at a node, until none is left. Returns the number of edges straightened.
fn straighten_invalid(
    mesh: &Mesh,
    edges: &EdgeTable,
    tet_edge_ids: &[[u32; 6]],
    nodes: &mut [DVec3],
    curved: &mut [bool],
) -> usize {
    let tet_edges = |c: usize| -> [usize; 6] { tet_edge_ids[c].map(|k| k as usize) };
    let mut suspects: Vec<usize> = (0..mesh.num_tetrahedra()).filter(|&c| tet_edges(c).iter().any(|&k| curved[k])).collect();
    let mut straight = 0;
    loop {
        let mut changed = false;
        suspects.retain(|&c| {
            let t = &mesh.tetrahedra[4 * c..4 * c + 4];
            let ek = tet_edges(c);
            if !ek.iter().any(|&k| curved[k]) {
                return false;
            }
            if element_is_valid(mesh, t, &ek, nodes) {
                return true;
            }
            // Straighten its curved edges one at a time, the farthest from its chord first,
            // until it is valid (its neighbours along those edges are checked again).
            let mid = |k: usize| edge_midpoint(mesh, edges, k);
            let mut order: Vec<usize> = ek.iter().copied().filter(|&k| curved[k]).collect();
            order.compact_sort_by(|&x, &y| (nodes[y] - mid(y)).length_squared().total_cmp(&(nodes[x] - mid(x)).length_squared()).then(x.cmp(&y)));
            order.dedup();
            for k in order {
                nodes[k] = mid(k);
                curved[k] = false;
                straight += 1;
                if element_is_valid(mesh, t, &ek, nodes) {
                    break;
                }
            }
            changed = true;
            ek.iter().any(|&k| curved[k])
        });
        if !changed {
            break;
        }
    }
    straight
}

/// The [`Order2`] of the mesh from its edges' nodes.
fn assemble(
    mesh: &Mesh,
    edges: &EdgeTable,
    tet_edge_ids: &[[u32; 6]],
    nodes: &[DVec3],
    dims: Vec<u8>,
    straight: usize,
    unplaced: usize,
) -> Order2 {
    let (nv, ne) = (mesh.num_vertices() as u32, edges.len());
    let index = |a: u32, b: u32| edges.index(a, b);
    let mut out = Order2 {
        edges: Vec::with_capacity(2 * ne),
        edge_nodes: Vec::with_capacity(3 * ne),
        edge_dimensions: dims,
        tetrahedra10: Vec::with_capacity(10 * mesh.num_tetrahedra()),
        triangles6: Vec::with_capacity(6 * mesh.num_triangles()),
        lines3: Vec::with_capacity(3 * mesh.num_feature_edges()),
        straight_edges: straight + unplaced,
        unplaced_edges: unplaced,
    };
    for (k, p) in nodes.iter().enumerate() {
        let (a, b) = edges.ends(k);
        out.edges.extend_from_slice(&[a, b]);
        out.edge_nodes.extend_from_slice(&[p.x, p.y, p.z]);
    }
    for (t, e) in mesh.tetrahedra.chunks_exact(4).zip(tet_edge_ids) {
        out.tetrahedra10.extend_from_slice(t);
        out.tetrahedra10.extend(e.iter().map(|&k| nv + k));
    }
    for t in mesh.triangles.chunks_exact(3) {
        out.triangles6.extend_from_slice(t);
        out.triangles6.extend(TRI6_EDGES.iter().map(|&(i, j)| nv + index(t[i], t[j])));
    }
    for e in mesh.feature_edges.chunks_exact(2) {
        out.lines3.extend_from_slice(&[e[0], e[1], nv + index(e[0], e[1])]);
    }
    out
}

/// Is the element with corners `t` and edge nodes `nodes[ek[..]]` valid: its Jacobian
/// determinant above [`MIN_JACOBIAN_RATIO`] of the straight element's at each node?
fn element_is_valid(mesh: &Mesh, t: &[u32], ek: &[usize; 6], nodes: &[DVec3]) -> bool {
    let mut x = [DVec3::ZERO; 10];
    for i in 0..4 {
        x[i] = mesh.vertex(t[i]);
    }
    for (j, &k) in ek.iter().enumerate() {
        x[4 + j] = nodes[k];
    }
    let straight = (x[1] - x[0]).dot((x[2] - x[0]).cross(x[3] - x[0]));
    let bound = MIN_JACOBIAN_RATIO * straight.abs();
    tet10_jacobians(&x).iter().all(|&d| d > bound)
}

/// The point of the polyline at the middle (by arc length) between the points nearest to
/// `a` and `b` (the feature edge's ends, centers of protecting balls on it); for a closed
/// loop, along the shorter way round. `None` when the curve is degenerate.
fn arc_midpoint(c: &Curve, a: DVec3, b: DVec3) -> Option<DVec3> {
    let (sa, sb) = (arc_parameter(c, a)?, arc_parameter(c, b)?);
    let len = c.length();
    let (mut lo, mut hi) = if sa <= sb { (sa, sb) } else { (sb, sa) };
    if c.closed && hi - lo > 0.5 * len {
        // The shorter way round passes the loop's start.
        (lo, hi) = (hi, lo + len);
    }
    Some(c.point_at(0.5 * (lo + hi)))
}

/// The arc length of the point of the polyline nearest to `p`.
fn arc_parameter(c: &Curve, p: DVec3) -> Option<f64> {
    let arc = c.arc_lengths();
    let mut best: Option<(f64, f64)> = None;
    for k in 1..c.points.len() {
        let (a, b) = (c.points[k - 1], c.points[k]);
        let d = point_segment_distance(p, a, b);
        if best.is_none_or(|(bd, _)| d < bd) {
            let ab = b - a;
            let l2 = ab.length_squared();
            let t = if l2 > 0.0 { ((p - a).dot(ab) / l2).clamp(0.0, 1.0) } else { 0.0 };
            best = Some((d, arc[k - 1] + t * (arc[k] - arc[k - 1])));
        }
    }
    best.map(|b| b.1)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn corners() -> [DVec3; 4] {
        [DVec3::ZERO, DVec3::X, DVec3::Y, DVec3::Z]
    }

    fn straight(c: [DVec3; 4]) -> [DVec3; 10] {
        let mut x = [DVec3::ZERO; 10];
        x[..4].copy_from_slice(&c);
        for (k, &(i, j)) in TET10_EDGES.iter().enumerate() {
            x[4 + k] = (c[i] + c[j]) * 0.5;
        }
        x
    }

    #[test]
    fn straight_jacobians_are_six_volumes() {
        let x = straight(corners());
        for d in tet10_jacobians(&x) {
            assert!((d - 1.0).abs() < 1e-14);
        }
        // A scaled, moved copy: the determinant scales with the cube.
        let c = corners().map(|p| p * 2.0 + DVec3::new(3.0, -1.0, 0.5));
        for d in tet10_jacobians(&straight(c)) {
            assert!((d - 8.0).abs() < 1e-12);
        }
    }

    #[test]
    fn a_curved_edge_changes_the_jacobian_where_expected() {
        // Moving the (0, 1) node along +z (towards vertex 3) by h: at vertex 0 the Jacobian's
        // first column becomes 4 x01 - x1 - x0 = (1, 0, 4h), so the determinant stays 1 there
        // (the column's z part is parallel to column 3); at node 2 (L2 = 1) it is unchanged.
        // Pushed far inside, past the opposite edge (2, 3), it turns negative at its own node.
        let mut x = straight(corners());
        x[4] += DVec3::new(0.0, 0.0, 0.1);
        let j = tet10_jacobians(&x);
        assert!((j[0] - 1.0).abs() < 1e-14 && (j[2] - 1.0).abs() < 1e-14);
        let mut y = straight(corners());
        y[4] += DVec3::new(0.0, 2.0, 2.0);
        assert!((tet10_jacobians(&y)[4] + 7.0).abs() < 1e-12);
    }

    #[test]
    fn arc_midpoints_follow_the_polyline() {
        let c = Curve::new(vec![DVec3::ZERO, DVec3::X, DVec3::new(1.0, 1.0, 0.0)], Some(0), Some(1), vec![]);
        let m = arc_midpoint(&c, DVec3::new(0.5, 0.0, 0.0), DVec3::new(1.0, 0.5, 0.0)).unwrap();
        assert!((m - DVec3::X).length() < 1e-15);
        // A closed square loop: the short way round its start.
        let sq = Curve::new(vec![DVec3::ZERO, DVec3::X, DVec3::new(1.0, 1.0, 0.0), DVec3::Y, DVec3::ZERO], None, None, vec![]);
        let m = arc_midpoint(&sq, DVec3::new(0.25, 0.0, 0.0), DVec3::new(0.0, 0.25, 0.0)).unwrap();
        assert!(m.length() < 1e-15, "{m:?}");
    }
}
