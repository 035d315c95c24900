//! Exact geometric predicates: the only place where a topological decision is made.
//!
//! * [`orient3d`]: the sign of the volume of a tetrahedron.
//! * [`power_conflict`]: does a (weighted) point lie strictly inside the circumsphere
//!   (orthosphere) of a positively oriented tetrahedron, with ties broken by Simulation of
//!   Simplicity (Edelsbrunner and Mücke, 1990), the lifted formulation of Devillers and
//!   Teillaud ("Perturbations for Delaunay and weighted Delaunay 3D triangulations", 2011).
//! * [`hull_conflict`]: the same test against an infinite cell (a convex-hull facet and the
//!   infinite vertex).
//!
//! Unweighted tests use Shewchuk's adaptive predicates from the `robust` crate (floating-point
//! filter, then exact expansion arithmetic). The weighted power test has its own filter and an
//! exact fallback in `super::expansion`. Neither changes the FPU rounding mode, so they work
//! unchanged in WebAssembly.
//!
//! # Simulation of Simplicity
//! Every point `i` gets a lifted height `h_i = |p_i|^2 - w_i` perturbed by `+eps_i`, with
//! `eps_i` infinitesimal and larger for larger ranks (vertex ids): `eps_j << eps_i` when
//! `rank_j < rank_i`. The lifted determinant is linear in every height, so when it is exactly
//! zero its perturbed sign is the sign of the first non-zero cofactor, taken in decreasing rank
//! order; each cofactor is an orientation of four of the points. A tie therefore never
//! reaches the triangulation, as long as the four points of the cell are not coplanar.
//! Because the perturbation depends only on a point's rank, all decisions of one triangulation
//! are consistent with one perturbed (generic) point set.

use crate::util::sort::CompactSort;
use super::bigint::Big;
use super::expansion::{Dd, Expansion};
use glam::DVec3;
use robust::Coord3D;

/// The sign of a determinant.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum Sign {
    /// Strictly negative.
    Negative = -1,
    /// Exactly zero.
    Zero = 0,
    /// Strictly positive.
    Positive = 1,
}

impl Sign {
    /// The sign of a double (its exact sign, not a tolerance test).
    #[inline]
    pub fn of(x: f64) -> Sign {
        if x > 0.0 {
            Sign::Positive
        } else if x < 0.0 {
            Sign::Negative
        } else {
            Sign::Zero
        }
    }

    /// The opposite sign.
    #[inline]
    pub fn flip(self) -> Sign {
        match self {
            Sign::Negative => Sign::Positive,
            Sign::Zero => Sign::Zero,
            Sign::Positive => Sign::Negative,
        }
    }

    #[inline]
    fn as_i32(self) -> i32 {
        self as i32
    }

    fn from_i32(x: i32) -> Sign {
        Sign::of(x as f64)
    }
}

/// Maximum of two non-NaN doubles (one `maxsd`; `f64::max` also handles NaN, which the
/// validated inputs never are).
#[inline(always)]
fn fmax(a: f64, b: f64) -> f64 {
    if a > b {
        a
    } else {
        b
    }
}

#[inline]
fn c3(p: DVec3) -> Coord3D<f64> {
    Coord3D { x: p.x, y: p.y, z: p.z }
}

/// The exact sign of the signed volume `(b - a) . ((c - a) x (d - a))`.
///
/// Positive when `d` lies on the side of the plane `abc` from which `a, b, c` appear in
/// clockwise order... equivalently, when `(a, b, c, d)` has the orientation of the unit
/// tetrahedron `((0,0,0), (1,0,0), (0,1,0), (0,0,1))`.
#[inline]
pub fn orient3d(a: DVec3, b: DVec3, c: DVec3, d: DVec3) -> Sign {
    // Semi-static filter: Shewchuk's stage-A bound (7 + 56 eps) eps * permanent, with the
    // permanent bounded by 6 * max|dx| * max|dy| * max|dz| (each of its three terms is at
    // most 2 mx my mz). 5e-15 > 6 * 7.77e-16 leaves margin for rounding the bound itself.
    let (u, v, w) = (b - a, c - a, d - a);
    let det = u.x * (v.y * w.z - v.z * w.y) - u.y * (v.x * w.z - v.z * w.x) + u.z * (v.x * w.y - v.y * w.x);
    let mx = fmax(fmax(u.x.abs(), v.x.abs()), w.x.abs());
    let my = fmax(fmax(u.y.abs(), v.y.abs()), w.y.abs());
    let mz = fmax(fmax(u.z.abs(), v.z.abs()), w.z.abs());
    let bound = 5e-15 * (mx * my * mz);
    if in_filter_range(bound) {
        if det > bound {
            return Sign::Positive;
        }
        if det < -bound {
            return Sign::Negative;
        }
    }
    if exactly_flat(u, v, w) || b == c || b == d || c == d {
        return Sign::Zero;
    }
    if in_filter_range(bound) {
        // Double-double stage on the exact differences: depth 5, bound 16 (8 u^2) times the
        // permanent's bound above.
        if bound > 1e-200 {
            let dd = orient3d_dd(a, b, c, d);
            let bound_dd = 16.0 * 8.0 * EPS * EPS * 6.0 * (mx * my * mz);
            if dd > bound_dd {
                return Sign::Positive;
            }
            if dd < -bound_dd {
                return Sign::Negative;
            }
        }
    }
    orient3d_exact(a, b, c, d)
}

/// Is the determinant of the rows `u, v, w` (differences of doubles, so each zero component
/// is an exact zero: a difference of doubles vanishes only when they are equal) zero for a
/// reason read off its zero pattern: a zero column (four points with one coordinate in
/// common, as on the axis-aligned planar faces of CAD parts), a zero row (two equal points),
/// or two rows along the same axis (three points on a line parallel to it)?
#[inline]
fn exactly_flat(u: DVec3, v: DVec3, w: DVec3) -> bool {
    let z = |p: DVec3| (p.x == 0.0) as u8 | ((p.y == 0.0) as u8) << 1 | ((p.z == 0.0) as u8) << 2;
    let (zu, zv, zw) = (z(u), z(v), z(w));
    let on_axis = |m: u8| m == 0b110 || m == 0b101 || m == 0b011;
    zu & zv & zw != 0
        || zu == 0b111
        || zv == 0b111
        || zw == 0b111
        || (on_axis(zu) && (zu == zv || zu == zw))
        || (on_axis(zv) && zv == zw)
}

/// The orientation determinant in double-double arithmetic (its value, rounded).
#[inline(never)]
fn orient3d_dd(a: DVec3, b: DVec3, c: DVec3, d: DVec3) -> f64 {
    let df = |p: DVec3| [Dd::diff(p.x, a.x), Dd::diff(p.y, a.y), Dd::diff(p.z, a.z)];
    let (u, v, w) = (df(b), df(c), df(d));
    let m = |i: usize, j: usize| v[i].mul(w[j]).sub(v[j].mul(w[i]));
    u[0].mul(m(1, 2)).sub(u[1].mul(m(0, 2))).add(u[2].mul(m(0, 1))).value()
}

/// Where a filter's error bound can be trusted: above it, no intermediate term has
/// overflowed (every term is at most the permanent, which is at most 1e295 here); below it,
/// products may have underflowed to subnormals, whose absolute rounding errors a relative
/// bound does not cover. Outside, the filter decides nothing and exact arithmetic does.
#[inline(always)]
fn in_filter_range(bound: f64) -> bool {
    bound > 1e-280 && bound < 1e280
}

/// A static filter's bound, or infinity (the filter never decides) where underflow or
/// overflow would make it unsafe (see [`in_filter_range`]).
#[inline]
fn static_bound(bound: f64) -> f64 {
    if in_filter_range(bound) {
        bound
    } else {
        f64::INFINITY
    }
}

/// The error bound of the static orient3d filter for coordinate differences at most `ext`
/// per axis (Shewchuk's stage-A bound, permanent bounded by `6 * ex * ey * ez`). Infinite
/// (nothing is decided by the static filter) for extents so small that products underflow
/// or so large that they overflow.
pub fn orient3d_static_bound(ext: DVec3) -> f64 {
    static_bound(5e-15 * (ext.x * ext.y * ext.z))
}

/// [`orient3d`] with a static filter first (`bound` from [`orient3d_static_bound`] for a box
/// containing the four points).
#[inline(always)]
pub fn orient3d_static(a: DVec3, b: DVec3, c: DVec3, d: DVec3, bound: f64) -> Sign {
    let (u, v, w) = (b - a, c - a, d - a);
    let det = u.x * (v.y * w.z - v.z * w.y) - u.y * (v.x * w.z - v.z * w.x) + u.z * (v.x * w.y - v.y * w.x);
    if det > bound {
        Sign::Positive
    } else if det < -bound {
        Sign::Negative
    } else {
        orient3d(a, b, c, d)
    }
}

#[cold]
#[inline(never)]
fn orient3d_exact(a: DVec3, b: DVec3, c: DVec3, d: DVec3) -> Sign {
    let (a, b, c, d) = match exact_plan(&[a, b, c, d], &[]) {
        Exact::Integers => return orient3d_integers(a, b, c, d),
        // Scaled by a power of two (exact; the determinant scales by its cube).
        Exact::Expansions(k) => (ldexp3(a, k), ldexp3(b, k), ldexp3(c, k), ldexp3(d, k)),
    };
    // robust (Shewchuk) computes det[a-d; b-d; c-d] = -(signed volume above).
    Sign::of(robust::orient3d(c3(a), c3(b), c3(c), c3(d))).flip()
}

/// How an exact fallback evaluates: expansion arithmetic on the inputs scaled by `2^k`
/// (weights by `2^2k`), which brings the largest to [1/2, 1), or, when the inputs' magnitudes
/// span so much that expansion products could underflow, big integers.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Exact {
    Expansions(i32),
    Integers,
}

/// Expansions are exact when no product underflows: every exact intermediate is a multiple
/// of the product of its factors' last bits, at least `(2^-52 min|x|)^5` for the degree-5
/// predicates, so with the largest input scaled to [1/2, 1), non-zero coordinates down to
/// 2^-150 (and weights down to 2^-300) keep every bit above 2^-1074.
fn exact_plan(p: &[DVec3], w: &[f64]) -> Exact {
    let mw = w.iter().fold(0.0, |m, x| fmax(m, x.abs()));
    let m = fmax(max_abs(p), mw.sqrt());
    let Some(k) = unit_exponent(m) else {
        return Exact::Expansions(0);
    };
    let min_nonzero = |it: &mut dyn Iterator<Item = f64>| it.filter(|x| *x != 0.0).map(f64::abs).fold(f64::INFINITY, |a, b| if b < a { b } else { a });
    let mc = min_nonzero(&mut p.iter().flat_map(|q| [q.x, q.y, q.z]));
    let mwn = min_nonzero(&mut w.iter().copied());
    // Compared in the scaled units, without scaling (that could underflow): x 2^k < 2^-150.
    if (mc.is_finite() && mc < ldexp(1.0, -150 - k)) || (mwn.is_finite() && mwn < ldexp(ldexp(1.0, -300 - k), -k)) {
        return Exact::Integers;
    }
    Exact::Expansions(k)
}

/// The exponent `k` with `m * 2^k` in [1/2, 1) (`None` for 0 or non-finite `m`), from the
/// bits: identical natively and in WebAssembly.
fn unit_exponent(m: f64) -> Option<i32> {
    if !(m.is_finite() && m > 0.0) {
        return None;
    }
    let bits = m.to_bits();
    let e = ((bits >> 52) & 0x7ff) as i32;
    // m lies in [2^E, 2^(E+1)).
    let big_e = if e == 0 {
        let frac = bits & ((1u64 << 52) - 1);
        (63 - frac.leading_zeros() as i32) - 1074
    } else {
        e - 1023
    };
    Some(-(big_e + 1))
}

/// Exact orient3d in big integers (any finite inputs).
fn orient3d_integers(a: DVec3, b: DVec3, c: DVec3, d: DVec3) -> Sign {
    let ia = big3(a);
    let (u, v, t) = (sub_big3(&big3(b), &ia), sub_big3(&big3(c), &ia), sub_big3(&big3(d), &ia));
    let cross_x = v[1].mul(&t[2]).sub(&v[2].mul(&t[1]));
    let cross_y = v[2].mul(&t[0]).sub(&v[0].mul(&t[2]));
    let cross_z = v[0].mul(&t[1]).sub(&v[1].mul(&t[0]));
    let det = u[0].mul(&cross_x).add(&u[1].mul(&cross_y)).add(&u[2].mul(&cross_z));
    Sign::from_i32(det.sign())
}

fn big3(p: DVec3) -> [Big; 3] {
    [Big::from_f64(p.x), Big::from_f64(p.y), Big::from_f64(p.z)]
}

fn sub_big3(p: &[Big; 3], q: &[Big; 3]) -> [Big; 3] {
    [p[0].sub(&q[0]), p[1].sub(&q[1]), p[2].sub(&q[2])]
}

/// The lifted determinant of [`lifted_det_weighted`] (Shewchuk's insphere when all weights
/// are zero) in big integers: `(|d|^2 - dw_d) abc - (|c|^2 - dw_c) dab + (|b|^2 - dw_b) cda
/// - (|a|^2 - dw_a) bcd` on the points translated to `p[4]`.
fn lifted_det_integers(p: &[DVec3; 5], w: &[f64; 5]) -> Sign {
    let e = big3(p[4]);
    let q: Vec<[Big; 3]> = (0..4).map(|i| sub_big3(&big3(p[i]), &e)).collect();
    // Weights are squared lengths: scaled by 2^2148 to match the coordinates' 2^1074.
    let we = Big::from_f64_scaled(w[4], 1074);
    let lift = |i: usize| {
        let [x, y, z] = &q[i];
        x.mul(x).add(&y.mul(y)).add(&z.mul(z)).sub(&Big::from_f64_scaled(w[i], 1074).sub(&we))
    };
    let xy = |i: usize, j: usize| q[i][0].mul(&q[j][1]).sub(&q[j][0].mul(&q[i][1]));
    let (ab, bc, cd, da, ac, bd) = (xy(0, 1), xy(1, 2), xy(2, 3), xy(3, 0), xy(0, 2), xy(1, 3));
    let z = |i: usize| &q[i][2];
    let abc = z(0).mul(&bc).sub(&z(1).mul(&ac)).add(&z(2).mul(&ab));
    let bcd = z(1).mul(&cd).sub(&z(2).mul(&bd)).add(&z(3).mul(&bc));
    let cda = z(2).mul(&da).add(&z(3).mul(&ac)).add(&z(0).mul(&cd));
    let dab = z(3).mul(&ab).add(&z(0).mul(&bd)).add(&z(1).mul(&da));
    let det = lift(3).mul(&abc).sub(&lift(2).mul(&dab)).add(&lift(1).mul(&cda).sub(&lift(0).mul(&bcd)));
    Sign::from_i32(det.sign())
}

/// The largest absolute coordinate of `p`.
fn max_abs(p: &[DVec3]) -> f64 {
    p.iter().fold(0.0, |m, q| fmax(m, q.abs().max_element()))
}

/// `2^k` for `-1022 <= k <= 1023`.
fn exp2i(k: i32) -> f64 {
    debug_assert!((-1022..=1023).contains(&k));
    f64::from_bits(((k + 1023) as u64) << 52)
}

/// `x * 2^k`, exact unless the result overflows or falls below the normal range.
pub(crate) fn ldexp(mut x: f64, mut k: i32) -> f64 {
    while k > 1000 {
        x *= exp2i(1000);
        k -= 1000;
    }
    while k < -1000 {
        x *= exp2i(-1000);
        k += 1000;
    }
    x * exp2i(k)
}

fn ldexp3(p: DVec3, k: i32) -> DVec3 {
    DVec3::new(ldexp(p.x, k), ldexp(p.y, k), ldexp(p.z, k))
}

/// The exponent `k` that brings `m * 2^k` into [1/2, 1), when `m` (a largest absolute
/// coordinate) lies outside [2^-64, 2^64], where exact evaluation in expansions (degree 5 at
/// most) could underflow or overflow; `None` inside (and for 0 or non-finite `m`).
pub(crate) fn rescale_exponent(m: f64) -> Option<i32> {
    if (exp2i(-64)..=exp2i(64)).contains(&m) {
        return None;
    }
    unit_exponent(m)
}

/// Exact sign of the lifted determinant `D = det[[p_i - p_4, h_i - h_4]]` for the unweighted
/// heights `h = |p|^2`; `D < 0` means `p[4]` is inside the sphere of a positively oriented
/// `p[0..4]`.
#[inline]
fn lifted_det_unweighted(p: &[DVec3; 5]) -> Sign {
    // Shewchuk's insphere is exactly this determinant (with |p_i - p_4|^2 in the last column,
    // which differs from h_i - h_4 by a combination of the first three columns).
    Sign::of(insphere_det(p))
}

const EPS: f64 = f64::EPSILON * 0.5; // 2^-53, the unit roundoff

/// Exact sign of the lifted determinant with heights `h = |p|^2 - w`.
fn lifted_det_weighted(p: &[DVec3; 5], w: &[f64; 5]) -> Sign {
    let e = p[4];
    let d: [DVec3; 4] = [p[0] - e, p[1] - e, p[2] - e, p[3] - e];
    let dw: [f64; 4] = [w[0] - w[4], w[1] - w[4], w[2] - w[4], w[3] - w[4]];
    let lift = |i: usize| d[i].length_squared() - dw[i];
    let (a, b, c, dd) = (d[0], d[1], d[2], d[3]);
    let [abc, bcd, cda, dab] = lifted_minors(a, b, c, dd);
    let det = (lift(3) * abc - lift(2) * dab) + (lift(1) * cda - lift(0) * bcd);

    // Permanent: the same formula on absolute values; a bound on the rounding error of
    // every intermediate term (Higham's gamma_k bound, depth well under 20 operations).
    let abp = (a.x * b.y).abs() + (b.x * a.y).abs();
    let bcp = (b.x * c.y).abs() + (c.x * b.y).abs();
    let cdp = (c.x * dd.y).abs() + (dd.x * c.y).abs();
    let dap = (dd.x * a.y).abs() + (a.x * dd.y).abs();
    let acp = (a.x * c.y).abs() + (c.x * a.y).abs();
    let bdp = (b.x * dd.y).abs() + (dd.x * b.y).abs();
    let abcp = a.z.abs() * bcp + b.z.abs() * acp + c.z.abs() * abp;
    let bcdp = b.z.abs() * cdp + c.z.abs() * bdp + dd.z.abs() * bcp;
    let cdap = c.z.abs() * dap + dd.z.abs() * acp + a.z.abs() * cdp;
    let dabp = dd.z.abs() * abp + a.z.abs() * bdp + b.z.abs() * dap;
    let liftp = |i: usize| d[i].length_squared() + dw[i].abs();
    let permanent = liftp(3) * abcp + liftp(2) * dabp + liftp(1) * cdap + liftp(0) * bcdp;
    let bound = 40.0 * EPS * permanent;
    if in_filter_range(bound) {
        if det > bound {
            return Sign::Positive;
        }
        if -det > bound {
            return Sign::Negative;
        }
        // Double-double stage: the same determinant with exact differences; its bound (the
        // depth is about 8 double-double operations, 40 taken) is 2^-50 of the first one.
        if bound > 1e-200 {
            let dd = lifted_det_weighted_dd(p, w);
            let bound_dd = 40.0 * 8.0 * EPS * EPS * permanent;
            if dd > bound_dd {
                return Sign::Positive;
            }
            if -dd > bound_dd {
                return Sign::Negative;
            }
        }
    }
    lifted_det_weighted_exact(p, w)
}

/// The weighted lifted determinant in double-double arithmetic (its value, rounded).
#[inline(never)]
fn lifted_det_weighted_dd(p: &[DVec3; 5], w: &[f64; 5]) -> f64 {
    let e = p[4];
    let d = [0, 1, 2, 3].map(|i| [Dd::diff(p[i].x, e.x), Dd::diff(p[i].y, e.y), Dd::diff(p[i].z, e.z)]);
    let lift = |i: usize| d[i][0].mul(d[i][0]).add(d[i][1].mul(d[i][1])).add(d[i][2].mul(d[i][2])).sub(Dd::diff(w[i], w[4]));
    let [a, b, c, dd] = d;
    let m2 = |p: &[Dd; 3], q: &[Dd; 3]| p[0].mul(q[1]).sub(q[0].mul(p[1]));
    let (ab, bc, cd, da, ac, bd) = (m2(&a, &b), m2(&b, &c), m2(&c, &dd), m2(&dd, &a), m2(&a, &c), m2(&b, &dd));
    let abc = a[2].mul(bc).sub(b[2].mul(ac)).add(c[2].mul(ab));
    let bcd = b[2].mul(cd).sub(c[2].mul(bd)).add(dd[2].mul(bc));
    let cda = c[2].mul(da).add(dd[2].mul(ac)).add(a[2].mul(cd));
    let dab = dd[2].mul(ab).add(a[2].mul(bd)).add(b[2].mul(da));
    let det = lift(3).mul(abc).sub(lift(2).mul(dab)).add(lift(1).mul(cda).sub(lift(0).mul(bcd)));
    det.value()
}

fn lifted_det_weighted_exact(p: &[DVec3; 5], w: &[f64; 5]) -> Sign {
    // Coordinates scaled by 2^k and weights by 2^2k (exact; the determinant scales by
    // 2^5k, the sign stays), or big integers.
    match exact_plan(p, w) {
        Exact::Integers => lifted_det_integers(p, w),
        Exact::Expansions(k) => {
            let ps = p.map(|q| ldexp3(q, k));
            let ws = w.map(|x| ldexp(x, 2 * k));
            lifted_det_weighted_exact_unscaled(&ps, &ws)
        }
    }
}

fn lifted_det_weighted_exact_unscaled(p: &[DVec3; 5], w: &[f64; 5]) -> Sign {
    let e = p[4];
    let dx: Vec<Expansion> = (0..4).map(|i| Expansion::diff(p[i].x, e.x)).collect();
    let dy: Vec<Expansion> = (0..4).map(|i| Expansion::diff(p[i].y, e.y)).collect();
    let dz: Vec<Expansion> = (0..4).map(|i| Expansion::diff(p[i].z, e.z)).collect();
    let lift: Vec<Expansion> = (0..4)
        .map(|i| {
            dx[i]
                .mul(&dx[i])
                .add(&dy[i].mul(&dy[i]))
                .add(&dz[i].mul(&dz[i]))
                .sub(&Expansion::diff(w[i], w[4]))
        })
        .collect();
    let det3 = |i: usize, j: usize, k: usize| -> Expansion {
        let m1 = dy[j].mul(&dz[k]).sub(&dz[j].mul(&dy[k]));
        let m2 = dx[j].mul(&dz[k]).sub(&dz[j].mul(&dx[k]));
        let m3 = dx[j].mul(&dy[k]).sub(&dy[j].mul(&dx[k]));
        dx[i].mul(&m1).sub(&dy[i].mul(&m2)).add(&dz[i].mul(&m3))
    };
    // Cofactor expansion along the lift column: signs -, +, -, + for rows 0..3.
    let det = lift[1]
        .mul(&det3(0, 2, 3))
        .sub(&lift[0].mul(&det3(1, 2, 3)))
        .add(&lift[3].mul(&det3(0, 1, 2)))
        .sub(&lift[2].mul(&det3(0, 1, 3)));
    Sign::from_i32(det.sign())
}

/// The exact sign of the lifted determinant of five weighted points (unperturbed).
#[inline]
fn lifted_det(p: &[DVec3; 5], w: &[f64; 5]) -> Sign {
    if w.iter().all(|&x| x == 0.0) {
        lifted_det_unweighted(p)
    } else {
        lifted_det_weighted(p, w)
    }
}

/// The perturbed sign of the lifted determinant; never zero unless every four of the points
/// are coplanar.
fn lifted_det_sos(p: &[DVec3; 5], w: &[f64; 5], rank: &[u32; 5]) -> Sign {
    let s = lifted_det(p, w);
    if s != Sign::Zero {
        return s;
    }
    // Positions sorted by decreasing rank: the largest rank has the dominant perturbation.
    let mut order = [0usize, 1, 2, 3, 4];
    order.compact_sort_by(|&i, &j| rank[j].cmp(&rank[i]));
    for &i in &order {
        // Cofactor of h_i: (-1)^i * orient3d(the other four, in order).
        let mut q = [DVec3::ZERO; 4];
        let mut k = 0;
        for (j, &pj) in p.iter().enumerate() {
            if j != i {
                q[k] = pj;
                k += 1;
            }
        }
        let o = orient3d(q[0], q[1], q[2], q[3]);
        if o != Sign::Zero {
            return if i % 2 == 0 { o } else { o.flip() };
        }
    }
    Sign::Zero
}

/// Is the weighted point `e` in conflict with the positively oriented cell `abcd`: does it lie
/// strictly inside its orthosphere (circumsphere when all weights are zero), ties broken
/// symbolically by rank?
///
/// `p[4]`, `w[4]`, `rank[4]` describe the query point. Ranks must be distinct.
///
/// # Panics
/// Debug builds check that the cell is positively oriented.
#[inline]
pub fn power_conflict(p: &[DVec3; 5], w: &[f64; 5], rank: &[u32; 5]) -> bool {
    debug_assert_eq!(orient3d(p[0], p[1], p[2], p[3]), Sign::Positive);
    lifted_det_sos(p, w, rank) == Sign::Negative
}

/// [`power_conflict`] for unweighted points: is `p[4]` strictly inside the circumsphere of
/// the positively oriented `p[0..4]`, ties broken by rank?
#[inline]
pub fn insphere_conflict(p: &[DVec3; 5], rank: &[u32; 5]) -> bool {
    match insphere_conflict_unperturbed(p) {
        Some(b) => b,
        None => conflict_sos(p, &[0.0; 5], rank),
    }
}

/// The unperturbed conflict test for unweighted points: `Some(inside)`, or `None` when the
/// five points are exactly cospherical (then call [`conflict_sos`]).
#[inline(always)]
pub fn insphere_conflict_unperturbed(p: &[DVec3; 5]) -> Option<bool> {
    debug_assert_eq!(orient3d(p[0], p[1], p[2], p[3]), Sign::Positive);
    let d = insphere_det(p);
    if d != 0.0 {
        Some(d < 0.0)
    } else {
        None
    }
}

/// The error bound of the static insphere filter for points whose coordinate differences are
/// at most `ext` per axis (`ext` = extent of a box containing every point): Shewchuk's stage-A
/// bound with the permanent bounded by `72 * ex * ey * ez * max(e)^2`.
pub fn insphere_static_bound(ext: DVec3) -> f64 {
    let m = ext.max_element();
    static_bound(1.31e-13 * (ext.x * ext.y * ext.z) * (m * m))
}

/// [`insphere_conflict_unperturbed`] with a static filter first: `bound` from
/// [`insphere_static_bound`] for a box containing all five points. One comparison decides
/// most tests; the others fall back to the semi-static filter and exact arithmetic.
#[inline(always)]
pub fn insphere_conflict_static(p: &[DVec3; 5], bound: f64) -> Option<bool> {
    let det = insphere_raw(p);
    if det > bound {
        return Some(false);
    }
    if det < -bound {
        return Some(true);
    }
    insphere_conflict_unperturbed(p)
}

/// The static-filter part of [`insphere_conflict_static`] on points passed by value:
/// `Some(conflict)` when one comparison decides, `None` when the caller must fall back to
/// [`insphere_conflict_unperturbed`] (semi-static filter, then exact arithmetic).
#[inline(always)]
pub fn insphere_conflict_static_filter(p0: DVec3, p1: DVec3, p2: DVec3, p3: DVec3, e: DVec3, bound: f64) -> Option<bool> {
    let det = insphere_raw_values(p0, p1, p2, p3, e);
    if det > bound {
        Some(false)
    } else if det < -bound {
        Some(true)
    } else {
        None
    }
}

/// The insphere determinant in plain floating point (no filter).
#[inline(always)]
fn insphere_raw(p: &[DVec3; 5]) -> f64 {
    insphere_raw_values(p[0], p[1], p[2], p[3], p[4])
}

/// [`insphere_raw`] on five points passed by value (no array on the stack in hot loops).
#[inline(always)]
fn insphere_raw_values(p0: DVec3, p1: DVec3, p2: DVec3, p3: DVec3, e: DVec3) -> f64 {
    insphere_translated(p0 - e, p1 - e, p2 - e, p3 - e)
}

/// The insphere determinant of `a, b, c, d` translated so that the query point is the origin.
#[inline(always)]
fn insphere_translated(a: DVec3, b: DVec3, c: DVec3, d: DVec3) -> f64 {
    let [abc, bcd, cda, dab] = lifted_minors(a, b, c, d);
    (d.length_squared() * abc - c.length_squared() * dab) + (b.length_squared() * cda - a.length_squared() * bcd)
}

/// The four 3x3 minors `abc, bcd, cda, dab` of the lifted 4x4 determinant (points translated
/// so that the query point is the origin), in the evaluation order of Shewchuk's insphere.
#[inline(always)]
fn lifted_minors(a: DVec3, b: DVec3, c: DVec3, d: DVec3) -> [f64; 4] {
    let ab = a.x * b.y - b.x * a.y;
    let bc = b.x * c.y - c.x * b.y;
    let cd = c.x * d.y - d.x * c.y;
    let da = d.x * a.y - a.x * d.y;
    let ac = a.x * c.y - c.x * a.y;
    let bd = b.x * d.y - d.x * b.y;
    [
        a.z * bc - b.z * ac + c.z * ab,
        b.z * cd - c.z * bd + d.z * bc,
        c.z * da + d.z * ac + a.z * cd,
        d.z * ab + a.z * bd + b.z * da,
    ]
}

/// Shewchuk's insphere determinant with an exact sign: a semi-static filter first, then
/// `robust`'s adaptive evaluation.
#[inline(always)]
fn insphere_det(p: &[DVec3; 5]) -> f64 {
    let e = p[4];
    let (a, b, c, d) = (p[0] - e, p[1] - e, p[2] - e, p[3] - e);
    let det = insphere_translated(a, b, c, d);
    // Shewchuk's stage-A bound (16 + 224 eps) eps * permanent, with the permanent bounded by
    // 72 * mx * my * mz * m^2 (four terms, each a lift <= 3 m^2 times a 3x3 permanent
    // <= 6 mx my mz): 72 * 1.776e-15 = 1.279e-13 < 1.3e-13.
    let mx = fmax(fmax(a.x.abs(), b.x.abs()), fmax(c.x.abs(), d.x.abs()));
    let my = fmax(fmax(a.y.abs(), b.y.abs()), fmax(c.y.abs(), d.y.abs()));
    let mz = fmax(fmax(a.z.abs(), b.z.abs()), fmax(c.z.abs(), d.z.abs()));
    let m = fmax(fmax(mx, my), mz);
    let bound = 1.3e-13 * (mx * my * mz) * (m * m);
    if in_filter_range(bound) {
        if det > bound || det < -bound {
            return det;
        }
        // Double-double stage (nearly cospherical points, e.g. surface points polished onto
        // a sphere): the weighted determinant's with zero weights, its bound as there with
        // the permanent bounded by 72 * mx * my * mz * m^2.
        if bound > 1e-200 {
            let dd = lifted_det_weighted_dd(p, &[0.0; 5]);
            let bound_dd = 40.0 * 8.0 * EPS * EPS * 72.0 * (mx * my * mz) * (m * m);
            if dd > bound_dd || dd < -bound_dd {
                return dd;
            }
        }
    }
    insphere_exact(p)
}

/// Shewchuk's insphere determinant, exact in sign (its magnitude is scaled by `2^5k` when
/// the points were rescaled to avoid underflow or overflow).
#[cold]
#[inline(never)]
fn insphere_exact(p: &[DVec3; 5]) -> f64 {
    let q = match exact_plan(p, &[]) {
        Exact::Integers => return lifted_det_integers(p, &[0.0; 5]).as_i32() as f64,
        Exact::Expansions(k) => p.map(|x| ldexp3(x, k)),
    };
    robust::insphere(c3(q[0]), c3(q[1]), c3(q[2]), c3(q[3]), c3(q[4]))
}

/// The unperturbed conflict test for weighted points: `Some(in conflict)`, or `None` on an
/// exact tie (then call [`conflict_sos`]).
#[inline]
pub fn power_conflict_unperturbed(p: &[DVec3; 5], w: &[f64; 5]) -> Option<bool> {
    debug_assert_eq!(orient3d(p[0], p[1], p[2], p[3]), Sign::Positive);
    match lifted_det(p, w) {
        Sign::Negative => Some(true),
        Sign::Positive => Some(false),
        Sign::Zero => None,
    }
}

/// The perturbed conflict test, for the tie case of the unperturbed tests (it also works
/// without a tie, only slower).
#[cold]
pub fn conflict_sos(p: &[DVec3; 5], w: &[f64; 5], rank: &[u32; 5]) -> bool {
    lifted_det_sos(p, w, rank) == Sign::Negative
}

/// Unperturbed version of [`power_conflict`] for diagnostics: `Zero` on the sphere,
/// `Positive` strictly inside, `Negative` strictly outside.
pub fn power_side_exact(p: &[DVec3; 5], w: &[f64; 5]) -> Sign {
    let o = orient3d(p[0], p[1], p[2], p[3]);
    let s = lifted_det(p, w);
    Sign::from_i32(-(s.as_i32() * o.as_i32()))
}

/// A point off the plane of `a, b, c` (not coplanar, checked exactly).
fn off_plane_point(a: DVec3, b: DVec3, c: DVec3) -> DVec3 {
    let n = (b - a).cross(c - a);
    let len = n.length();
    let scale = (b - a).length().max((c - a).length()).max((c - b).length());
    let unit = if len > 0.0 && len.is_finite() { n / len } else { DVec3::Z };
    for k in 1..=8 {
        let q = a + unit * (scale * k as f64);
        if orient3d(a, b, c, q) != Sign::Zero {
            return q;
        }
    }
    for dir in [DVec3::X, DVec3::Y, DVec3::Z] {
        let q = a + dir * scale.max(1.0);
        if orient3d(a, b, c, q) != Sign::Zero {
            return q;
        }
    }
    unreachable!("three non-collinear points have an off-plane point")
}

/// Is the weighted point `p[inf]`... the conflict test of an infinite cell.
///
/// `cell` holds the four positions of an infinite cell with `pos[inf]` ignored (the infinite
/// vertex); the query `(q, wq, rq)` is in conflict when it lies strictly beyond the hull facet
/// (the cell with `q` in place of the infinite vertex is positively oriented), or exactly on
/// its plane and inside the (perturbed) circumcircle (orthocircle) of the facet.
pub fn hull_conflict(
    pos: &[DVec3; 4],
    w: &[f64; 4],
    rank: &[u32; 4],
    inf: usize,
    q: DVec3,
    wq: f64,
    rq: u32,
) -> bool {
    let mut t = *pos;
    t[inf] = q;
    match orient3d(t[0], t[1], t[2], t[3]) {
        Sign::Positive => true,
        Sign::Negative => false,
        Sign::Zero => {
            let f: Vec<DVec3> = (0..4).filter(|&i| i != inf).map(|i| pos[i]).collect();
            let off = off_plane_point(f[0], f[1], f[2]);
            let mut cell = *pos;
            cell[inf] = off;
            let v = orient3d(cell[0], cell[1], cell[2], cell[3]);
            let p5 = [cell[0], cell[1], cell[2], cell[3], q];
            let mut w5 = [w[0], w[1], w[2], w[3], wq];
            w5[inf] = 0.0;
            let mut r5 = [rank[0], rank[1], rank[2], rank[3], rq];
            // The auxiliary point's cofactor is orient3d(facet, q) = 0: its rank never decides.
            r5[inf] = u32::MAX;
            let s = lifted_det_sos(&p5, &w5, &r5);
            s != Sign::Zero && s.as_i32() == -v.as_i32()
        }
    }
}

#[cfg(test)]
mod tests;
