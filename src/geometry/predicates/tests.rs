//! Unit tests of the exact predicates (`super`): every filter stage (static, semi-static,
//! zero patterns, double-double) against the exact evaluation, from 1e-150 to 1e150 and
//! across mixed magnitudes; the symbolic perturbation and the hull conflict test.

use super::*;
use crate::geometry::{vmax, vmin};

fn rnd(s: &mut u64) -> f64 {
    *s ^= *s << 13;
    *s ^= *s >> 7;
    *s ^= *s << 17;
    (*s >> 11) as f64 / (1u64 << 53) as f64
}

fn rp(s: &mut u64) -> DVec3 {
    DVec3::new(rnd(s), rnd(s), rnd(s))
}

#[test]
fn orientation_convention() {
    let o = DVec3::ZERO;
    assert_eq!(orient3d(o, DVec3::X, DVec3::Y, DVec3::Z), Sign::Positive);
    assert_eq!(orient3d(o, DVec3::Y, DVec3::X, DVec3::Z), Sign::Negative);
    assert_eq!(orient3d(o, DVec3::X, DVec3::Y, DVec3::new(1.0, 1.0, 0.0)), Sign::Zero);
}

/// Points near a degenerate configuration, where filters must hand over to exact
/// arithmetic: the filtered signs must equal the exact ones.
#[test]
fn semi_static_filters_agree_with_exact_near_degeneracy() {
    let mut s = 0x1234_5678_9abc_def1u64;
    let mut near_zero = 0;
    let mut dd_decided = 0;
    for k in 0..200_000 {
        let scale = [1.0, 1e-6, 1e6, 3.7e-3][k % 4];
        let base = rp(&mut s) * scale;
        let u = rp(&mut s) * scale;
        let v = rp(&mut s) * scale;
        // d and e close to the plane of (base, base+u, base+v), at ulp-level offsets.
        let t = [rnd(&mut s), rnd(&mut s), rnd(&mut s), rnd(&mut s)];
        let eps = [0.0, 1e-17, -1e-16, 1e-15][k % 4] * scale;
        let d = base + u * t[0] + v * t[1] + DVec3::splat(eps);
        let a = base;
        let b = base + u;
        let c = base + v;
        let o = orient3d(a, b, c, d);
        assert_eq!(o, orient3d_exact(a, b, c, d));
        // The double-double stage alone, at the bound orient3d uses: never a wrong sign.
        let m = |f: fn(DVec3) -> f64| fmax(fmax(f(b - a).abs(), f(c - a).abs()), f(d - a).abs());
        let bound_dd = 16.0 * 8.0 * EPS * EPS * 6.0 * m(|p| p.x) * m(|p| p.y) * m(|p| p.z);
        let dd = orient3d_dd(a, b, c, d);
        if dd.abs() > bound_dd {
            dd_decided += 1;
            assert_eq!(Sign::of(dd), o, "case {k}");
        }
        if o == Sign::Zero || orient3d_exact(a, b, c, d) == Sign::Zero {
            near_zero += 1;
        }
        // Cospherical-ish: e on the sphere of a regular-ish tet, perturbed.
        let p = [a, b, c, base + u.cross(v).normalize_or_zero() * scale, d];
        let f = insphere_det(&p);
        let x = insphere_exact(&p);
        assert_eq!(Sign::of(f), Sign::of(x), "case {k}");
    }
    // Exactly coplanar points (equal z) must come out exactly zero through the filter.
    for _ in 0..1000 {
        let z = rnd(&mut s);
        let q = |s: &mut u64| DVec3::new(rnd(s), rnd(s), z);
        let (a, b, c, d) = (q(&mut s), q(&mut s), q(&mut s), q(&mut s));
        assert_eq!(orient3d(a, b, c, d), Sign::Zero);
    }
    let _ = near_zero;
    assert!(dd_decided > 50_000, "the double-double stage decided only {dd_decided}");
}

/// Points whose coordinates come from a pool of three values per axis (shared
/// coordinates, equal points, axis-parallel lines: the zero patterns `orient3d` reads
/// off before any arithmetic) agree with the exact sign.
#[test]
fn zero_patterns_agree_with_exact() {
    let mut s = 0xfeed_beef_u64;
    let mut zeros = 0;
    for _ in 0..50_000 {
        let pool: Vec<[f64; 3]> = (0..3).map(|_| [rnd(&mut s) * 0.37, rnd(&mut s) * 1.9, rnd(&mut s) * 1e-3]).collect();
        let pick = |s: &mut u64| {
            let i = |s: &mut u64| ((rnd(s).abs() * 3.0) as usize).min(2);
            DVec3::new(pool[i(s)][0], pool[i(s)][1], pool[i(s)][2])
        };
        let (a, b, c, d) = (pick(&mut s), pick(&mut s), pick(&mut s), pick(&mut s));
        let o = orient3d(a, b, c, d);
        assert_eq!(o, orient3d_exact(a, b, c, d), "{a} {b} {c} {d}");
        zeros += (o == Sign::Zero) as usize;
    }
    assert!(zeros > 5_000, "only {zeros} degenerate cases");
}

#[test]
fn static_filters_agree_with_exact() {
    // Points in a box of extent (2, 0.5, 1) at several scales, some nearly degenerate.
    let mut s = 0x5eed_u64;
    for k in 0..100_000 {
        let scale = [1.0, 1e-3, 1e4][k % 3];
        let ext = DVec3::new(2.0, 0.5, 1.0) * scale;
        let q = |s: &mut u64| DVec3::new(rnd(s), rnd(s), rnd(s)) * ext;
        let (a, b, c) = (q(&mut s), q(&mut s), q(&mut s));
        let d = if k % 2 == 0 { q(&mut s) } else { a + (b - a) * rnd(&mut s) + (c - a) * rnd(&mut s) };
        let ob = orient3d_static_bound(ext);
        assert_eq!(orient3d_static(a, b, c, d, ob), orient3d_exact(a, b, c, d), "case {k}");
        let mut p = [a, b, c, d, q(&mut s)];
        match orient3d(p[0], p[1], p[2], p[3]) {
            Sign::Zero => continue,
            Sign::Negative => p.swap(0, 1),
            Sign::Positive => {}
        }
        let exact = Sign::of(insphere_exact(&p));
        let got = insphere_conflict_static(&p, insphere_static_bound(ext));
        let want = match exact {
            Sign::Zero => None,
            Sign::Negative => Some(true),
            Sign::Positive => Some(false),
        };
        assert_eq!(got, want, "case {k}");
    }
}

/// Every filter (static, semi-static, weighted) at scales from 1e-150 to 1e150, on nearly
/// degenerate configurations: products of such coordinates underflow or overflow, and a
/// filter must then hand over to exact arithmetic, which rescales. The reference is the
/// exact evaluation (robust's, and the expansion code) at unit scale of the same points
/// scaled by a power of two.
#[test]
fn filters_are_exact_from_1e_minus_150_to_1e150() {
    let mut s = 0xfeed_beef_u64;
    // 1e-103..1e-106 and 1e-62..1e-64 put degree-3 and degree-5 products among the
    // subnormals, where a filter's relative bound underflows.
    let scales = [1e-150, 1e-120, 1e-106, 1e-104, 1e-103, 1e-90, 1e-64, 1e-63, 1e-62, 1e-30, 1e-10, 1.0, 1e10, 1e30, 1e60, 1e90, 1e120, 1e150];
    let mut checked = [0usize; 3];
    for k in 0..40_000 {
        let scale = scales[k % scales.len()];
        let q = |s: &mut u64| DVec3::new(rnd(s), rnd(s), rnd(s)) * scale;
        let (a, b, c) = (q(&mut s), q(&mut s), q(&mut s));
        // Near the plane abc, near the sphere of abcd, or anywhere.
        let mut d = match k % 3 {
            0 => a + (b - a) * rnd(&mut s) + (c - a) * rnd(&mut s),
            _ => q(&mut s),
        };
        let mut e = q(&mut s);
        // The power of two that brings the points to unit scale (independent of the code
        // under test: from log2).
        let unit = 2f64.powi(-(scale.log2().ceil() as i32));
        let u = |p: DVec3| p * unit;
        let o_ref = Sign::of(robust::orient3d(c3(u(a)), c3(u(b)), c3(u(c)), c3(u(d)))).flip();
        assert_eq!(orient3d(a, b, c, d), o_ref, "orient3d, case {k}, scale {scale:e}");
        let ext = vmax(vmax(a, b), vmax(c, d)) - vmin(vmin(a, b), vmin(c, d));
        assert_eq!(orient3d_static(a, b, c, d, orient3d_static_bound(ext)), o_ref, "orient3d_static, case {k}");
        checked[0] += 1;
        if o_ref == Sign::Zero {
            continue;
        }
        let (a, b) = if o_ref == Sign::Negative { (b, a) } else { (a, b) };
        if k % 3 == 1 {
            // e near the circumsphere of abcd.
            if let Some(cc) = crate::geometry::construct::circumcenter(a, b, c, d) {
                let r = (a - cc).length();
                let dir = (e - cc).normalize_or_zero();
                e = cc + dir * r;
                d += DVec3::ZERO;
            }
        }
        let p = [a, b, c, d, e];
        let pu = p.map(u);
        let i_ref = Sign::of(robust::insphere(c3(pu[0]), c3(pu[1]), c3(pu[2]), c3(pu[3]), c3(pu[4])));
        let want = match i_ref {
            Sign::Zero => None,
            Sign::Negative => Some(true),
            Sign::Positive => Some(false),
        };
        assert_eq!(insphere_conflict_unperturbed(&p), want, "insphere, case {k}, scale {scale:e}");
        let ext = vmax(ext, e - vmin(vmin(a, b), vmin(c, d))).abs();
        let ext = vmax(ext, vmax(vmax(a, b), vmax(c, d)) - e);
        assert_eq!(insphere_conflict_static(&p, insphere_static_bound(ext)), want, "insphere_static, case {k}");
        checked[1] += 1;
        // Weights of the order of the squared scale.
        let w = [rnd(&mut s), rnd(&mut s), rnd(&mut s), rnd(&mut s), rnd(&mut s)].map(|x| x * 0.01 * scale * scale);
        let wu = w.map(|x| x * unit * unit);
        let w_ref = lifted_det_weighted_exact_unscaled(&pu, &wu);
        let want = match w_ref {
            Sign::Zero => None,
            Sign::Negative => Some(true),
            Sign::Positive => Some(false),
        };
        assert_eq!(power_conflict_unperturbed(&p, &w), want, "weighted, case {k}, scale {scale:e}");
        checked[2] += 1;
    }
    assert!(checked.iter().all(|&n| n > 20_000), "{checked:?}");
}

/// Inputs spanning more than 2^150 in magnitude: expansion products would underflow,
/// big integers decide. The exact signs are known by construction.
#[test]
fn mixed_magnitudes_are_decided_exactly() {
    let o = DVec3::ZERO;
    for t in [1e-200, 1e-160, 3e-308, 5e-324, 1e-100] {
        // det = 1 * t * t: below the smallest double for t <= 1e-162.
        let (b, c, d) = (DVec3::X, DVec3::new(0.0, t, 0.0), DVec3::new(0.0, 0.0, t));
        assert_eq!(orient3d(o, b, c, d), Sign::Positive, "t = {t:e}");
        assert_eq!(orient3d(o, b, d, c), Sign::Negative, "t = {t:e}");
        assert_eq!(orient3d_integers(o, b, c, d), Sign::Positive);
        // A fourth point a tiny step off the plane z = 0 of three unit-size points.
        let q = [DVec3::new(0.25, 0.5, 0.0), DVec3::new(1.5, 0.25, 0.0), DVec3::new(0.5, 1.75, 0.0)];
        let e = DVec3::new(t, -t, t);
        assert_eq!(orient3d(q[0], q[1], q[2], e), orient3d_integers(q[0], q[1], q[2], e));
        // In-sphere of the unit corner tetrahedron: the point (t, t, t) is inside; (-t, 0, 0)
        // outside; the sign of the lifted determinant is exact either way.
        let p = [o, DVec3::X, DVec3::Y, DVec3::Z, DVec3::splat(t)];
        assert_eq!(insphere_conflict_unperturbed(&p), Some(true), "t = {t:e}");
        let p = [o, DVec3::X, DVec3::Y, DVec3::Z, DVec3::new(-t, 0.0, 0.0)];
        assert_eq!(insphere_conflict_unperturbed(&p), Some(false), "t = {t:e}");
        // A weight of t^2 at the origin: the query at the origin, weighted t^2 too, is on
        // the orthosphere only in exact arithmetic.
        let p = [o, DVec3::X, DVec3::Y, DVec3::Z, o];
        let w = [t * t, 0.0, 0.0, 0.0, t * t];
        assert_eq!(power_conflict_unperturbed(&p, &w), None, "t = {t:e}");
    }
    // The integer path agrees with expansions wherever both are exact.
    let mut s = 99u64;
    for _ in 0..3000 {
        let mut p = [rp(&mut s), rp(&mut s), rp(&mut s), rp(&mut s), rp(&mut s)];
        p[3] = p[0] + (p[1] - p[0]) * rnd(&mut s) + (p[2] - p[0]) * rnd(&mut s);
        assert_eq!(orient3d_integers(p[0], p[1], p[2], p[3]), Sign::of(robust::orient3d(c3(p[0]), c3(p[1]), c3(p[2]), c3(p[3]))).flip());
        let w = [rnd(&mut s), 0.0, rnd(&mut s) * 0.1, 0.0, rnd(&mut s)];
        assert_eq!(lifted_det_integers(&p, &[0.0; 5]), Sign::of(robust::insphere(c3(p[0]), c3(p[1]), c3(p[2]), c3(p[3]), c3(p[4]))));
        assert_eq!(lifted_det_integers(&p, &w), lifted_det_weighted_exact_unscaled(&p, &w));
    }
}

#[test]
fn rescale_exponent_brings_extremes_to_unit_scale() {
    assert_eq!(rescale_exponent(1.0), None);
    assert_eq!(rescale_exponent(1e19), None);
    assert_eq!(rescale_exponent(0.0), None);
    assert_eq!(rescale_exponent(f64::INFINITY), None);
    for m in [1e-300, 1e-150, 3e-20, 2e19, 1e150, 1e300, f64::MAX, 5e-324, 1e-310] {
        let k = rescale_exponent(m).unwrap();
        let x = ldexp(m, k);
        assert!((0.5..1.0).contains(&x), "{m:e} * 2^{k} = {x}");
    }
    // Exact: scaling back gives the same double.
    for m in [1e-300, 1e-310, 1e300] {
        let k = rescale_exponent(m).unwrap();
        assert_eq!(ldexp(ldexp(m, k), -k), m);
    }
}

#[test]
fn weighted_filter_and_exact_agree_with_unweighted_insphere() {
    let mut s = 0x9e3779b97f4a7c15u64;
    for _ in 0..20000 {
        let mut p = [rp(&mut s), rp(&mut s), rp(&mut s), rp(&mut s), rp(&mut s)];
        if orient3d(p[0], p[1], p[2], p[3]) == Sign::Negative {
            p.swap(0, 1);
        }
        let w0 = [0.0; 5];
        let u = lifted_det_unweighted(&p);
        // A tiny non-zero weight on an unrelated scale forces the weighted code path.
        let wt = [1e-300, 0.0, 0.0, 0.0, 1e-300];
        assert_eq!(lifted_det_weighted_exact(&p, &w0), u);
        assert_eq!(lifted_det_weighted(&p, &wt), u);
    }
}

/// Weighted points at ulp-level distances from their orthosphere, where the double
/// filter fails: every sign the double-double stage gives must be the exact one, and it
/// must settle most of them.
#[test]
fn the_double_double_power_test_agrees_with_exact_near_degeneracy() {
    let mut s = 0x2545f4914f6cdd1du64;
    let (mut decided, mut tried) = (0, 0);
    for k in 0..50_000 {
        let scale = [1.0, 1e-5, 1e5][k % 3];
        let mut p = [rp(&mut s) * scale, rp(&mut s) * scale, rp(&mut s) * scale, rp(&mut s) * scale, DVec3::ZERO];
        if orient3d(p[0], p[1], p[2], p[3]) != Sign::Positive {
            p.swap(0, 1);
        }
        let mut w = [0.0; 5];
        for x in w.iter_mut().take(4) {
            *x = (rnd(&mut s).abs() * 0.1 * scale) * scale;
        }
        // The query on the orthosphere: power equal to its weight, rounded.
        let Some(o) = crate::geometry::construct::orthocenter(p[0], w[0], p[1], w[1], p[2], w[2], p[3], w[3]) else {
            continue;
        };
        let r2 = (o - p[0]).length_squared() - w[0];
        let dir = rp(&mut s).normalize_or_zero();
        p[4] = o + dir * (r2.abs().sqrt() * 0.5);
        w[4] = (p[4] - o).length_squared() - r2 + [0.0, 1e-16, -1e-15][k % 3] * r2.abs();
        let exact = lifted_det_weighted_exact(&p, &w);
        tried += 1;
        let dd = lifted_det_weighted_dd(&p, &w);
        // The bound of lifted_det_weighted's second stage, recomputed.
        let e = p[4];
        let d: Vec<DVec3> = (0..4).map(|i| p[i] - e).collect();
        let perm: f64 = (0..4)
            .map(|i| {
                let (j, k2, l) = ((i + 1) % 4, (i + 2) % 4, (i + 3) % 4);
                let m = d[j].abs().dot(d[k2].abs().cross(d[l].abs()).abs()) * 6.0;
                (d[i].length_squared() + (w[i] - w[4]).abs()) * m
            })
            .sum();
        let bound = 40.0 * 8.0 * EPS * EPS * perm;
        if dd.abs() > bound {
            decided += 1;
            assert_eq!(Sign::of(dd), exact, "case {k}: dd {dd:e} bound {bound:e}");
        }
        assert_eq!(lifted_det_weighted(&p, &w), exact, "case {k}");
    }
    assert!(decided * 2 > tried, "the double-double stage settled {decided} of {tried}");
}

#[test]
fn cospherical_points_are_exact_zero_then_perturbed() {
    // Eight cube corners are cospherical.
    let c = |x: f64, y: f64, z: f64| DVec3::new(x, y, z);
    let p = [c(0., 0., 0.), c(1., 0., 0.), c(0., 1., 0.), c(0., 0., 1.), c(1., 1., 1.)];
    assert_eq!(orient3d(p[0], p[1], p[2], p[3]), Sign::Positive);
    assert_eq!(lifted_det(&p, &[0.0; 5]), Sign::Zero);
    assert_eq!(lifted_det_weighted_exact(&p, &[0.0; 5]), Sign::Zero);
    // With the query ranked highest, its own cofactor orient3d(abcd) > 0 decides: D' > 0,
    // not in conflict.
    assert!(!power_conflict(&p, &[0.0; 5], &[0, 1, 2, 3, 4]));
    // Weighting the query point by a tiny amount puts it inside.
    assert!(power_conflict(&p, &[0., 0., 0., 0., 1e-9], &[0, 1, 2, 3, 4]));
}

fn positive(mut p: [DVec3; 5], mut r: [u32; 5]) -> ([DVec3; 5], [u32; 5]) {
    if orient3d(p[0], p[1], p[2], p[3]) == Sign::Negative {
        p.swap(0, 1);
        r.swap(0, 1);
    }
    (p, r)
}

fn permutation(perm: u32) -> [u32; 5] {
    let mut r = [0u32, 1, 2, 3, 4];
    let mut k = perm;
    for i in (1..5).rev() {
        r.swap(i, (k % (i as u32 + 1)) as usize);
        k /= i as u32 + 1;
    }
    r
}

#[test]
fn perturbation_is_consistent_on_both_sides_of_a_facet() {
    // Five cospherical points, d and e on either side of the plane of abc. In the
    // perturbed (generic) configuration exactly one of "two tets abcd + abce" and "three
    // tets around de" is Delaunay, so "e conflicts with abcd" and "d conflicts with abce"
    // must agree, whatever the ranks.
    let c = |x: f64, y: f64, z: f64| DVec3::new(x, y, z);
    let (a, b, cc) = (c(5., 0., 0.), c(0., 5., 0.), c(0., 0., 5.));
    let (d, e) = (c(-5., 0., 0.), c(3., 4., 0.));
    let mut seen = [false; 2];
    for perm in 0..120u32 {
        let r = permutation(perm);
        let (p1, r1) = positive([a, b, cc, d, e], [r[0], r[1], r[2], r[3], r[4]]);
        let (p2, r2) = positive([a, b, cc, e, d], [r[0], r[1], r[2], r[4], r[3]]);
        assert_eq!(lifted_det(&p1, &[0.0; 5]), Sign::Zero);
        let c1 = power_conflict(&p1, &[0.0; 5], &r1);
        let c2 = power_conflict(&p2, &[0.0; 5], &r2);
        assert_eq!(c1, c2, "ranks {r:?}");
        seen[c1 as usize] = true;
    }
    // Both outcomes occur for some ranking: the perturbation really depends on ranks.
    assert_eq!(seen, [true, true]);
}

#[test]
fn hull_conflict_coplanar_uses_circumcircle() {
    let c = |x: f64, y: f64, z: f64| DVec3::new(x, y, z);
    // Hull facet in the plane z = 0; interior above (z > 0). An infinite cell with the
    // infinite vertex at index 3 is positive when q is below.
    let (a, b, cc) = (c(0., 0., 0.), c(0., 1., 0.), c(1., 0., 0.));
    assert_eq!(orient3d(a, b, cc, c(0., 0., -1.)), Sign::Positive);
    let pos = [a, b, cc, DVec3::ZERO];
    let w = [0.0; 4];
    let r = [0, 1, 2, u32::MAX];
    assert!(hull_conflict(&pos, &w, &r, 3, c(0.2, 0.2, -1.0), 0.0, 7));
    assert!(!hull_conflict(&pos, &w, &r, 3, c(0.2, 0.2, 1.0), 0.0, 7));
    // Coplanar, inside the circumcircle (center (0.5,0.5), radius sqrt(0.5)) but outside
    // the triangle.
    assert!(hull_conflict(&pos, &w, &r, 3, c(0.9, 0.9, 0.0), 0.0, 7));
    // Coplanar, outside the circumcircle.
    assert!(!hull_conflict(&pos, &w, &r, 3, c(2.0, 2.0, 0.0), 0.0, 7));
    // Coplanar, exactly on the circumcircle: the perturbed decision must match the one
    // for any finite cell on the facet (the tet on the interior side), for every ranking.
    let on = c(1.0, 1.0, 0.0);
    let mut seen = [false; 2];
    for d in [c(0.3, 0.2, 0.7), c(0.5, 0.5, 3.0), c(-1.0, 2.0, 0.1)] {
        for perm in 0..120u32 {
            let r = permutation(perm);
            let x = hull_conflict(&pos, &w, &[r[0], r[1], r[2], u32::MAX], 3, on, 0.0, r[4]);
            let (p, rr) = positive([a, b, cc, d, on], [r[0], r[1], r[2], r[3], r[4]]);
            assert_eq!(power_conflict(&p, &[0.0; 5], &rr), x, "ranks {r:?} d {d:?}");
            seen[x as usize] = true;
        }
    }
    assert_eq!(seen, [true, true]);
}
