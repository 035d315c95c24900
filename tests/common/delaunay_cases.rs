//! Triangulation test cases, shared by the native suite (tests/delaunay.rs) and the wasm32
//! suite (tests/wasm.rs). Each case panics on failure.
#![allow(dead_code)]

use super::pointsets::*;
use delmesh::delaunay::{Insertion, Triangulation, VertexState, INFINITE};
use delmesh::geometry::predicates::{hull_conflict, orient3d, power_conflict, Sign};
use delmesh::geometry::DVec3;
use delmesh::rng::Rng;
use delmesh::VertexId;

/// Finite cells as sorted vertex-id tuples, sorted: a canonical form for comparisons.
pub fn cell_set(t: &Triangulation) -> Vec<[u32; 4]> {
    let mut v: Vec<[u32; 4]> = t
        .cells()
        .map(|c| {
            let mut x = t.cell_raw(c.0);
            x.sort_unstable();
            x
        })
        .collect();
    v.sort_unstable();
    v
}

/// Same as `cell_set` with vertex ids mapped through `map`.
pub fn cell_set_mapped(t: &Triangulation, map: &[u32]) -> Vec<[u32; 4]> {
    let mut v: Vec<[u32; 4]> = t
        .cells()
        .map(|c| {
            let mut x = t.cell_raw(c.0).map(|i| if i == INFINITE { INFINITE } else { map[i as usize] });
            x.sort_unstable();
            x
        })
        .collect();
    v.sort_unstable();
    v
}

/// Brute force, independent of the triangulation's own checks: every live vertex is outside
/// (not in conflict with) the circumsphere / orthosphere of every finite cell and not beyond
/// any hull facet; every hidden point is redundant (in conflict with no cell that contains
/// it); every point is accounted for.
pub fn brute_force_check(t: &Triangulation) {
    t.sanity_check().unwrap();
    let verts: Vec<u32> = t.vertices().map(|v| v.0).collect();
    let pts = t.points();
    let w = t.weights();
    for c in t.cells() {
        let cv = t.cell_raw(c.0);
        if let Some(k) = cv.iter().position(|&x| x == INFINITE) {
            let mut pos = [DVec3::ZERO; 4];
            let mut ww = [0.0; 4];
            let mut rr = [u32::MAX; 4];
            for j in 0..4 {
                if j != k {
                    pos[j] = pts[cv[j] as usize];
                    ww[j] = w[cv[j] as usize];
                    rr[j] = cv[j];
                }
            }
            for &v in &verts {
                if cv.contains(&v) {
                    continue;
                }
                assert!(
                    !hull_conflict(&pos, &ww, &rr, k, pts[v as usize], w[v as usize], v),
                    "vertex {v} is beyond hull facet of {cv:?}"
                );
            }
            continue;
        }
        let p = cv.map(|i| pts[i as usize]);
        let wc = cv.map(|i| w[i as usize]);
        assert_eq!(orient3d(p[0], p[1], p[2], p[3]), Sign::Positive);
        for &v in &verts {
            if cv.contains(&v) {
                continue;
            }
            let q = [p[0], p[1], p[2], p[3], pts[v as usize]];
            let ws = [wc[0], wc[1], wc[2], wc[3], w[v as usize]];
            let rs = [cv[0], cv[1], cv[2], cv[3], v];
            assert!(!power_conflict(&q, &ws, &rs), "vertex {v} is inside the sphere of {cv:?}");
        }
    }
    // Hidden points: redundant in the cell(s) containing them.
    for h in t.hidden_points() {
        let q = t.point(h);
        let mut found = false;
        for (_, cv) in t.finite_cells() {
            let p = cv.map(|i| pts[i as usize]);
            let inside = (0..4).all(|i| {
                let mut s = p;
                s[i] = q;
                orient3d(s[0], s[1], s[2], s[3]) != Sign::Negative
            });
            if inside {
                found = true;
                let ws = [w[cv[0] as usize], w[cv[1] as usize], w[cv[2] as usize], w[cv[3] as usize], t.weight(h)];
                let rs = [cv[0], cv[1], cv[2], cv[3], h.0];
                assert!(
                    !power_conflict(&[p[0], p[1], p[2], p[3], q], &ws, &rs),
                    "hidden point {} is not redundant in {cv:?}",
                    h.0
                );
            }
        }
        assert!(found, "hidden point {} is outside the hull", h.0);
    }
    let n = t.num_points();
    let states = (0..n as u32).map(|i| t.vertex_state(VertexId(i)));
    let (mut nv, mut nh, mut nd, mut nr) = (0, 0, 0, 0);
    for s in states {
        match s {
            VertexState::Vertex => nv += 1,
            VertexState::Hidden => nh += 1,
            VertexState::Duplicate => nd += 1,
            VertexState::Removed => nr += 1,
            VertexState::Pending => panic!("pending point in a 3D triangulation"),
        }
    }
    assert_eq!(nv, t.num_vertices());
    assert_eq!(nh, t.num_hidden());
    assert_eq!(nv + nh + nd + nr, n);
}

/// Incremental construction, one point at a time in a random order (ids = input indices),
/// gives exactly the bulk triangulation: the perturbed Delaunay (regular) triangulation is
/// unique, whatever the order, even for degenerate inputs.
pub fn check_incremental_matches_bulk(points: &[DVec3], weights: Option<&[f64]>, seed: u64) {
    let bulk = match weights {
        Some(w) => Triangulation::from_weighted_points(points, w).unwrap(),
        None => Triangulation::from_points(points).unwrap(),
    };
    bulk.sanity_check().unwrap();
    let mut order: Vec<u32> = (0..points.len() as u32).collect();
    Rng::new(seed).shuffle(&mut order);
    let inc = Triangulation::build_in_order(points, weights, &order).unwrap();
    inc.sanity_check().unwrap();
    assert_eq!(cell_set(&inc), cell_set(&bulk));
    let sorted = |mut v: Vec<VertexId>| {
        v.sort();
        v
    };
    assert_eq!(sorted(inc.hidden_points()), sorted(bulk.hidden_points()));
    // Another BRIO seed: same triangulation.
    let other = Triangulation::bulk(points, weights, seed ^ 0xABCDEF).unwrap();
    assert_eq!(cell_set(&other), cell_set(&bulk), "bulk with another BRIO seed differs");
}

pub fn case_random_cube(n: usize) {
    let pts = uniform_cube(n, 1);
    let t = Triangulation::from_points(&pts).unwrap();
    assert_eq!(t.num_vertices(), n);
    brute_force_check(&t);
    check_incremental_matches_bulk(&pts, None, 2);
}

pub fn case_sphere(n: usize) {
    let pts = on_sphere(n, 3);
    let t = Triangulation::from_points(&pts).unwrap();
    assert_eq!(t.num_vertices(), n);
    brute_force_check(&t);
}

pub fn case_grid(k: usize, brute: bool) {
    let pts = grid(k);
    let t = Triangulation::from_points(&pts).unwrap();
    assert_eq!(t.num_vertices(), k * k * k);
    // A k^3 grid has (k-1)^3 unit cubes; each is split into tetrahedra of total volume 1.
    let vol: f64 = t
        .finite_cells()
        .map(|(_, c)| {
            let p = c.map(|i| pts[i as usize]);
            (p[1] - p[0]).dot((p[2] - p[0]).cross(p[3] - p[0])) / 6.0
        })
        .sum();
    let expect = ((k - 1) as f64).powi(3);
    assert!((vol - expect).abs() < 1e-9 * expect, "volume {vol} != {expect}");
    if brute {
        brute_force_check(&t);
        check_incremental_matches_bulk(&pts, None, 7);
    } else {
        t.sanity_check().unwrap();
    }
}

pub fn case_cospherical() {
    let pts = integer_sphere();
    assert!(pts.len() > 100, "{}", pts.len());
    let t = Triangulation::from_points(&pts).unwrap();
    assert_eq!(t.num_vertices(), pts.len());
    brute_force_check(&t);
    check_incremental_matches_bulk(&pts, None, 9);
}

pub fn case_planes(n: usize) {
    let mut pts = on_planes(n, 4);
    // Exact duplicates arise from the 1/64 grid: they must be reported, not inserted.
    let t = Triangulation::from_points(&pts).unwrap();
    brute_force_check(&t);
    let mut uniq = pts.clone();
    uniq.sort_by(|a, b| a.to_array().partial_cmp(&b.to_array()).unwrap());
    uniq.dedup();
    assert_eq!(t.num_vertices(), uniq.len());
    assert_eq!(t.num_duplicates(), pts.len() - uniq.len());
    pts.truncate(0);
}

pub fn case_duplicates(n: usize) {
    let base = uniform_cube(n, 5);
    let mut pts = base.clone();
    pts.extend_from_slice(&base);
    pts.extend_from_slice(&base[..n / 2]);
    let t = Triangulation::from_points(&pts).unwrap();
    assert_eq!(t.num_vertices(), n);
    assert_eq!(t.num_duplicates(), n + n / 2);
    for (d, v) in t.duplicates() {
        assert_eq!(t.point(d), t.point(v));
        assert_ne!(d, v);
    }
    brute_force_check(&t);
    // Which copy of a duplicated point becomes the vertex depends on the insertion order:
    // compare the triangulations with every id mapped to the first point at its position.
    let mut first_at = std::collections::HashMap::new();
    let canon: Vec<u32> = pts
        .iter()
        .enumerate()
        .map(|(i, p)| *first_at.entry(p.to_array().map(f64::to_bits)).or_insert(i as u32))
        .collect();
    let mut order: Vec<u32> = (0..pts.len() as u32).collect();
    Rng::new(5).shuffle(&mut order);
    let inc = Triangulation::build_in_order(&pts, None, &order).unwrap();
    inc.sanity_check().unwrap();
    assert_eq!(inc.num_duplicates(), n + n / 2);
    assert_eq!(cell_set_mapped(&inc, &canon), cell_set_mapped(&t, &canon));
    // One by one through the public insert, too.
    let mut t2 = Triangulation::new();
    let mut dups = 0;
    for &p in &pts {
        if let Insertion::Duplicate { .. } = t2.insert(p, None).unwrap() {
            dups += 1;
        }
    }
    assert_eq!(dups, n + n / 2);
    t2.sanity_check().unwrap();
}

/// Random weights up to (0.1 / n^(1/3))^2 * scale so that some points are hidden.
pub fn random_weights(n: usize, scale: f64, seed: u64) -> Vec<f64> {
    let mut r = Rng::new(seed);
    let wmax = (0.1 / (n as f64).cbrt()).powi(2) * scale;
    (0..n).map(|_| r.next_f64() * wmax).collect()
}

pub fn case_weighted(n: usize) {
    let pts = uniform_cube(n, 6);
    let w = random_weights(n, 30.0, 7);
    let t = Triangulation::from_weighted_points(&pts, &w).unwrap();
    assert!(t.num_hidden() > 0, "expected some hidden points");
    brute_force_check(&t);
    check_incremental_matches_bulk(&pts, Some(&w), 8);
    // Weighted grid: degenerate positions with weights.
    let g = grid(5);
    let mut r = Rng::new(8);
    let wg: Vec<f64> = (0..g.len()).map(|_| if r.next_f64() < 0.5 { 0.0 } else { 0.25 }).collect();
    let tg = Triangulation::from_weighted_points(&g, &wg).unwrap();
    brute_force_check(&tg);
}

/// Removes half the vertices in random order; the result equals the triangulation built from
/// the remaining points directly.
pub fn case_remove_half(points: &[DVec3], weights: Option<&[f64]>, check_every: usize) {
    let mut t = match weights {
        Some(w) => Triangulation::from_weighted_points(points, w).unwrap(),
        None => Triangulation::from_points(points).unwrap(),
    };
    let mut order: Vec<u32> = t.vertices().map(|v| v.0).collect();
    Rng::new(11).shuffle(&mut order);
    order.truncate(order.len() / 2);
    for (k, &v) in order.iter().enumerate() {
        if !t.is_vertex(VertexId(v)) {
            continue;
        }
        t.remove(VertexId(v)).unwrap();
        assert_eq!(t.vertex_state(VertexId(v)), VertexState::Removed);
        if check_every > 0 && k % check_every == 0 {
            t.sanity_check().unwrap_or_else(|e| panic!("after removing {v}: {e}"));
        }
    }
    brute_force_check(&t);
    // Fresh build of the kept points, in id order (same relative ranks).
    let removed: std::collections::HashSet<u32> = order.iter().copied().collect();
    let kept: Vec<u32> = (0..points.len() as u32).filter(|i| !removed.contains(i)).collect();
    let kp: Vec<DVec3> = kept.iter().map(|&i| points[i as usize]).collect();
    let fresh = match weights {
        Some(w) => {
            let kw: Vec<f64> = kept.iter().map(|&i| w[i as usize]).collect();
            Triangulation::from_weighted_points(&kp, &kw).unwrap()
        }
        None => Triangulation::from_points(&kp).unwrap(),
    };
    assert_eq!(cell_set_mapped(&fresh, &kept), cell_set(&t));
}

/// Moves random vertices by small and large amounts; the result equals a fresh build of the
/// moved point set.
pub fn case_move(n: usize, moves: usize) {
    let mut pts = uniform_cube(n, 12);
    let mut t = Triangulation::from_points(&pts).unwrap();
    let mut r = Rng::new(13);
    let mut in_place = 0;
    for k in 0..moves {
        let v = r.below(n) as u32;
        let scale = if k % 2 == 0 { 1e-3 } else { 0.3 };
        let d = DVec3::new(r.range_f64(-1., 1.), r.range_f64(-1., 1.), r.range_f64(-1., 1.)) * scale;
        let q = (pts[v as usize] + d).clamp(DVec3::splat(-0.2), DVec3::splat(1.2));
        let before = t.num_finite_cells();
        let st = t.move_vertex(VertexId(v), q).unwrap();
        assert_eq!(st, VertexState::Vertex);
        if t.num_finite_cells() == before {
            in_place += 1;
        }
        pts[v as usize] = q;
        if k % 50 == 0 {
            t.sanity_check().unwrap_or_else(|e| panic!("after move {k}: {e}"));
        }
    }
    assert!(in_place > 0);
    brute_force_check(&t);
    let fresh = Triangulation::from_points(&pts).unwrap();
    assert_eq!(cell_set(&fresh), cell_set(&t));
    // Moving onto another vertex is refused and changes nothing.
    let before = cell_set(&t);
    let err = t.move_vertex(VertexId(0), pts[1]).unwrap_err();
    assert!(matches!(err, delmesh::TriangulationError::MoveOntoVertex { vertex: 0, other: 1 }), "{err:?}");
    assert_eq!(cell_set(&t), before);
    assert_eq!(t.point(VertexId(0)), pts[0]);
}

pub fn case_weighted_move_and_remove(n: usize) {
    let pts = uniform_cube(n, 14);
    let w = random_weights(n, 30.0, 15);
    case_remove_half(&pts, Some(&w), 0);
    // Moves of weighted vertices, compared to a fresh build.
    let mut t = Triangulation::from_weighted_points(&pts, &w).unwrap();
    let mut cur = pts.clone();
    let mut r = Rng::new(16);
    for _ in 0..n / 4 {
        let v = r.below(n) as u32;
        if !t.is_vertex(VertexId(v)) {
            continue;
        }
        let q = DVec3::new(r.next_f64(), r.next_f64(), r.next_f64());
        t.move_vertex(VertexId(v), q).unwrap();
        cur[v as usize] = q;
    }
    brute_force_check(&t);
    let fresh = Triangulation::from_weighted_points(&cur, &w).unwrap();
    assert_eq!(cell_set(&fresh), cell_set(&t));
}

pub fn case_conflict_zone_and_dual(n: usize) {
    let pts = uniform_cube(n, 17);
    let mut t = Triangulation::from_points(&pts).unwrap();
    let mut r = Rng::new(18);
    for _ in 0..50 {
        let q = DVec3::new(r.range_f64(-0.5, 1.5), r.range_f64(-0.5, 1.5), r.range_f64(-0.5, 1.5));
        let z = t.conflict_zone(q, 0.0, None).unwrap().unwrap();
        // Brute force: the zone is exactly the set of cells in conflict.
        let rank = t.num_points() as u32;
        let pts: Vec<DVec3> = t.points().to_vec();
        let mut expect: Vec<u32> = t
            .cells()
            .filter(|&c| {
                let cv = t.cell_raw(c.0);
                if let Some(k) = cv.iter().position(|&x| x == INFINITE) {
                    let mut pos = [DVec3::ZERO; 4];
                    let mut rr = [u32::MAX; 4];
                    for j in 0..4 {
                        if j != k {
                            pos[j] = pts[cv[j] as usize];
                            rr[j] = cv[j];
                        }
                    }
                    hull_conflict(&pos, &[0.0; 4], &rr, k, q, 0.0, rank)
                } else {
                    let p = cv.map(|i| pts[i as usize]);
                    power_conflict(&[p[0], p[1], p[2], p[3], q], &[0.0; 5], &[cv[0], cv[1], cv[2], cv[3], rank])
                }
            })
            .map(|c| c.0)
            .collect();
        expect.sort_unstable();
        let mut got: Vec<u32> = z.cells.iter().map(|c| c.0).collect();
        got.sort_unstable();
        assert_eq!(got, expect);
        // Boundary facets: from a zone cell to a cell outside the zone, each once.
        let zone: std::collections::HashSet<u32> = got.iter().copied().collect();
        let mut faces = std::collections::HashSet::new();
        for &(c, i) in &z.boundary {
            assert!(zone.contains(&c.0));
            let (n, _) = t.neighbor(c, i as usize);
            assert!(!zone.contains(&n.0));
            assert!(faces.insert((c.0, i)));
        }
        let expected_faces = got
            .iter()
            .flat_map(|&c| (0..4).map(move |i| (c, i)))
            .filter(|&(c, i)| !zone.contains(&t.neighbor(delmesh::CellId(c), i).0 .0))
            .count();
        assert_eq!(z.boundary.len(), expected_faces);
        // Inserting destroys exactly those cells and creates one cell per boundary facet.
        let before = t.num_cells();
        t.insert(q, None).unwrap();
        assert_eq!(t.last_new_cells().len(), z.boundary.len());
        assert_eq!(t.num_cells(), before + z.boundary.len() - z.cells.len());
    }
    // Duals: segment ends are the circumcenters, equidistant from the facet's vertices.
    for c in t.cells().take(200) {
        for i in 0..4 {
            let cv = t.cell_raw(c.0);
            let f: Vec<u32> = (0..4).filter(|&j| j != i).map(|j| cv[j]).collect();
            if f.contains(&INFINITE) {
                continue;
            }
            let fp: Vec<DVec3> = f.iter().map(|&v| t.point(VertexId(v))).collect();
            match t.dual(c, i) {
                delmesh::delaunay::Dual::Segment(a, b) => {
                    for e in [a, b] {
                        let d0 = (e - fp[0]).length();
                        assert!(((e - fp[1]).length() - d0).abs() < 1e-6 * (1.0 + d0));
                        assert!(((e - fp[2]).length() - d0).abs() < 1e-6 * (1.0 + d0));
                    }
                }
                delmesh::delaunay::Dual::Ray(o, d) => {
                    // Direction is normal to the facet.
                    assert!(d.dot(fp[1] - fp[0]).abs() < 1e-9 && d.dot(fp[2] - fp[0]).abs() < 1e-9);
                    assert!((d.length() - 1.0).abs() < 1e-9);
                    let _ = o;
                }
                delmesh::delaunay::Dual::None => panic!("no dual for a well-shaped cell"),
            }
        }
    }
}

pub fn case_lower_dimensional_and_invalid() {
    // All points coplanar: the triangulation stays pending, then becomes 3D with one more.
    let mut t = Triangulation::new();
    for i in 0..20 {
        let r = t.insert(DVec3::new(i as f64 % 5.0, (i / 5) as f64, 0.0), None).unwrap();
        assert!(matches!(r, Insertion::Pending(_)), "{r:?}");
    }
    assert!(!t.is_3d());
    let r = t.insert(DVec3::new(1.5, 1.5, 1.0), None).unwrap();
    assert!(matches!(r, Insertion::Inserted(_)), "{r:?}");
    assert_eq!(t.num_vertices(), 21);
    brute_force_check(&t);
    // Invalid coordinates are errors, not panics.
    let e = t.insert(DVec3::new(f64::NAN, 0.0, 0.0), None).unwrap_err();
    assert!(matches!(e, delmesh::TriangulationError::InvalidPoint { .. }));
    let e = t.insert(DVec3::new(1e31, 0.0, 0.0), None).unwrap_err();
    assert!(matches!(e, delmesh::TriangulationError::InvalidPoint { .. }));
    let e = t.insert_weighted(DVec3::ZERO, -1.0, None).unwrap_err();
    assert!(matches!(e, delmesh::TriangulationError::InvalidWeight { .. }));
    assert!(Triangulation::from_points(&[DVec3::ZERO, DVec3::INFINITY]).is_err());
    // Removing a non-vertex is an error.
    assert!(t.remove(VertexId(9999)).is_err());
}
