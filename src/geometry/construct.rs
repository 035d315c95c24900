//! Approximate constructions: circumcenters, orthocenters, volumes, angles.
//!
//! These are computed in plain `f64` and are never used to make a topological decision
//! (that is [`super::predicates`]' job). They are accurate to a few ulps on well-shaped
//! elements and degrade gracefully on slivers, except [`orthocenter_robust`], which is
//! accurate on every cell or says that it cannot be (a flat cell).

use super::expansion::{Dd, Expansion};
use super::predicates::{ldexp, rescale_exponent};
use glam::DVec3;

/// Signed volume of the tetrahedron `abcd` (positive for the orientation of
/// [`super::predicates::orient3d`]).
#[inline]
pub fn tet_volume(a: DVec3, b: DVec3, c: DVec3, d: DVec3) -> f64 {
    (b - a).dot((c - a).cross(d - a)) / 6.0
}

/// Circumcenter of the tetrahedron `abcd`; `None` when it is (numerically) flat.
#[inline]
pub fn circumcenter(a: DVec3, b: DVec3, c: DVec3, d: DVec3) -> Option<DVec3> {
    orthocenter(a, 0.0, b, 0.0, c, 0.0, d, 0.0)
}

/// Weighted circumcenter (orthocenter) of four weighted points: the point with equal power
/// distance `|x - p|^2 - w` to all four. `None` when the tetrahedron is (numerically) flat.
#[allow(clippy::too_many_arguments)]
#[inline]
pub fn orthocenter(
    a: DVec3,
    wa: f64,
    b: DVec3,
    wb: f64,
    c: DVec3,
    wc: f64,
    d: DVec3,
    wd: f64,
) -> Option<DVec3> {
    // Solve 2 (p_i - a) . x' = |p_i - a|^2 - (w_i - w_a) for x' = x - a.
    let (ba, ca, da) = (b - a, c - a, d - a);
    let rb = ba.length_squared() - (wb - wa);
    let rc = ca.length_squared() - (wc - wa);
    let rd = da.length_squared() - (wd - wa);
    let cd = ca.cross(da);
    let db = da.cross(ba);
    let bc = ba.cross(ca);
    let det = ba.dot(cd);
    if det == 0.0 || !det.is_finite() {
        return None;
    }
    let x = (cd * rb + db * rc + bc * rd) / (2.0 * det);
    let p = a + x;
    if p.is_finite() {
        Some(p)
    } else {
        None
    }
}

/// A center computed by [`orthocenter_robust`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Center {
    /// The center, with a bounded error (see [`orthocenter_robust`]).
    Known(DVec3),
    /// There is no center (the cell is exactly flat) or it lies beyond the range of doubles:
    /// a caller must treat it as unknown (never, for instance, as outside the domain).
    Unknown,
}

impl Center {
    /// The point, if known.
    pub fn point(self) -> Option<DVec3> {
        match self {
            Center::Known(p) => Some(p),
            Center::Unknown => None,
        }
    }
}

/// The relative accuracy [`orthocenter_robust`] guarantees: each coordinate of the center
/// is within `ROBUST_CENTER_TOLERANCE * |center - a|_inf` of the exact one (plus the rounding
/// of the final `a + offset`, half an ulp of the coordinate).
pub const ROBUST_CENTER_TOLERANCE: f64 = 1.0 / (1u64 << 40) as f64;

/// Orthocenter (weighted circumcenter) of four weighted points, accurate on every cell, or
/// [`Center::Unknown`] when none exists.
///
/// A filtered construction: the plain floating-point formula of [`orthocenter`] first, with a
/// bound on its rounding error (Higham's `gamma_n` times the permanents of the numerator
/// and the determinant); when the bound does not guarantee [`ROBUST_CENTER_TOLERANCE`]
/// (nearly flat cells: the determinant cancels), the numerator and the determinant are
/// computed exactly in expansion arithmetic (Shewchuk), rescaled by a power of two when the
/// coordinates are far from 1 (no underflow or overflow), and divided once, which puts each
/// coordinate of the offset from `a` within a few ulps. A determinant that is exactly zero
/// is a flat cell: [`Center::Unknown`], as is a center beyond the range of doubles. The
/// same inputs give the same result natively and in WebAssembly (no fused multiply-add, no
/// rounding-mode change). The exact path allocates; it runs only for nearly flat cells.
///
/// Preconditions: finite inputs.
#[allow(clippy::too_many_arguments)]
pub fn orthocenter_robust(a: DVec3, wa: f64, b: DVec3, wb: f64, c: DVec3, wc: f64, d: DVec3, wd: f64) -> Center {
    if let Some(p) = orthocenter_filtered(a, wa, b, wb, c, wc, d, wd) {
        return Center::Known(p);
    }
    if let Some(p) = orthocenter_double_double(a, wa, b, wb, c, wc, d, wd) {
        return Center::Known(p);
    }
    orthocenter_exact(a, wa, b, wb, c, wc, d, wd)
}

/// The orthocenter in double-double arithmetic when its error bound guarantees the
/// tolerance: the second stage for nearly flat cells (common on the planar faces of CAD
/// parts), whose determinant cancels beyond what doubles resolve but rarely beyond twice
/// that. Allocates nothing (the exact stage does).
///
/// Error bound: the differences are exact; every other operation is a double-double sum or
/// product, whose absolute error is at most `E = 8 u^2` times the sum or product of its
/// operands' magnitudes (`u = 2^-53`), so an expression of depth `k` errs by at most about
/// `k E` times its permanent (the same expression on magnitudes). Depths: 6 for the
/// determinant, 10 for the numerators; the bounds below take 16 and 24 (the permanents,
/// computed in doubles, err by far less than the margin).
#[allow(clippy::too_many_arguments)]
#[inline(never)]
fn orthocenter_double_double(a: DVec3, wa: f64, b: DVec3, wb: f64, c: DVec3, wc: f64, d: DVec3, wd: f64) -> Option<DVec3> {
    const U: f64 = f64::EPSILON / 2.0;
    const E: f64 = 8.0 * U * U;
    let dv = |p: DVec3| [Dd::diff(p.x, a.x), Dd::diff(p.y, a.y), Dd::diff(p.z, a.z)];
    let (u, v, t) = (dv(b), dv(c), dv(d));
    let (du, dvw, dt) = (Dd::diff(wb, wa), Dd::diff(wc, wa), Dd::diff(wd, wa));
    let sq = |p: &[Dd; 3]| p[0].mul(p[0]).add(p[1].mul(p[1])).add(p[2].mul(p[2]));
    let (ru, rv, rt) = (sq(&u).sub(du), sq(&v).sub(dvw), sq(&t).sub(dt));
    let cross = |p: &[Dd; 3], q: &[Dd; 3]| {
        [p[1].mul(q[2]).sub(p[2].mul(q[1])), p[2].mul(q[0]).sub(p[0].mul(q[2])), p[0].mul(q[1]).sub(p[1].mul(q[0]))]
    };
    let (vt, tu, uv) = (cross(&v, &t), cross(&t, &u), cross(&u, &v));
    let det = u[0].mul(vt[0]).add(u[1].mul(vt[1])).add(u[2].mul(vt[2]));
    let n = [0, 1, 2].map(|i| vt[i].mul(ru).add(tu[i].mul(rv)).add(uv[i].mul(rt)));
    // Permanents in doubles.
    let (ua, va, ta) = ((b - a).abs(), (c - a).abs(), (d - a).abs());
    let pcross = |p: DVec3, q: DVec3| DVec3::new(p.y * q.z + p.z * q.y, p.z * q.x + p.x * q.z, p.x * q.y + p.y * q.x);
    let (vtp, tup, uvp) = (pcross(va, ta), pcross(ta, ua), pcross(ua, va));
    let pr = |p: DVec3, w: f64| p.length_squared() + w.abs();
    let np = vtp * pr(ua, wb - wa) + tup * pr(va, wc - wa) + uvp * pr(ta, wd - wa);
    let detp = ua.dot(vtp);
    let e_det = 16.0 * E * detp;
    let e_n = np * (24.0 * E);
    let ad = det.value().abs();
    // As in the first stage: magnitudes where the error model holds (no underflow of the
    // low parts, no overflow in degree 4); the exact stage rescales the others.
    let scale = super::fmax(super::fmax(ua.max_element(), va.max_element()), ta.max_element());
    let usable = ad > 4.0 * e_det && scale > 1e-60 && scale < 1e60 && np.max_element() < 1e280;
    if !usable {
        return None;
    }
    let det2 = 2.0 * det.value();
    let q = DVec3::new(n[0].value(), n[1].value(), n[2].value()) / det2;
    let qmax = q.abs().max_element();
    if !qmax.is_finite() {
        return None;
    }
    // With q = n / 2 det and x = N / 2 D: q - x = q (D - det) / D + (n - N) / 2 D, so
    // |q_i - x_i| <= (|q_i| e_det + e_n_i / 2) / (|det| - e_det) + 3 u |q_i| (the roundings
    // of the two values and of the division).
    let err = (q.abs() * e_det + e_n * 0.5) / (ad - e_det) + q.abs() * (3.0 * U);
    if err.max_element() <= 0.5 * ROBUST_CENTER_TOLERANCE * qmax {
        Some(a + q)
    } else {
        None
    }
}

/// [`orthocenter_robust`] with zero weights: the circumcenter.
pub fn circumcenter_robust(a: DVec3, b: DVec3, c: DVec3, d: DVec3) -> Center {
    orthocenter_robust(a, 0.0, b, 0.0, c, 0.0, d, 0.0)
}

/// The floating-point orthocenter when its error bound guarantees the tolerance.
#[allow(clippy::too_many_arguments)]
#[inline]
fn orthocenter_filtered(a: DVec3, wa: f64, b: DVec3, wb: f64, c: DVec3, wc: f64, d: DVec3, wd: f64) -> Option<DVec3> {
    const U: f64 = f64::EPSILON / 2.0;
    let (u, v, t) = (b - a, c - a, d - a);
    let (du, dv, dt) = (wb - wa, wc - wa, wd - wa);
    let ru = u.length_squared() - du;
    let rv = v.length_squared() - dv;
    let rt = t.length_squared() - dt;
    let vt = v.cross(t);
    let tu = t.cross(u);
    let uv = u.cross(v);
    let det2 = 2.0 * u.dot(vt);
    let n = vt * ru + tu * rv + uv * rt;
    // Permanents: the same formulas on absolute values, sums for differences.
    let (ua, va, ta) = (u.abs(), v.abs(), t.abs());
    let pcross = |p: DVec3, q: DVec3| DVec3::new(p.y * q.z + p.z * q.y, p.z * q.x + p.x * q.z, p.x * q.y + p.y * q.x);
    let (vtp, tup, uvp) = (pcross(va, ta), pcross(ta, ua), pcross(ua, va));
    let pr = |p: DVec3, w: f64| p.length_squared() + w.abs();
    let np = vtp * pr(u, du) + tup * pr(v, dv) + uvp * pr(t, dt);
    let detp = 2.0 * ua.dot(vtp);
    // Depth (with the rounding of the differences): at most 8 for the determinant, 12 for
    // the numerator; gamma_n < 1.01 n u, and the permanents' own rounding is covered by the
    // margin of 16 and 24.
    let e_det = 16.0 * U * detp;
    let e_n = np * (24.0 * U);
    let ad = det2.abs();
    // Differences far from 1 may underflow (the bounds assume relative errors) or overflow
    // in degree 4: the exact path rescales them.
    let scale = super::fmax(super::fmax(ua.max_element(), va.max_element()), ta.max_element());
    // (Written so that a NaN anywhere fails the test.)
    let usable = ad > 4.0 * e_det && scale > 1e-60 && scale < 1e60 && np.max_element() < 1e280;
    if !usable {
        return None;
    }
    let q = n / det2;
    let qmax = q.abs().max_element();
    if !qmax.is_finite() {
        return None;
    }
    // |q_i - x_i| <= (e_n_i + |q_i| e_det) / (|det2| - e_det) + u |q_i|.
    let err = (e_n + q.abs() * e_det) / (ad - e_det) + q.abs() * U;
    if err.max_element() <= 0.5 * ROBUST_CENTER_TOLERANCE * qmax {
        Some(a + q)
    } else {
        None
    }
}

/// The exact path of [`orthocenter_robust`].
#[allow(clippy::too_many_arguments)]
#[cold]
#[inline(never)]
fn orthocenter_exact(a: DVec3, wa: f64, b: DVec3, wb: f64, c: DVec3, wc: f64, d: DVec3, wd: f64) -> Center {
    let pts = [a, b, c, d];
    let ws = [wa, wb, wc, wd];
    let m = pts.iter().fold(0.0, |m, p| super::fmax(m, p.abs().max_element()));
    let mw = ws.iter().fold(0.0, |m, w| super::fmax(m, w.abs()));
    let k = rescale_exponent(super::fmax(m, mw.sqrt())).unwrap_or(0);
    let sp = |p: DVec3| DVec3::new(ldexp(p.x, k), ldexp(p.y, k), ldexp(p.z, k));
    let (pts, ws) = if k != 0 { (pts.map(sp), ws.map(|w| ldexp(w, 2 * k))) } else { (pts, ws) };
    let a = pts[0];
    let comp = |p: DVec3, i: usize| [p.x, p.y, p.z][i];
    // Exact differences from a, per point and axis.
    let e: Vec<[Expansion; 3]> = (1..4).map(|j| [0, 1, 2].map(|i| Expansion::diff(comp(pts[j], i), comp(a, i)))).collect();
    let r: Vec<Expansion> = (0..3)
        .map(|j| {
            let [x, y, z] = &e[j];
            x.mul(x).add(&y.mul(y)).add(&z.mul(z)).sub(&Expansion::diff(ws[j + 1], ws[0]))
        })
        .collect();
    let cross = |p: &[Expansion; 3], q: &[Expansion; 3]| -> [Expansion; 3] {
        [
            p[1].mul(&q[2]).sub(&p[2].mul(&q[1])),
            p[2].mul(&q[0]).sub(&p[0].mul(&q[2])),
            p[0].mul(&q[1]).sub(&p[1].mul(&q[0])),
        ]
    };
    let (u, v, t) = (&e[0], &e[1], &e[2]);
    let vt = cross(v, t);
    let tu = cross(t, u);
    let uv = cross(u, v);
    let det = u[0].mul(&vt[0]).add(&u[1].mul(&vt[1])).add(&u[2].mul(&vt[2]));
    if det.sign() == 0 {
        return Center::Unknown;
    }
    let det2 = 2.0 * det.estimate();
    let off = [0, 1, 2].map(|i| vt[i].mul(&r[0]).add(&tu[i].mul(&r[1])).add(&uv[i].mul(&r[2])).estimate() / det2);
    let p = DVec3::new(a.x + off[0], a.y + off[1], a.z + off[2]);
    let p = if k != 0 { DVec3::new(ldexp(p.x, -k), ldexp(p.y, -k), ldexp(p.z, -k)) } else { p };
    if p.is_finite() {
        Center::Known(p)
    } else {
        Center::Unknown
    }
}

/// [`orthocenter`] where it is accurate, [`orthocenter_robust`] elsewhere: the plain formula
/// is used when the cell's determinant is not small against its permanent (the same sum on
/// absolute values: a volume not small against the edges), which keeps the center's error
/// within about 1e-9 of its distance to `a`; nearly flat cells take the robust construction
/// (error-bounded filter, exact fallback). `None` only for an exactly flat cell (or one whose
/// center is beyond the range of doubles).
#[allow(clippy::too_many_arguments)]
#[inline]
pub fn orthocenter_checked(a: DVec3, wa: f64, b: DVec3, wb: f64, c: DVec3, wc: f64, d: DVec3, wd: f64) -> Option<DVec3> {
    let (ba, ca, da) = (b - a, c - a, d - a);
    let cd = ca.cross(da);
    let det = ba.dot(cd);
    let (ua, va, ta) = (ba.abs(), ca.abs(), da.abs());
    let detp = ua.x * (va.y * ta.z + va.z * ta.y) + ua.y * (va.z * ta.x + va.x * ta.z) + ua.z * (va.x * ta.y + va.y * ta.x);
    if det.abs() > 1e-6 * detp {
        let rb = ba.length_squared() - (wb - wa);
        let rc = ca.length_squared() - (wc - wa);
        let rd = da.length_squared() - (wd - wa);
        let db = da.cross(ba);
        let bc = ba.cross(ca);
        let x = (cd * rb + db * rc + bc * rd) / (2.0 * det);
        let p = a + x;
        if p.is_finite() {
            return Some(p);
        }
    }
    orthocenter_robust(a, wa, b, wb, c, wc, d, wd).point()
}

/// Circumcenter of the triangle `abc` in 3D (in its plane); `None` when degenerate.
#[inline]
pub fn triangle_circumcenter(a: DVec3, b: DVec3, c: DVec3) -> Option<DVec3> {
    triangle_orthocenter(a, 0.0, b, 0.0, c, 0.0)
}

/// Weighted circumcenter of a triangle of weighted points, in the triangle's plane.
#[inline]
pub fn triangle_orthocenter(a: DVec3, wa: f64, b: DVec3, wb: f64, c: DVec3, wc: f64) -> Option<DVec3> {
    let (u, v) = (b - a, c - a);
    let n = u.cross(v);
    let nn = n.length_squared();
    if nn == 0.0 || !nn.is_finite() {
        return None;
    }
    let ru = u.length_squared() - (wb - wa);
    let rv = v.length_squared() - (wc - wa);
    let x = (n.cross(u) * rv + v.cross(n) * ru) / (2.0 * nn);
    let p = a + x;
    if p.is_finite() {
        Some(p)
    } else {
        None
    }
}

/// Unit normal of the triangle `abc` (right-hand rule), or zero if degenerate.
#[inline]
pub fn triangle_normal(a: DVec3, b: DVec3, c: DVec3) -> DVec3 {
    (b - a).cross(c - a).normalize_or_zero()
}

/// The three angles of triangle `abc` in degrees (at a, b, c).
pub fn triangle_angles_deg(a: DVec3, b: DVec3, c: DVec3) -> [f64; 3] {
    let ang = |p: DVec3, q: DVec3, r: DVec3| -> f64 {
        let u = q - p;
        let v = r - p;
        let cr = u.cross(v).length();
        cr.atan2(u.dot(v)).to_degrees()
    };
    [ang(a, b, c), ang(b, c, a), ang(c, a, b)]
}

/// The smallest angle of triangle `abc` in degrees.
#[inline]
pub fn triangle_min_angle_deg(a: DVec3, b: DVec3, c: DVec3) -> f64 {
    let t = triangle_angles_deg(a, b, c);
    t[0].min(t[1]).min(t[2])
}

/// The six dihedral angles of tetrahedron `abcd` in degrees, at edges
/// ab, ac, ad, bc, bd, cd.
pub fn dihedral_angles_deg(a: DVec3, b: DVec3, c: DVec3, d: DVec3) -> [f64; 6] {
    // The dihedral angle at edge (p, q) between faces (p, q, r) and (p, q, s).
    let dih = |p: DVec3, q: DVec3, r: DVec3, s: DVec3| -> f64 {
        let e = q - p;
        let n1 = e.cross(r - p);
        let n2 = e.cross(s - p);
        n1.cross(n2).length().atan2(n1.dot(n2)).to_degrees()
    };
    [
        dih(a, b, c, d),
        dih(a, c, b, d),
        dih(a, d, b, c),
        dih(b, c, a, d),
        dih(b, d, a, c),
        dih(c, d, a, b),
    ]
}

/// Circumradius over shortest edge of tetrahedron `abcd`; infinite if flat.
pub fn radius_edge_ratio(a: DVec3, b: DVec3, c: DVec3, d: DVec3) -> f64 {
    let Some(cc) = circumcenter(a, b, c, d) else {
        return f64::INFINITY;
    };
    let r = (cc - a).length();
    let e = [
        (a - b).length_squared(),
        (a - c).length_squared(),
        (a - d).length_squared(),
        (b - c).length_squared(),
        (b - d).length_squared(),
        (c - d).length_squared(),
    ];
    let m = e.iter().cloned().fold(f64::INFINITY, super::fmin).sqrt();
    r / m
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn circumcenter_is_equidistant() {
        let a = DVec3::new(0.1, 0.2, 0.3);
        let b = DVec3::new(1.0, 0.1, -0.2);
        let c = DVec3::new(0.3, 1.1, 0.0);
        let d = DVec3::new(0.2, 0.4, 0.9);
        let o = circumcenter(a, b, c, d).unwrap();
        let r = (o - a).length();
        for p in [b, c, d] {
            assert!(((o - p).length() - r).abs() < 1e-12);
        }
        let t = triangle_circumcenter(a, b, c).unwrap();
        let rt = (t - a).length();
        assert!(((t - b).length() - rt).abs() < 1e-12);
        assert!(((t - c).length() - rt).abs() < 1e-12);
        assert!((t - a).dot((b - a).cross(c - a)).abs() < 1e-12);
    }

    #[test]
    fn orthocenter_has_equal_power() {
        let a = DVec3::new(0.0, 0.0, 0.0);
        let b = DVec3::new(1.0, 0.0, 0.0);
        let c = DVec3::new(0.0, 1.0, 0.0);
        let d = DVec3::new(0.0, 0.0, 1.0);
        let w = [0.1, 0.02, 0.3, 0.05];
        let o = orthocenter(a, w[0], b, w[1], c, w[2], d, w[3]).unwrap();
        let pw = |p: DVec3, wp: f64| (o - p).length_squared() - wp;
        let p0 = pw(a, w[0]);
        for (p, wp) in [(b, w[1]), (c, w[2]), (d, w[3])] {
            assert!((pw(p, wp) - p0).abs() < 1e-12);
        }
    }

    // ----- orthocenter_robust against exact integer arithmetic -----

    struct Lcg(u64);
    impl Lcg {
        fn int(&mut self, lo: i64, hi: i64) -> i64 {
            self.0 = self.0.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            lo + ((self.0 >> 33) % (hi - lo + 1) as u64) as i64
        }
    }

    type I3 = [i128; 3];
    fn sub3(p: I3, q: I3) -> I3 {
        [p[0] - q[0], p[1] - q[1], p[2] - q[2]]
    }
    fn cross3(p: I3, q: I3) -> I3 {
        [p[1] * q[2] - p[2] * q[1], p[2] * q[0] - p[0] * q[2], p[0] * q[1] - p[1] * q[0]]
    }
    fn dot3(p: I3, q: I3) -> i128 {
        p[0] * q[0] + p[1] * q[1] + p[2] * q[2]
    }
    /// (g, s, t) with s a + t b = g = gcd(a, b) >= 0.
    fn egcd(a: i128, b: i128) -> (i128, i128, i128) {
        if b == 0 {
            return if a < 0 { (-a, -1, 0) } else { (a, 1, 0) };
        }
        let (g, s, t) = egcd(b, a.rem_euclid(b));
        (g, t, s - a.div_euclid(b) * t)
    }

    /// A cell a, b, c, d of integer points (|coordinates| <= 2^20, so that products do not
    /// fit a double's mantissa) whose determinant is the smallest non-zero one the lattice
    /// allows (height ~ 1 / |normal|: as flat as integer coordinates of that size can be),
    /// or exactly zero with `flat`.
    fn flat_cell(r: &mut Lcg, flat: bool) -> [I3; 4] {
        const L: i64 = 1 << 19;
        loop {
            let p = |r: &mut Lcg| [0, 1, 2].map(|_| r.int(-L, L) as i128);
            let (a, b, c) = (p(r), p(r), p(r));
            let (u, v) = (sub3(b, a), sub3(c, a));
            let n = cross3(u, v);
            if n == [0, 0, 0] {
                continue;
            }
            // x with n . x = gcd(n) (0 when flat), then reduced by the plane's lattice u, v
            // (in steps: the first solution is huge, and the coefficients are estimated in
            // doubles).
            let mut x: I3 = if flat {
                [0, 0, 0]
            } else {
                let (g1, s1, t1) = egcd(n[0], n[1]);
                let (_, s2, t2) = egcd(g1, n[2]);
                [s2 * s1, s2 * t1, t2]
            };
            let fl = |q: I3| [q[0] as f64, q[1] as f64, q[2] as f64];
            let dotf = |p: [f64; 3], q: [f64; 3]| p[0] * q[0] + p[1] * q[1] + p[2] * q[2];
            let (uf, vf) = (fl(u), fl(v));
            let (uu, uv, vv) = (dotf(uf, uf), dotf(uf, vf), dotf(vf, vf));
            for _ in 0..4 {
                let xf = fl(x);
                let (xu, xv) = (dotf(xf, uf), dotf(xf, vf));
                let den = uu * vv - uv * uv;
                let al = ((xu * vv - xv * uv) / den).round() as i128;
                let be = ((xv * uu - xu * uv) / den).round() as i128;
                x = [0, 1, 2].map(|i| x[i] - al * u[i] - be * v[i]);
            }
            let (al, be) = (r.int(0, 1) as i128, r.int(0, 1) as i128);
            let d = [0, 1, 2].map(|i| a[i] + x[i] + al * u[i] + be * v[i]);
            if d.iter().all(|&z| z.abs() <= 1 << 20) {
                return [a, b, c, d];
            }
        }
    }

    /// The exact offset center - a as (numerator per axis, denominator 2 det).
    fn exact_offset(p: &[I3; 4], w: &[i128; 4]) -> (I3, i128) {
        let (u, v, t) = (sub3(p[1], p[0]), sub3(p[2], p[0]), sub3(p[3], p[0]));
        let r = [dot3(u, u) - (w[1] - w[0]), dot3(v, v) - (w[2] - w[0]), dot3(t, t) - (w[3] - w[0])];
        let (vt, tu, uv) = (cross3(v, t), cross3(t, u), cross3(u, v));
        let n = [0, 1, 2].map(|i| vt[i] * r[0] + tu[i] * r[1] + uv[i] * r[2]);
        (n, 2 * dot3(u, vt))
    }

    /// n / d in f64, to within an ulp or so: quotient and remainder in integers.
    fn ratio(n: i128, d: i128) -> f64 {
        let q = n.div_euclid(d);
        let rem = n.rem_euclid(d);
        q as f64 + rem as f64 / d as f64
    }

    fn f(p: I3, scale: f64) -> DVec3 {
        DVec3::new(p[0] as f64, p[1] as f64, p[2] as f64) * scale
    }

    /// The exact center of a non-flat cell scaled by `scale` (weights by its square), per
    /// axis with its tolerance: `ROBUST_CENTER_TOLERANCE`, the final rounding of a + offset,
    /// and the reference's own error.
    fn exact_center(p: &[I3; 4], w: &[i128; 4], scale: f64) -> [(f64, f64); 3] {
        let (n, d2) = exact_offset(p, w);
        let x = n.map(|ni| ratio(ni, d2) * scale);
        let xmax = x.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        let a = f(p[0], scale);
        [0, 1, 2].map(|i| {
            let want = a[i] + x[i];
            (want, ROBUST_CENTER_TOLERANCE * xmax + 2.0 * f64::EPSILON * (want.abs() + xmax))
        })
    }

    /// Checks the robust center of a cell (scaled by a power of two `scale`, weights by its
    /// square) against the exact one; returns whether the plain formula was off by more than
    /// the tolerance.
    fn check_center(p: &[I3; 4], w: &[i128; 4], scale: f64) -> bool {
        let pts = p.map(|q| f(q, scale));
        let ws = w.map(|x| x as f64 * scale * scale);
        let got = orthocenter_robust(pts[0], ws[0], pts[1], ws[1], pts[2], ws[2], pts[3], ws[3]);
        let naive = orthocenter(pts[0], ws[0], pts[1], ws[1], pts[2], ws[2], pts[3], ws[3]);
        if exact_offset(p, w).1 == 0 {
            assert_eq!(got, Center::Unknown, "flat cell {p:?}");
            return false;
        }
        let Center::Known(c) = got else { panic!("cell {p:?} has a center, got Unknown") };
        let mut naive_bad = naive.is_none();
        for (i, (want, tol)) in exact_center(p, w, scale).into_iter().enumerate() {
            assert!((c[i] - want).abs() <= tol, "cell {p:?} w {w:?} scale {scale:e}: axis {i}: {} vs {want} (tolerance {tol:e})", c[i]);
            if let Some(nv) = naive {
                // NaN-aware: a NaN coordinate is bad.
                #[allow(clippy::neg_cmp_op_on_partial_ord)]
                let bad = !((nv[i] - want).abs() <= tol);
                naive_bad |= bad;
            }
        }
        naive_bad
    }

    #[test]
    fn robust_orthocenter_is_exact_on_nearly_flat_cells() {
        let mut r = Lcg(7);
        let mut naive_bad = 0;
        for k in 0..3000 {
            let p = flat_cell(&mut r, false);
            let w = if k % 2 == 0 { [0; 4] } else { [0, 1, 2, 3].map(|_| r.int(0, 1 << 40) as i128) };
            naive_bad += check_center(&p, &w, 1.0) as usize;
        }
        // The cells are hard: the plain formula misses the tolerance on most of them.
        assert!(naive_bad > 1500, "the plain formula failed on only {naive_bad} of 3000 cells");
    }

    #[test]
    fn the_double_double_stage_is_within_tolerance_where_it_answers() {
        let mut r = Lcg(19);
        let mut answered = 0;
        for k in 0..3000 {
            let p = flat_cell(&mut r, false);
            let w = if k % 2 == 0 { [0; 4] } else { [0, 1, 2, 3].map(|_| r.int(0, 1 << 40) as i128) };
            let scale = [1.0, 2f64.powi(-30), 2f64.powi(25)][k % 3];
            let pts = p.map(|q| f(q, scale));
            let ws = w.map(|x| x as f64 * scale * scale);
            let Some(c) = orthocenter_double_double(pts[0], ws[0], pts[1], ws[1], pts[2], ws[2], pts[3], ws[3]) else {
                continue;
            };
            answered += 1;
            for (i, (want, tol)) in exact_center(&p, &w, scale).into_iter().enumerate() {
                assert!((c[i] - want).abs() <= tol, "cell {p:?} w {w:?}: axis {i}: {} vs {want}", c[i]);
            }
        }
        // The cells are as flat as their integer coordinates allow: doubles fail on most of
        // them (the test above), double-doubles must settle most.
        assert!(answered > 2000, "the double-double stage answered only {answered} of 3000");
    }

    #[test]
    fn robust_orthocenter_of_flat_cells_is_unknown() {
        let mut r = Lcg(11);
        for _ in 0..500 {
            let p = flat_cell(&mut r, true);
            check_center(&p, &[0; 4], 1.0);
            let pts = p.map(|q| f(q, 1.0));
            assert_eq!(circumcenter_robust(pts[0], pts[1], pts[2], pts[3]), Center::Unknown);
        }
        // Four equal points, and collinear points.
        let o = DVec3::new(0.25, -3.0, 1e10);
        assert_eq!(circumcenter_robust(o, o, o, o), Center::Unknown);
        assert_eq!(circumcenter_robust(o, o + DVec3::X, o + 2.0 * DVec3::X, o + 3.0 * DVec3::X), Center::Unknown);
    }

    #[test]
    fn robust_orthocenter_on_ordinary_cells_and_extreme_scales() {
        let mut r = Lcg(3);
        for k in 0..3000 {
            let p = if k % 3 == 0 {
                flat_cell(&mut r, false)
            } else {
                let q = |r: &mut Lcg| [0, 1, 2].map(|_| r.int(-1 << 20, 1 << 20) as i128);
                [q(&mut r), q(&mut r), q(&mut r), q(&mut r)]
            };
            // Exact powers of two from 2^-600 (products underflow) to 2^480 (overflow);
            // weights scale by the square (zero where that would not be a double).
            let e = [-600, -300, -40, 0, 40, 300, 480][k % 7];
            let w = if e < -450 { [0; 4] } else { [0, 1, 2, 3].map(|_| r.int(0, 1 << 40) as i128) };
            check_center(&p, &w, 2f64.powi(e));
        }
    }

    #[test]
    fn regular_tetrahedron_angles() {
        let a = DVec3::new(1.0, 1.0, 1.0);
        let b = DVec3::new(1.0, -1.0, -1.0);
        let c = DVec3::new(-1.0, 1.0, -1.0);
        let d = DVec3::new(-1.0, -1.0, 1.0);
        for x in dihedral_angles_deg(a, b, c, d) {
            assert!((x - 70.52877936550931).abs() < 1e-9, "{x}");
        }
        for x in triangle_angles_deg(a, b, c) {
            assert!((x - 60.0).abs() < 1e-9);
        }
        assert!((radius_edge_ratio(a, b, c, d) - (6.0f64).sqrt() / 4.0).abs() < 1e-12);
        // Right angle at the corner of the unit tet: dihedral along edge ab (x axis) is 90.
        let o = DVec3::ZERO;
        let dd = dihedral_angles_deg(o, DVec3::X, DVec3::Y, DVec3::Z);
        assert!((dd[0] - 90.0).abs() < 1e-9);
    }
}
