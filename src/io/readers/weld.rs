//! Merging duplicate vertices, exactly or within a tolerance, and counting the degenerate
//! triangles that merging leaves.
//!
//! Both merges are deterministic: vertices are visited in input order, the first vertex of a
//! group is its representative (it keeps its coordinates) and the new vertex ids follow the
//! order of the representatives. Hash maps are only looked up, never iterated, so no hash
//! order reaches the output.

use crate::geometry::DVec3;
use crate::model::TriangleMesh;
use std::collections::HashMap;

/// The bit pattern of a coordinate, with `-0.0` and `+0.0` made equal.
#[inline]
fn key(x: f64) -> u64 {
    (x + 0.0).to_bits()
}

/// The mesh of a reader: vertices with exactly the same coordinates merged, `patches` one
/// per triangle. Unreferenced vertices are kept (merged like the others).
///
/// # Panics
/// If a triangle refers to a vertex index `>= vertices.len()`.
pub(crate) fn merged_mesh(vertices: &[DVec3], triangles: &[[u32; 3]], patches: Vec<i32>) -> TriangleMesh {
    let (vertices, triangles) = merge_exact_parts(vertices, triangles);
    TriangleMesh { vertices, triangles, patches }
}

/// Merges vertices with exactly the same coordinates; returns the new vertices and
/// triangles (see [`merged_mesh`]).
fn merge_exact_parts(
    vertices: &[DVec3],
    triangles: &[[u32; 3]],
) -> (Vec<DVec3>, Vec<[u32; 3]>) {
    let mut ids: HashMap<[u64; 3], u32> = HashMap::with_capacity(vertices.len());
    let mut out = Vec::with_capacity(vertices.len());
    let mut map = Vec::with_capacity(vertices.len());
    for p in vertices {
        let id = *ids
            .entry([key(p.x), key(p.y), key(p.z)])
            .or_insert_with(|| {
                out.push(*p);
                (out.len() - 1) as u32
            });
        map.push(id);
    }
    let tris = triangles
        .iter()
        .map(|t| [map[t[0] as usize], map[t[1] as usize], map[t[2] as usize]])
        .collect();
    (out, tris)
}

/// The mesh with vertices of exactly equal coordinates merged (`-0.0 == 0.0`). Every reader
/// of this module already applies it.
///
/// # Panics
/// If a triangle refers to a vertex index `>= vertices.len()` (the mesh was invalid).
///
/// See also [`weld`] for merging within a tolerance.
pub fn merge_exact(mesh: &TriangleMesh) -> TriangleMesh {
    merged_mesh(&mesh.vertices, &mesh.triangles, mesh.patches.clone())
}

/// The mesh with vertices closer than `tol` (Euclidean distance `<= tol`) merged, for nearly
/// closed CAD exports whose seams do not quite meet.
///
/// Vertices are visited in input order on a hash grid of cell size `tol`: each vertex joins
/// the nearest representative within `tol` found in the 27 surrounding cells (ties: the
/// smallest id), or becomes a representative itself. The merge is therefore greedy, not
/// transitive: in a chain `a - b - c` of steps `0.6 tol`, `b` joins `a` but `c` (at `1.2 tol`
/// from `a`) stays apart. Representatives keep their own coordinates. Triangles and patches
/// are kept in order; those that become degenerate are kept too (see
/// [`degenerate_triangles`]). A `tol` that is not a positive finite number gives
/// [`merge_exact`].
///
/// # Panics
/// If a triangle refers to a vertex index `>= vertices.len()` (the mesh was invalid).
pub fn weld(mesh: &TriangleMesh, tol: f64) -> TriangleMesh {
    if !(tol > 0.0 && tol.is_finite()) {
        return merge_exact(mesh);
    }
    let inv = 1.0 / tol;
    let cell = |p: DVec3| -> [i64; 3] {
        // `as` saturates, so huge coordinates land in the outermost cells: still correct,
        // because distances are checked exactly below.
        [
            (p.x * inv).floor() as i64,
            (p.y * inv).floor() as i64,
            (p.z * inv).floor() as i64,
        ]
    };
    let mut grid: HashMap<[i64; 3], Vec<u32>> = HashMap::new();
    let mut out: Vec<DVec3> = Vec::new();
    let mut map = Vec::with_capacity(mesh.vertices.len());
    let tol2 = tol * tol;
    for &p in &mesh.vertices {
        let c = cell(p);
        let mut best: Option<(f64, u32)> = None;
        for dz in -1i64..=1 {
            for dy in -1i64..=1 {
                for dx in -1i64..=1 {
                    let k = [
                        c[0].saturating_add(dx),
                        c[1].saturating_add(dy),
                        c[2].saturating_add(dz),
                    ];
                    if let Some(list) = grid.get(&k) {
                        for &r in list {
                            let d2 = out[r as usize].distance_squared(p);
                            if d2 <= tol2 {
                                let better = match best {
                                    None => true,
                                    Some((bd, br)) => d2 < bd || (d2 == bd && r < br),
                                };
                                if better {
                                    best = Some((d2, r));
                                }
                            }
                        }
                    }
                }
            }
        }
        let id = match best {
            Some((_, r)) => r,
            None => {
                out.push(p);
                let r = (out.len() - 1) as u32;
                grid.entry(c).or_default().push(r);
                r
            }
        };
        map.push(id);
    }
    let triangles = mesh
        .triangles
        .iter()
        .map(|t| [map[t[0] as usize], map[t[1] as usize], map[t[2] as usize]])
        .collect();
    TriangleMesh {
        vertices: out,
        triangles,
        patches: mesh.patches.clone(),
    }
}

/// Indices of the triangles with a repeated vertex index (after merging), in order. The
/// readers keep such triangles; the polyhedral domain reports them.
pub fn degenerate_triangles(mesh: &TriangleMesh) -> Vec<usize> {
    mesh.triangles
        .iter()
        .enumerate()
        .filter(|(_, t)| t[0] == t[1] || t[1] == t[2] || t[0] == t[2])
        .map(|(i, _)| i)
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn mesh(v: &[[f64; 3]], t: &[[u32; 3]]) -> TriangleMesh {
        TriangleMesh {
            vertices: v.iter().map(|a| DVec3::from_array(*a)).collect(),
            triangles: t.to_vec(),
            patches: vec![0; t.len()],
        }
    }

    #[test]
    fn exact_merge_treats_signed_zeros_alike() {
        let m = mesh(
            &[[0.0, 0.0, 0.0], [-0.0, 0.0, 0.0], [1.0, 0.0, 0.0]],
            &[[0, 1, 2]],
        );
        let r = merge_exact(&m);
        assert_eq!(r.vertices.len(), 2);
        assert_eq!(r.triangles, vec![[0, 0, 1]]);
        assert_eq!(degenerate_triangles(&r), vec![0]);
    }

    #[test]
    fn weld_is_greedy_in_input_order() {
        let m = mesh(
            &[
                [0.0, 0.0, 0.0],
                [0.6, 0.0, 0.0],
                [1.2, 0.0, 0.0],
                [5.0, 0.0, 0.0],
            ],
            &[[0, 1, 3], [1, 2, 3]],
        );
        let r = weld(&m, 1.0);
        assert_eq!(r.vertices.len(), 3);
        assert_eq!(r.triangles, vec![[0, 0, 2], [0, 1, 2]]);
        // Not a positive tolerance: exact merge.
        assert_eq!(weld(&m, 0.0).vertices.len(), 4);
        assert_eq!(weld(&m, f64::NAN).vertices.len(), 4);
    }
}
