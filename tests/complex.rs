//! The triangulation's change journal and the mesh complex kept up to date from it.
//!
//! * The journal of every operation (insertion, weighted insertion, removal, move, both in
//!   place and by removal and reinsertion) accounts exactly for the change of the cell set:
//!   cells before, minus those it says were destroyed, plus those it says were created, are
//!   the cells after (compared as sets of vertex tuples, since ids are recycled).
//! * A complex updated from the journal after each of a few hundred random operations passes
//!   its sanity check, which recomputes `Del|Ω` and `Del|S` from scratch with the oracle.

#![cfg(not(target_arch = "wasm32"))]

use delmesh::complex::Complex;
use delmesh::delaunay::{Triangulation, VertexId};
use delmesh::domain::implicit::builtin;
use delmesh::geometry::DVec3;
use delmesh::domain::Domain;
use delmesh::rng::Rng;
use std::collections::BTreeMap;

/// Live cells as a multiset of rotation-normalised vertex tuples (a cell is the same cell
/// whichever vertex its tuple starts with, as long as the orientation is kept).
fn cell_set(t: &Triangulation) -> BTreeMap<[u32; 4], i32> {
    let mut m = BTreeMap::new();
    for c in t.cells() {
        *m.entry(canonical(t.cell_raw(c.0))).or_insert(0) += 1;
    }
    m
}

/// The even permutation of `v` with the smallest first entries (same orientation).
fn canonical(v: [u32; 4]) -> [u32; 4] {
    const EVEN: [[usize; 4]; 12] = [
        [0, 1, 2, 3], [0, 2, 3, 1], [0, 3, 1, 2], [1, 0, 3, 2], [1, 2, 0, 3], [1, 3, 2, 0],
        [2, 0, 1, 3], [2, 1, 3, 0], [2, 3, 0, 1], [3, 0, 2, 1], [3, 1, 0, 2], [3, 2, 1, 0],
    ];
    EVEN.iter().map(|p| [v[p[0]], v[p[1]], v[p[2]], v[p[3]]]).min().unwrap()
}

fn random_point(rng: &mut Rng, r: f64) -> DVec3 {
    DVec3::new(rng.range_f64(-r, r), rng.range_f64(-r, r), rng.range_f64(-r, r))
}

/// One random operation on the triangulation: insertion (plain or weighted), removal, a
/// small move (usually in place) or a large one (removal and reinsertion).
fn random_op(t: &mut Triangulation, rng: &mut Rng, weighted: bool) -> String {
    let verts: Vec<VertexId> = t.vertices().collect();
    let pick = verts[(rng.next_u64() % verts.len() as u64) as usize];
    if weighted && rng.next_u64() % 4 == 0 {
        let w = t.weight(pick) * rng.range_f64(0.0, 2.0) + rng.range_f64(0.0, 0.004);
        let _ = t.set_weight(pick, w);
        return format!("weight of {} to {w}", pick.0);
    }
    match rng.next_u64() % 5 {
        0 | 1 => {
            let p = random_point(rng, 1.2);
            let w = if weighted { rng.range_f64(0.0, 0.01) } else { 0.0 };
            t.insert_weighted(p, w, None).unwrap();
            format!("insert {p:?} w {w}")
        }
        2 => {
            if t.num_vertices() > 12 {
                t.remove(pick).unwrap();
            }
            format!("remove {}", pick.0)
        }
        3 => {
            let p = t.point(pick) + random_point(rng, 0.002);
            let _ = t.move_vertex(pick, p);
            format!("small move {} to {p:?}", pick.0)
        }
        _ => {
            let p = random_point(rng, 1.2);
            let _ = t.move_vertex(pick, p);
            format!("large move {} to {p:?}", pick.0)
        }
    }
}

#[test]
fn the_journal_accounts_for_every_change_of_the_cell_set() {
    let mut ops = 0;
    for (seed, weighted) in [(1u64, false), (2, false), (3, true), (4, true)] {
        let mut rng = Rng::new(seed);
        let pts: Vec<DVec3> = (0..60).map(|_| random_point(&mut rng, 1.0)).collect();
        let mut t = Triangulation::bulk(&pts, None, seed).unwrap();
        t.ensure_incident_cells();
        t.set_journal(true);
        for step in 0..300 {
            let before: BTreeMap<u32, [u32; 4]> = t.cells().map(|c| (c.0, t.cell_raw(c.0))).collect();
            let moved_before: Vec<DVec3> = t.points().to_vec();
            let what = random_op(&mut t, &mut rng, weighted);
            let j = t.take_journal();
            if j.rebuilt {
                t.recycle_journal(j);
                continue;
            }
            ops += 1;
            let ctx = || format!("seed {seed} step {step} ({what})");
            let created: std::collections::BTreeSet<u32> = j.created.iter().copied().collect();
            let destroyed: std::collections::BTreeSet<(u32, [u32; 4])> = j.destroyed.iter().copied().collect();
            // Created ids are cells (or were destroyed again: then listed as destroyed).
            for &c in &created {
                if !t.is_cell(delmesh::CellId(c)) {
                    assert!(j.destroyed.iter().any(|&(d, _)| d == c), "{}: created cell {c} is gone but not listed destroyed", ctx());
                }
            }
            // A cell not listed as created is the same cell as before, same id and vertices,
            // and none of its vertices moved.
            for c in t.cells() {
                let v = t.cell_raw(c.0);
                if created.contains(&c.0) {
                    continue;
                }
                assert_eq!(before.get(&c.0), Some(&v), "{}: cell {} {v:?} changed but is not listed created", ctx(), c.0);
                for &x in &v {
                    if x != u32::MAX && (x as usize) < moved_before.len() {
                        assert_eq!(t.point(VertexId(x)), moved_before[x as usize], "{}: vertex {x} of unlisted cell {} moved", ctx(), c.0);
                    }
                }
            }
            // A cell of before that is not still there (same id, same vertices, not created
            // again) is listed as destroyed with its vertices.
            for (&c, &v) in &before {
                let still = t.is_cell(delmesh::CellId(c)) && t.cell_raw(c) == v && !created.contains(&c);
                if !still {
                    assert!(destroyed.contains(&(c, v)), "{}: cell {c} {v:?} disappeared but is not listed destroyed", ctx());
                }
            }
            // And the cell counts agree with the multiset of tuples (transient cells, created
            // and destroyed by the same operation, cancel out).
            let after = cell_set(&t);
            let b = {
                let mut m = BTreeMap::new();
                for v in before.values() {
                    *m.entry(canonical(*v)).or_insert(0) += 1;
                }
                m
            };
            let appeared: i32 = after.iter().map(|(k, &n)| (n - b.get(k).copied().unwrap_or(0)).max(0)).sum();
            assert!(appeared as usize <= created.len(), "{}: {appeared} new cells, {} listed created", ctx(), created.len());
            t.recycle_journal(j);
            t.sanity_check().unwrap();
        }
    }
    assert!(ops > 1000, "only {ops} operations checked");
}

#[test]
fn a_complex_updated_from_the_journal_equals_one_recomputed_from_scratch() {
    let domain = builtin("sphere", None).unwrap();
    for (seed, weighted) in [(7u64, false), (8, true)] {
        let mut rng = Rng::new(seed);
        // Points near the unit sphere and inside it, so that both restrictions are busy.
        let pts: Vec<DVec3> = (0..300)
            .map(|k| {
                let d = random_point(&mut rng, 1.0).normalize_or_zero();
                let r = if k % 2 == 0 { 1.0 + rng.range_f64(-0.05, 0.05) } else { rng.range_f64(0.0, 0.9) };
                d * r
            })
            .collect();
        let t = Triangulation::bulk(&pts, None, seed).unwrap();
        let mut cx = Complex::new(t, 2, false);
        cx.rescan(domain.as_ref()).unwrap();
        cx.enable_label_hints();
        cx.sanity_check(domain.as_ref(), false).unwrap();
        assert!(cx.num_surface_facets() > 100, "the scan found {} surface facets", cx.num_surface_facets());
        assert!(cx.num_domain_cells() > 100);
        let mut changed = 0;
        for step in 0..150 {
            let what = random_op(cx.triangulation_mut(), &mut rng, weighted);
            changed += cx.triangulation().journal().destroyed.len();
            cx.update(domain.as_ref()).unwrap();
            if let Err(e) = cx.sanity_check(domain.as_ref(), false) {
                panic!("seed {seed} step {step} after {what}: {e}");
            }
        }
        assert!(changed > 1000, "only {changed} cells changed");
    }
}

#[test]
fn changes_list_what_left_and_entered_the_complex() {
    let domain = builtin("sphere", None).unwrap();
    let mut rng = Rng::new(11);
    let pts: Vec<DVec3> = (0..200).map(|_| random_point(&mut rng, 1.3)).collect();
    let t = Triangulation::bulk(&pts, None, 11).unwrap();
    let mut cx = Complex::new(t, 2, false);
    cx.rescan(domain.as_ref()).unwrap();
    let facets_before: std::collections::BTreeSet<[u32; 3]> = cx.facet_ids().map(|id| cx.facet(id).key).collect();
    // A vertex on the sphere: every facet around it changes.
    cx.triangulation_mut().insert(DVec3::new(0.0, 0.0, 1.0), None).unwrap();
    cx.update(domain.as_ref()).unwrap();
    let ch = cx.changes().clone();
    assert!(!ch.removed_cells.is_empty() && !ch.new_cells.is_empty());
    assert_eq!(ch.new_cells.len(), ch.new_cell_centers.len());
    let facets_after: std::collections::BTreeSet<[u32; 3]> = cx.facet_ids().map(|id| cx.facet(id).key).collect();
    let added: Vec<[u32; 3]> = ch.new_facets.iter().map(|&id| cx.facet(id).key).collect();
    // Every facet now in Del|S either was there before or is listed as new.
    for k in &facets_after {
        assert!(facets_before.contains(k) || added.contains(k), "facet {k:?} appeared without being listed");
    }
    // As many facets left as the difference says (re-evaluated cavity-boundary facets are
    // listed as removed and added again).
    let gone = facets_before.difference(&facets_after).count();
    let kept_listed = added.iter().filter(|k| facets_before.contains(*k)).count();
    assert_eq!(ch.removed_facets.len(), gone + kept_listed);
    cx.sanity_check(domain.as_ref(), false).unwrap();
}

/// A unit ball whose oracle gives patch 5 to its surface points but misses the crossings of
/// every other segment (so that some boundary faces have no facet record).
struct PatchyBall;

impl delmesh::domain::Domain for PatchyBall {
    fn bbox(&self) -> delmesh::domain::Aabb {
        delmesh::domain::Aabb::new(DVec3::splat(-2.0), DVec3::splat(2.0))
    }
    fn label(&self, p: DVec3) -> Result<i32, delmesh::domain::DomainError> {
        Ok((p.length() < 1.0) as i32)
    }
    fn intersect_segment(&self, q: &delmesh::domain::SegmentQuery) -> Result<Option<delmesh::domain::SurfacePoint>, delmesh::domain::DomainError> {
        if q.la == q.lb || (q.a.x + q.b.x) > 0.0 {
            return Ok(None);
        }
        // Bisection on the sphere.
        let (mut a, mut b) = (q.a, q.b);
        for _ in 0..60 {
            let m = (a + b) * 0.5;
            if ((m.length() < 1.0) as i32) == q.la {
                a = m;
            } else {
                b = m;
            }
        }
        Ok(Some(delmesh::domain::SurfacePoint { point: (a + b) * 0.5, sides: (q.la, q.lb), patch: 5 }))
    }
    fn max_patch_id(&self) -> i32 {
        5
    }
}

#[test]
fn side_pair_patch_ids_never_collide_with_domain_patches() {
    let mut rng = Rng::new(3);
    let pts: Vec<DVec3> = (0..400).map(|_| random_point(&mut rng, 1.5)).collect();
    let t = Triangulation::bulk(&pts, None, 3).unwrap();
    let mut cx = Complex::new(t, 2, false);
    cx.set_patch_base(PatchyBall.max_patch_id());
    cx.rescan(&PatchyBall).unwrap();
    let mesh = delmesh::mesh::Mesh::from_complex(&cx);
    let mut with_record = 0;
    let mut without = 0;
    for (k, &l) in mesh.triangle_labels.iter().enumerate() {
        let t = &mesh.triangles[3 * k..3 * k + 3];
        let c = (mesh.vertex(t[0]) + mesh.vertex(t[1]) + mesh.vertex(t[2])) / 3.0;
        if l == 5 {
            with_record += 1;
            assert!(c.x <= 0.5, "triangle {k} at {c:?} got the domain patch but its dual was never answered");
        } else {
            without += 1;
            assert!(l > 5, "triangle {k} without a facet record got patch {l}, inside the domain's id range 1..=5");
        }
    }
    assert!(with_record > 10 && without > 10, "{with_record} triangles with a domain patch, {without} without");
}

/// The sphere, whose oracle fails from its `n`-th label batch on (a JavaScript callback that
/// throws in the middle of a run).
struct FailingSphere {
    inner: Box<dyn Domain>,
    calls: std::cell::Cell<usize>,
    fail_from: usize,
}

impl Domain for FailingSphere {
    fn bbox(&self) -> delmesh::domain::Aabb {
        self.inner.bbox()
    }
    fn label(&self, p: DVec3) -> Result<i32, delmesh::domain::DomainError> {
        self.inner.label(p)
    }
    fn label_batch(&self, points: &[DVec3], out: &mut [i32]) -> Result<(), delmesh::domain::DomainError> {
        self.calls.set(self.calls.get() + 1);
        if self.calls.get() >= self.fail_from {
            return Err(delmesh::domain::DomainError::new("the callback threw"));
        }
        self.inner.label_batch(points, out)
    }
    fn intersect_segment(&self, q: &delmesh::domain::SegmentQuery) -> Result<Option<delmesh::domain::SurfacePoint>, delmesh::domain::DomainError> {
        self.inner.intersect_segment(q)
    }
}

#[test]
fn an_oracle_failure_in_the_middle_of_an_insertion_stops_the_mesher_for_good() {
    use delmesh::criteria::{Criteria, SizingField};
    use delmesh::refine::{MeshError, MeshOptions, Mesher};
    let d = FailingSphere { inner: builtin("sphere", None).unwrap(), calls: std::cell::Cell::new(0), fail_from: 200 };
    let c = Criteria { facet_size: Some(SizingField::Constant(0.1)), facet_angle: Some(25.0), ..Default::default() };
    let mut m = Mesher::new(Box::new(d), c, MeshOptions::default()).unwrap();
    let err = loop {
        match m.step(16) {
            Ok(p) => assert!(p.phase != delmesh::refine::Phase::Done, "finished before the oracle failed"),
            Err(e) => break e,
        }
    };
    assert!(matches!(&err, MeshError::Domain(e) if e.message.contains("threw")), "{err}");
    let before = m.progress();
    // The complex may hold unlabelled cells now: no step may run on it again.
    for _ in 0..3 {
        assert_eq!(m.step(16).unwrap_err(), err);
    }
    assert_eq!(m.progress().vertices, before.vertices);
}
