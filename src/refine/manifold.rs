//! The manifold guarantee: where the boundary is not a 2-manifold ([`manifold_defects`]), and
//! the repair that refines the facets there.

use crate::util::sort::CompactSort;
use super::{Manifold, MeshError, Mesher};
use crate::complex::Complex;

impl Mesher {
    /// With the manifold option: queues surface facets where the boundary is not a
    /// 2-manifold (the largest facet at each bad edge or vertex) and returns true when it
    /// queued any. Gives up, with a warning, after many rounds or when nothing left can be
    /// refined.
    pub(super) fn manifold_repair(&mut self) -> Result<bool, MeshError> {
        if self.options.manifold == Manifold::Off {
            return Ok(false);
        }
        const MAX_ROUNDS: usize = 200;
        let cx = self.complex.as_ref().expect("complex");
        let report = manifold_defects(cx, self.options.manifold == Manifold::WithBoundary);
        if report.edges == 0 && report.vertices == 0 {
            return Ok(false);
        }
        self.manifold_rounds += 1;
        // Rounds in a row that did not lower the number of defects: past STALL_ROUNDS the
        // repair is not converging (an open rim, features holding the surface apart).
        const STALL_ROUNDS: usize = 12;
        let defects = report.edges + report.vertices;
        if defects < self.manifold_best.0 {
            self.manifold_best = (defects, 0);
        } else {
            self.manifold_best.1 += 1;
        }
        let mut queued = false;
        if self.manifold_rounds <= MAX_ROUNDS && self.manifold_best.1 <= STALL_ROUNDS {
            for id in report.facets {
                let f = cx.facet(id);
                if !f.stuck {
                    self.fqueue.push(id, f.radius);
                    queued = true;
                }
            }
        }
        if !queued {
            // The promise cannot be kept: an error that says where and why.
            let with_boundary = self.options.manifold == Manifold::WithBoundary;
            let rounds = if self.manifold_rounds > MAX_ROUNDS || self.manifold_best.1 > STALL_ROUNDS {
                ", as rounds of repair no longer lower the number of defects"
            } else {
                ""
            };
            return Err(manifold_failure(cx, with_boundary, self.protection_near_miss.as_deref(), rounds).unwrap_or(
                MeshError::NotManifold {
                    edges: report.edges,
                    vertices: report.vertices,
                    at: [f64::NAN; 3],
                    why: format!("the facets there cannot be refined further{rounds}: give smaller sizes (facet_size)"),
                },
            ));
        }
        Ok(queued)
    }
}

/// The check of the manifold promise at the end of refinement: every subdomain's boundary
/// edge on exactly two of its facets (one allowed `with_boundary`), feature edges included,
/// and every boundary vertex's facets one fan ([`manifold_defects`]). `None` when it holds;
/// otherwise the error, naming the first bad place and why: an open input surface (an edge
/// with one facet, without `with_boundary`), features closer than the minimum edge size
/// (`near_miss`: where the protection could not keep its balls apart) when the defects are
/// on protected features, or facets that cannot be refined further. `extra` is appended to
/// the last reason.
pub fn manifold_failure(cx: &Complex, with_boundary: bool, near_miss: Option<&str>, extra: &str) -> Option<MeshError> {
    use std::collections::BTreeMap;
    let mut edges: BTreeMap<(i32, u32, u32), usize> = BTreeMap::new();
    for id in cx.facet_ids() {
        let f = cx.facet(id);
        if f.sides.0 == f.sides.1 {
            continue;
        }
        let k = f.key;
        for l in [f.sides.0, f.sides.1] {
            if l == 0 {
                continue;
            }
            for (a, b) in [(k[0], k[1]), (k[1], k[2]), (k[0], k[2])] {
                *edges.entry((l, a.min(b), a.max(b))).or_default() += 1;
            }
        }
    }
    let bad: Vec<(u32, u32, usize)> = edges
        .iter()
        .filter(|(_, &n)| !(n == 2 || (with_boundary && n == 1)))
        .map(|(&(_, a, b), &n)| (a, b, n))
        .collect();
    let report = manifold_defects(cx, with_boundary);
    if bad.is_empty() && report.vertices == 0 {
        return None;
    }
    let tri = cx.triangulation();
    let pos = |v: u32| tri.point(crate::delaunay::VertexId(v)).to_array();
    let on_feature = |a: u32, b: u32| {
        cx.feature_edge(a, b).is_some()
            || cx.vertex_dimension(a) <= crate::complex::DIM_CURVE
            || cx.vertex_dimension(b) <= crate::complex::DIM_CURVE
    };
    let open = bad.iter().find(|e| e.2 == 1);
    let feature = bad.iter().find(|e| on_feature(e.0, e.1));
    let (at, why) = if let Some(&(a, _, _)) = open {
        (pos(a), "the surface is open there (an edge with one facet): a closed 2-manifold boundary cannot be made; \
                  use the manifold option with boundary (--manifold with-boundary), or close the input surface"
            .to_string())
    } else if let Some(&(a, _, _)) = feature {
        let m = near_miss.map_or(String::new(), |m| format!(" ({m})"));
        (
            pos(a),
            format!(
                "protected sharp features nearly touch there{m}, closer than the minimum edge size, and their \
                 protecting balls hold the surface apart; give a minimum edge size below their distance \
                 (--edge-min-size, edgeMinSize), or move the nearly touching creases apart in the input"
            ),
        )
    } else {
        let at = bad.first().map(|e| pos(e.0)).or_else(|| report.facets.first().map(|&id| pos(cx.facet(id).key[0]))).unwrap_or([f64::NAN; 3]);
        (at, format!("the facets there cannot be refined further{extra}: give smaller sizes (facet_size)"))
    };
    Some(MeshError::NotManifold { edges: bad.len().max(report.edges), vertices: report.vertices, at, why })
}

/// Where the boundary of a complex is not a 2-manifold.
#[derive(Clone, Debug, Default)]
pub struct ManifoldReport {
    /// Boundary edges with other than two facets (one allowed `with_boundary`), counted per
    /// subdomain whose boundary they are on; feature edges excepted.
    pub edges: usize,
    /// Boundary vertices whose facets do not form one fan (closed, or open `with_boundary`),
    /// per subdomain.
    pub vertices: usize,
    /// The largest facet at each bad edge and vertex (ids, sorted, distinct).
    pub facets: Vec<u32>,
}

/// Checks that the boundary of every subdomain (its facets of `Del|S`) is a 2-manifold: each
/// edge on two facets (or one, with boundary), each vertex's facets one fan around it.
/// Feature edges are exempt from the edge test (more than two surfaces may meet there).
pub fn manifold_defects(cx: &Complex, with_boundary: bool) -> ManifoldReport {
    use std::collections::BTreeMap;
    let mut ids: Vec<u32> = cx.facet_ids().collect();
    ids.compact_sort();
    // Per (subdomain, edge): facets; per (subdomain, vertex): the opposite edges.
    let mut edges: BTreeMap<(i32, u32, u32), Vec<u32>> = BTreeMap::new();
    let mut links: BTreeMap<(i32, u32), Vec<(u32, u32)>> = BTreeMap::new();
    for &id in &ids {
        let f = cx.facet(id);
        let k = f.key;
        for l in [f.sides.0, f.sides.1] {
            if l == 0 || (f.sides.0 == f.sides.1) {
                continue;
            }
            for (a, b, o) in [(k[0], k[1], k[2]), (k[1], k[2], k[0]), (k[0], k[2], k[1])] {
                edges.entry((l, a, b)).or_default().push(id);
                links.entry((l, o)).or_default().push((a.min(b), a.max(b)));
            }
        }
    }
    let mut report = ManifoldReport::default();
    let largest = |fs: &[u32]| -> u32 {
        *fs.iter()
            .max_by(|&&x, &&y| cx.facet(x).radius.total_cmp(&cx.facet(y).radius).then(x.cmp(&y)))
            .expect("nonempty")
    };
    for (&(_, a, b), fs) in &edges {
        let n = fs.len();
        let ok = n == 2 || (with_boundary && n == 1) || cx.feature_edge(a, b).is_some();
        if !ok {
            report.edges += 1;
            report.facets.push(largest(fs));
        }
    }
    for (&(l, v), es) in &links {
        // The link graph: its vertices have degree 2 (closed fan) or it is one path.
        let mut deg: BTreeMap<u32, u32> = BTreeMap::new();
        for &(a, b) in es {
            *deg.entry(a).or_default() += 1;
            *deg.entry(b).or_default() += 1;
        }
        let ends = deg.values().filter(|&&d| d == 1).count();
        let bad_deg = deg.values().any(|&d| d > 2);
        // Connected components (union-find over the link's vertices).
        let verts: Vec<u32> = deg.keys().copied().collect();
        let mut parent: Vec<usize> = (0..verts.len()).collect();
        fn root(p: &mut [usize], mut x: usize) -> usize {
            while p[x] != x {
                p[x] = p[p[x]];
                x = p[x];
            }
            x
        }
        for &(a, b) in es {
            let (i, j) = (verts.binary_search(&a).unwrap(), verts.binary_search(&b).unwrap());
            let (ri, rj) = (root(&mut parent, i), root(&mut parent, j));
            if ri != rj {
                parent[ri.max(rj)] = ri.min(rj);
            }
        }
        let comps = (0..verts.len()).filter(|&i| root(&mut parent, i) == i).count();
        let fan = comps == 1 && !bad_deg && (ends == 0 || (with_boundary && ends == 2));
        // A vertex on a feature curve may see more than one fan where several surfaces meet;
        // only a curve vertex with a single closed or open fan per subdomain is required.
        let feature_vertex = cx.vertex_dimension(v) <= crate::complex::DIM_CURVE;
        if !fan && !(feature_vertex && comps == 1) {
            report.vertices += 1;
            let fs: Vec<u32> = es
                .iter()
                .filter_map(|&(a, b)| cx.facet_id([v, a, b]))
                .filter(|&id| {
                    let f = cx.facet(id);
                    f.sides.0 == l || f.sides.1 == l
                })
                .collect();
            if !fs.is_empty() {
                report.facets.push(largest(&fs));
            }
        }
    }
    report.facets.compact_sort();
    report.facets.dedup();
    report
}
