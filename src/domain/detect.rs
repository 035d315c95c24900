//! Feature detection on triangle surfaces (CGAL's `detect_features(angle)`) and the borders
//! between the faces of a CAD model.
//!
//! An edge is a feature edge when its two triangles' normals differ by more than `angle`
//! degrees (when an angle is given; the default is 60), when it has one triangle (a boundary)
//! or more than two (a non-manifold edge, e.g. where the surfaces of a polyhedral complex
//! meet), when its triangles separate more than two subdomains, or, with face borders, when
//! its two triangles carry different face ids (whatever the angle: a fillet meets its faces
//! tangentially). A vertex is a corner when other than two feature edges meet there (three or
//! more faces, the end of a border), when its two feature edges turn by more than
//! [`CORNER_TURN_DEG`], or, with an angle and on no feature edge, when the normals of its
//! triangles spread over more than `angle` (the apex of a cone). Feature edges are chained
//! into curves between corners (or closed loops). Without face ids, triangles are grouped into
//! patches connected across edges that are not feature edges; with face ids, the patches are
//! the ids, unchanged (a crease inside one face is protected but does not split it). Each
//! curve records the patches around it.

use crate::util::sort::CompactSort;
use super::features::{Curve, FeatureGraph, CORNER_TURN_DEG};
use crate::geometry::DVec3;

/// The result of [`detect`]: the graph and one patch id per triangle (without face ids 1,
/// 2, ...: triangles connected across edges that are not feature edges share a patch; with
/// face ids, the ids).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Detected {
    /// Corners and curves.
    pub graph: FeatureGraph,
    /// Patch id of each input triangle.
    pub patches: Vec<i32>,
    /// Number of feature edges found.
    pub feature_edges: usize,
}

/// The faces of a CAD model: one id per triangle.
#[derive(Clone, Copy, Debug)]
pub struct FaceIds<'a> {
    /// The face id of each triangle (the patches of the result).
    pub ids: &'a [i32],
    /// Are the curves where faces of different ids meet features?
    pub borders: bool,
}

/// Detects the sharp features of the triangles `tris` over `verts` (vertices at the same
/// position are one vertex, so that the surfaces of a polyhedral complex meet), each triangle
/// with the subdomains on its two sides. See the module documentation for the rules; `angle`
/// is in degrees.
pub fn detect(verts: &[DVec3], tris: &[[u32; 3]], sides: &[(i32, i32)], angle_deg: f64) -> Detected {
    detect_with(verts, tris, sides, Some(angle_deg), None)
}

/// As [`detect`], with the angle test optional (`None`: only boundaries, non-manifold edges,
/// subdomain junctions and face borders) and the model's faces (`faces.ids` has one id per
/// triangle).
pub fn detect_with(verts: &[DVec3], tris: &[[u32; 3]], sides: &[(i32, i32)], angle_deg: Option<f64>, faces: Option<FaceIds>) -> Detected {
    // Flat sorted arrays rather than maps of vectors: detection runs once, on inputs of up to
    // millions of triangles, and its scratch memory counts in the run's peak.
    let (pos, t) = weld_positions(verts, tris);
    let normals: Vec<DVec3> = t
        .iter()
        .map(|x| {
            let (a, b, c) = (pos[x[0] as usize], pos[x[1] as usize], pos[x[2] as usize]);
            (b - a).cross(c - a).normalize_or_zero()
        })
        .collect();
    let edges = Edges::new(&t);
    let cos_limit = angle_deg.map(|a| a.to_radians().cos());
    let (feature, sharp_group) = feature_edges(&edges, &normals, sides, cos_limit, faces);
    let adj = Adjacency::new(pos.len(), &feature);
    let is_corner = corners(&pos, &t, &normals, &adj, cos_limit);
    let patches = match faces {
        Some(f) => f.ids.to_vec(),
        None => patches_between(&edges, &sharp_group, t.len()),
    };
    let chains = Chains { pos: &pos, edges: &edges, feature: &feature, adj: &adj, is_corner: &is_corner, patches: &patches };
    let graph = chains.graph();
    Detected { graph, patches, feature_edges: feature.len() }
}

/// An exact key of a point, for merging equal positions (0.0 and -0.0 are one).
fn key(p: DVec3) -> [u64; 3] {
    let k = |x: f64| if x == 0.0 { 0 } else { x.to_bits() };
    [k(p.x), k(p.y), k(p.z)]
}

/// Equal positions welded (ids in the order of first occurrence): the positions and the
/// triangles over them.
fn weld_positions(verts: &[DVec3], tris: &[[u32; 3]]) -> (Vec<DVec3>, Vec<[u32; 3]>) {
    let pos_keys: Vec<[u64; 3]> = verts.iter().map(|&p| key(p)).collect();
    let mut order: Vec<u32> = (0..verts.len() as u32).collect();
    order.compact_sort_by(|&i, &j| pos_keys[i as usize].cmp(&pos_keys[j as usize]).then(i.cmp(&j)));
    let mut rep: Vec<u32> = vec![0; verts.len()];
    for (k, &i) in order.iter().enumerate() {
        rep[i as usize] = if k > 0 && pos_keys[order[k - 1] as usize] == pos_keys[i as usize] {
            rep[order[k - 1] as usize]
        } else {
            i
        };
    }
    drop((order, pos_keys));
    let mut pos: Vec<DVec3> = Vec::new();
    let mut weld: Vec<u32> = vec![0; verts.len()];
    for i in 0..verts.len() {
        let r = rep[i] as usize;
        weld[i] = if r == i {
            pos.push(verts[i]);
            (pos.len() - 1) as u32
        } else {
            weld[r]
        };
    }
    drop(rep);
    let t: Vec<[u32; 3]> = tris.iter().map(|x| x.map(|i| weld[i as usize])).collect();
    (pos, t)
}

/// The edges with their triangles: `(a, b, triangle)` with `a < b`, sorted; `groups[g] ..
/// groups[g + 1]` is one edge's triangles (in triangle order).
struct Edges {
    ed: Vec<(u32, u32, u32)>,
    groups: Vec<u32>,
}

impl Edges {
    fn new(t: &[[u32; 3]]) -> Edges {
        let mut ed: Vec<(u32, u32, u32)> = Vec::with_capacity(3 * t.len());
        for (k, x) in t.iter().enumerate() {
            for e in 0..3 {
                let (a, b) = (x[e], x[(e + 1) % 3]);
                if a != b {
                    ed.push((a.min(b), a.max(b), k as u32));
                }
            }
        }
        ed.compact_sort();
        let mut groups: Vec<u32> = Vec::new();
        for k in 0..ed.len() {
            if k == 0 || (ed[k].0, ed[k].1) != (ed[k - 1].0, ed[k - 1].1) {
                groups.push(k as u32);
            }
        }
        groups.push(ed.len() as u32);
        Edges { ed, groups }
    }

    /// Number of distinct edges.
    fn len(&self) -> usize {
        self.groups.len() - 1
    }

    /// The triangles of edge group `g`.
    fn tris_of(&self, g: usize) -> &[(u32, u32, u32)] {
        &self.ed[self.groups[g] as usize..self.groups[g + 1] as usize]
    }
}

/// A feature edge (sorted vertex pair) with its edge group.
type FeatureEdge = ((u32, u32), u32);

/// The feature edges (sorted, each with its edge group) and a flag per edge group.
fn feature_edges(edges: &Edges, normals: &[DVec3], sides: &[(i32, i32)], cos_limit: Option<f64>, faces: Option<FaceIds>) -> (Vec<FeatureEdge>, Vec<bool>) {
    let mut feature: Vec<FeatureEdge> = Vec::new();
    let mut sharp_group = vec![false; edges.len()];
    for (g, flag) in sharp_group.iter_mut().enumerate() {
        let ts = edges.tris_of(g);
        let sharp = match ts.len() {
            2 => {
                let (t0, t1) = (ts[0].2 as usize, ts[1].2 as usize);
                let (n0, n1) = (normals[t0], normals[t1]);
                // Both triangles are oriented outward of their own inside: the dihedral is
                // measured with the normals as given. More than two subdomains around the
                // edge make it a feature too.
                let mut subs = [sides[t0].0, sides[t0].1, sides[t1].0, sides[t1].1];
                subs.compact_sort();
                let distinct = 1 + subs.windows(2).filter(|w| w[0] != w[1]).count();
                let border = faces.is_some_and(|f| f.borders && f.ids[t0] != f.ids[t1]);
                cos_limit.is_some_and(|c| n0.dot(n1) < c) || distinct > 2 || border
            }
            _ => true,
        };
        if sharp {
            *flag = true;
            feature.push(((ts[0].0, ts[0].1), g as u32));
        }
    }
    (feature, sharp_group)
}

/// Feature neighbours per vertex (compressed rows, in the order of the feature edges).
struct Adjacency {
    start: Vec<u32>,
    nb: Vec<u32>,
}

impl Adjacency {
    fn new(n: usize, feature: &[FeatureEdge]) -> Adjacency {
        let mut start = vec![0u32; n + 1];
        for &((a, b), _) in feature {
            start[a as usize + 1] += 1;
            start[b as usize + 1] += 1;
        }
        for v in 0..n {
            start[v + 1] += start[v];
        }
        let mut nb = vec![0u32; start[n] as usize];
        let mut fill = start.clone();
        for &((a, b), _) in feature {
            nb[fill[a as usize] as usize] = b;
            fill[a as usize] += 1;
            nb[fill[b as usize] as usize] = a;
            fill[b as usize] += 1;
        }
        Adjacency { start, nb }
    }

    fn of(&self, v: u32) -> &[u32] {
        &self.nb[self.start[v as usize] as usize..self.start[v as usize + 1] as usize]
    }
}

/// The corners: other than two feature edges, a turn over [`CORNER_TURN_DEG`], or (with an
/// angle) a vertex on no feature edge whose triangles' normals spread over the angle.
fn corners(pos: &[DVec3], t: &[[u32; 3]], normals: &[DVec3], adj: &Adjacency, cos_limit: Option<f64>) -> Vec<bool> {
    let turn_limit = CORNER_TURN_DEG.to_radians();
    let mut is_corner = vec![false; pos.len()];
    for v in 0..pos.len() as u32 {
        let nb = adj.of(v);
        if nb.is_empty() {
            continue;
        }
        if nb.len() != 2 {
            is_corner[v as usize] = true;
        } else {
            let p = pos[v as usize];
            let u = (p - pos[nb[0] as usize]).normalize_or_zero();
            let w = (pos[nb[1] as usize] - p).normalize_or_zero();
            if u.dot(w).clamp(-1.0, 1.0).acos() > turn_limit {
                is_corner[v as usize] = true;
            }
        }
    }
    let Some(cos_limit) = cos_limit else { return is_corner };
    // Isolated corners (cone apices): vertices on no feature edge whose triangles' normals
    // spread over more than the angle.
    let mut tstart = vec![0u32; pos.len() + 1];
    for x in t {
        for &v in x {
            tstart[v as usize + 1] += 1;
        }
    }
    for v in 0..pos.len() {
        tstart[v + 1] += tstart[v];
    }
    let mut vtris = vec![0u32; tstart[pos.len()] as usize];
    let mut fill = tstart.clone();
    for (k, x) in t.iter().enumerate() {
        for &v in x {
            vtris[fill[v as usize] as usize] = k as u32;
            fill[v as usize] += 1;
        }
    }
    drop(fill);
    for v in 0..pos.len() {
        let vt = &vtris[tstart[v] as usize..tstart[v + 1] as usize];
        if !adj.of(v as u32).is_empty() || vt.len() < 3 {
            continue;
        }
        let spread = vt.iter().enumerate().any(|(i, &a)| vt[i + 1..].iter().any(|&b| normals[a as usize].dot(normals[b as usize]) < cos_limit));
        if spread {
            is_corner[v] = true;
        }
    }
    is_corner
}

/// Patches: triangles connected across non-feature edges, ids from 1 in the order of each
/// patch's first triangle.
fn patches_between(edges: &Edges, sharp_group: &[bool], n: usize) -> Vec<i32> {
    let mut parent: Vec<u32> = (0..n as u32).collect();
    fn root(p: &mut [u32], mut x: u32) -> u32 {
        while p[x as usize] != x {
            p[x as usize] = p[p[x as usize] as usize];
            x = p[x as usize];
        }
        x
    }
    for (g, &sharp) in sharp_group.iter().enumerate() {
        let ts = edges.tris_of(g);
        if sharp || ts.len() != 2 {
            continue;
        }
        let (a, b) = (root(&mut parent, ts[0].2), root(&mut parent, ts[1].2));
        if a != b {
            parent[a.max(b) as usize] = a.min(b);
        }
    }
    let mut patch_of_root = vec![0i32; n];
    let mut patches = vec![0; n];
    let mut npatches = 0;
    for k in 0..n as u32 {
        let r = root(&mut parent, k) as usize;
        if patch_of_root[r] == 0 {
            npatches += 1;
            patch_of_root[r] = npatches;
        }
        patches[k as usize] = patch_of_root[r];
    }
    patches
}

/// What chaining the feature edges into curves reads.
struct Chains<'a> {
    pos: &'a [DVec3],
    edges: &'a Edges,
    feature: &'a [FeatureEdge],
    adj: &'a Adjacency,
    is_corner: &'a [bool],
    patches: &'a [i32],
}

impl Chains<'_> {
    fn feature_index(&self, a: u32, b: u32) -> usize {
        self.feature.binary_search_by(|f| f.0.cmp(&(a.min(b), a.max(b)))).expect("a feature edge of the chain")
    }

    /// The patches of the triangles along a chain, sorted and distinct.
    fn curve_patches(&self, vs: &[u32]) -> Vec<i32> {
        let mut ps: Vec<i32> = vs
            .windows(2)
            .flat_map(|w| self.edges.tris_of(self.feature[self.feature_index(w[0], w[1])].1 as usize).iter().map(|x| self.patches[x.2 as usize]))
            .collect();
        ps.compact_sort();
        ps.dedup();
        ps
    }

    /// The chain from `start` through `first` up to a corner, back at `start`, or an edge
    /// already used.
    fn walk(&self, start: u32, first: u32, used: &mut [bool]) -> Vec<u32> {
        let mut chain = vec![start, first];
        used[self.feature_index(start, first)] = true;
        let mut prev = start;
        let mut cur = first;
        while !self.is_corner[cur as usize] && cur != start {
            let nb = self.adj.of(cur);
            let next = if nb[0] == prev { nb[1] } else { nb[0] };
            let e = self.feature_index(cur, next);
            if used[e] {
                break;
            }
            used[e] = true;
            chain.push(next);
            prev = cur;
            cur = next;
        }
        chain
    }

    /// The corners, the open curves from each corner, then the closed loops.
    fn graph(&self) -> FeatureGraph {
        let mut g = FeatureGraph::default();
        let mut corner_id = vec![u32::MAX; self.pos.len()];
        for (v, id) in corner_id.iter_mut().enumerate() {
            if self.is_corner[v] {
                *id = g.corners.len() as u32;
                g.corners.push(self.pos[v]);
            }
        }
        let mut used = vec![false; self.feature.len()];
        for v in 0..self.pos.len() as u32 {
            if !self.is_corner[v as usize] {
                continue;
            }
            let mut nb = self.adj.of(v).to_vec();
            nb.compact_sort();
            for w in nb {
                if used[self.feature_index(v, w)] {
                    continue;
                }
                let chain = self.walk(v, w, &mut used);
                let end = *chain.last().unwrap();
                let pts: Vec<DVec3> = chain.iter().map(|&x| self.pos[x as usize]).collect();
                let ps = self.curve_patches(&chain);
                let end_corner = (corner_id[end as usize] != u32::MAX).then(|| corner_id[end as usize]);
                g.curves.push(Curve::new(pts, Some(corner_id[v as usize]), end_corner, ps));
            }
        }
        for k in 0..self.feature.len() {
            if used[k] {
                continue;
            }
            let (a, b) = self.feature[k].0;
            let chain = self.walk(a, b, &mut used);
            let pts: Vec<DVec3> = chain.iter().map(|&x| self.pos[x as usize]).collect();
            let ps = self.curve_patches(&chain);
            g.curves.push(Curve::new(pts, None, None, ps));
        }
        g
    }
}
