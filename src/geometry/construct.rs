//! Approximate constructions: circumcenters, orthocenters, volumes, angles.
//!
//! These are computed in plain `f64` and are never used to make a topological decision
//! (that is [`super::predicates`]' job). They are accurate to a few ulps on well-shaped
//! elements and degrade gracefully on slivers.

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

    #[test]
    fn regular_tetrahedron_angles() {
        let a = DVec3::new(1.0, 1.0, 1.0);
        let b = DVec3::new(1.0, -1.0, -1.0);
        let c = DVec3::new(-1.0, 1.0, -1.0);
        let d = DVec3::new(-1.0, -1.0, 1.0);
        for x in dihedral_angles_deg(a, b, c, d) {
            assert!((x - 70.528779365509308).abs() < 1e-9, "{x}");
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
