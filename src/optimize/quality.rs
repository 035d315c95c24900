//! Cell quality for the optimizers: the cosine of a tetrahedron's smallest dihedral angle.
//!
//! The optimizers compare qualities millions of times and must decide identically natively
//! and in WebAssembly, where `acos`/`atan2` come from different math libraries. The cosine of
//! the smallest dihedral angle needs only products, sums, square roots and divisions (all
//! correctly rounded in IEEE arithmetic), and orders tetrahedra exactly as the angle does
//! (larger cosine, smaller angle). Angles in degrees are only computed for reports.

use crate::complex::Complex;
use crate::geometry::DVec3;

/// Cosine of the smallest dihedral angle of the tetrahedron `p` (either orientation): the
/// largest `-n_i . n_j / (|n_i| |n_j|)` over pairs of outward face normals. 1 for a flat or
/// degenerate tetrahedron.
#[inline]
pub fn cos_min_dihedral(p: [DVec3; 4]) -> f64 {
    // Outward area vectors of the four faces (for a positive cell; all four flip together
    // for a negative one, which leaves the products below unchanged).
    let n0 = (p[2] - p[1]).cross(p[3] - p[1]);
    let n1 = (p[3] - p[0]).cross(p[2] - p[0]);
    let n2 = (p[1] - p[0]).cross(p[3] - p[0]);
    let n3 = (p[2] - p[0]).cross(p[1] - p[0]);
    let (l0, l1, l2, l3) = (n0.length_squared(), n1.length_squared(), n2.length_squared(), n3.length_squared());
    if !(l0 > 0.0 && l1 > 0.0 && l2 > 0.0 && l3 > 0.0 && (l0 + l1 + l2 + l3).is_finite()) {
        return 1.0;
    }
    let (r0, r1, r2, r3) = (1.0 / l0.sqrt(), 1.0 / l1.sqrt(), 1.0 / l2.sqrt(), 1.0 / l3.sqrt());
    let c01 = -n0.dot(n1) * (r0 * r1);
    let c02 = -n0.dot(n2) * (r0 * r2);
    let c03 = -n0.dot(n3) * (r0 * r3);
    let c12 = -n1.dot(n2) * (r1 * r2);
    let c13 = -n1.dot(n3) * (r1 * r3);
    let c23 = -n2.dot(n3) * (r2 * r3);
    let m = max(max(max(c01, c02), max(c03, c12)), max(c13, c23));
    if m > 1.0 {
        1.0
    } else {
        m
    }
}

#[inline(always)]
fn max(a: f64, b: f64) -> f64 {
    if a > b {
        a
    } else {
        b
    }
}

/// `cos(deg)` for an angle in degrees in [0, 180], by its Taylor series after reduction to
/// [0, 45] degrees: only arithmetic, so it is the same number natively and in WebAssembly
/// (bounds given in degrees become cosines through it).
pub fn cos_deg(deg: f64) -> f64 {
    let d = deg.clamp(0.0, 180.0);
    if d > 90.0 {
        return -cos_deg(180.0 - d);
    }
    if d > 45.0 {
        return sin_small((90.0 - d) * (std::f64::consts::PI / 180.0));
    }
    cos_small(d * (std::f64::consts::PI / 180.0))
}

/// Taylor series of cos on [0, pi/4] (error below 1e-17).
fn cos_small(x: f64) -> f64 {
    let x2 = x * x;
    let mut term = 1.0;
    let mut sum = 1.0;
    for k in 1..12 {
        term *= -x2 / ((2 * k - 1) as f64 * (2 * k) as f64);
        sum += term;
    }
    sum
}

/// Taylor series of sin on [0, pi/4].
fn sin_small(x: f64) -> f64 {
    let x2 = x * x;
    let mut term = x;
    let mut sum = x;
    for k in 1..12 {
        term *= -x2 / ((2 * k) as f64 * (2 * k + 1) as f64);
        sum += term;
    }
    sum
}

/// The angle in degrees whose cosine is `c` (for reports).
#[inline]
pub fn deg_of_cos(c: f64) -> f64 {
    c.clamp(-1.0, 1.0).acos().to_degrees()
}

/// The four corners of cell `c` of the complex's triangulation (a finite cell).
#[inline]
pub fn cell_points(cx: &Complex, c: u32) -> [DVec3; 4] {
    let tri = cx.triangulation();
    tri.cell_raw(c).map(|v| tri.point(crate::VertexId(v)))
}

/// The dihedral angles of the cells of `Del|Ω` in 10-degree bins (0-10, ..., 170-180), as
/// [`crate::mesh::Quality::dihedral_histogram`] counts them, binned by comparing cosines
/// (no `acos`: cheap enough to take before optimization on a large mesh).
pub fn dihedral_histogram(cx: &Complex) -> [u64; 18] {
    let bounds: Vec<f64> = (1..18).map(|k| cos_deg(10.0 * k as f64)).collect();
    let tri = cx.triangulation();
    let mut h = [0u64; 18];
    for (c, v) in tri.finite_cells() {
        if cx.cell_label(c.0) == 0 {
            continue;
        }
        let p = v.map(|x| tri.point(crate::VertexId(x)));
        for x in cos_dihedrals(p) {
            // The angle is at least 10 k degrees where its cosine is at most cos(10 k).
            let k = bounds.partition_point(|&b| x <= b);
            h[k] += 1;
        }
    }
    h
}

/// The cosines of the six dihedral angles of `p` (all 1 when it is degenerate).
pub fn cos_dihedrals(p: [DVec3; 4]) -> [f64; 6] {
    let n = [
        (p[2] - p[1]).cross(p[3] - p[1]),
        (p[3] - p[0]).cross(p[2] - p[0]),
        (p[1] - p[0]).cross(p[3] - p[0]),
        (p[2] - p[0]).cross(p[1] - p[0]),
    ];
    let l = n.map(|x| x.length_squared());
    if !(l.iter().all(|&x| x > 0.0) && l.iter().sum::<f64>().is_finite()) {
        return [1.0; 6];
    }
    let r = l.map(|x| 1.0 / x.sqrt());
    let c = |i: usize, j: usize| (-n[i].dot(n[j]) * (r[i] * r[j])).clamp(-1.0, 1.0);
    [c(0, 1), c(0, 2), c(0, 3), c(1, 2), c(1, 3), c(2, 3)]
}

/// The largest cosine of the smallest dihedral angle over the cells of `Del|Ω` (-1 without
/// cells): the mesh's smallest angle, as a cosine.
pub fn worst_cos(cx: &Complex) -> f64 {
    let tri = cx.triangulation();
    let mut worst = -1.0f64;
    for (c, v) in tri.finite_cells() {
        if cx.cell_label(c.0) != 0 {
            worst = max(worst, cos_min_dihedral(v.map(|x| tri.point(crate::VertexId(x)))));
        }
    }
    worst
}

/// Statistics of the cells of `Del|Ω`: (cosine of the smallest dihedral angle over all of
/// them, number of dihedral angles below 10 degrees). A complex without cells gives
/// (-1, 0).
pub fn complex_quality(cx: &Complex) -> (f64, u64) {
    let tri = cx.triangulation();
    let mut worst = -1.0f64;
    let mut lt10 = 0u64;
    let c10 = cos_deg(10.0);
    for (c, v) in tri.finite_cells() {
        if cx.cell_label(c.0) == 0 {
            continue;
        }
        let p = v.map(|x| tri.point(crate::VertexId(x)));
        let q = cos_min_dihedral(p);
        worst = max(worst, q);
        if q > c10 {
            for d in crate::geometry::construct::dihedral_angles_deg(p[0], p[1], p[2], p[3]) {
                if d < 10.0 {
                    lt10 += 1;
                }
            }
        }
    }
    (worst, lt10)
}

/// The number of dihedral angles below 10 degrees in tetrahedra that have a protected
/// vertex (a corner or curve vertex, dimension 0 or 1: it carries a protecting ball and no
/// stage moves it or changes its weight), over the tetrahedra `tets` (corners) with the
/// dimension of each vertex `dim` (issue 22's `fixed_slivers`: what the optimizer may not
/// fix because a vertex it cannot move holds it). Angles measured as
/// [`crate::mesh::Quality::measure`] does, so that they are part of its `dihedral_lt_10`.
pub fn fixed_slivers(tets: impl Iterator<Item = ([DVec3; 4], [u8; 4])>) -> u64 {
    let c10 = cos_deg(10.0);
    let mut n = 0;
    for (p, dim) in tets {
        if !dim.iter().any(|&d| d <= crate::complex::DIM_CURVE) || !(cos_min_dihedral(p) > c10 * 0.999) {
            continue;
        }
        for d in crate::geometry::construct::dihedral_angles_deg(p[0], p[1], p[2], p[3]) {
            if d < 10.0 {
                n += 1;
            }
        }
    }
    n
}

/// [`fixed_slivers`] of the cells of `Del|Ω` of a complex.
pub fn complex_fixed_slivers(cx: &Complex) -> u64 {
    let tri = cx.triangulation();
    fixed_slivers(tri.finite_cells().filter(|(c, _)| cx.cell_label(c.0) != 0).map(|(_, v)| {
        (v.map(|x| tri.point(crate::VertexId(x))), v.map(|x| cx.vertex_dimension(x)))
    }))
}

/// [`fixed_slivers`] of an extracted mesh.
pub fn mesh_fixed_slivers(m: &crate::mesh::Mesh) -> u64 {
    let pt = |i: u32| {
        let k = 3 * i as usize;
        DVec3::new(m.positions[k], m.positions[k + 1], m.positions[k + 2])
    };
    fixed_slivers(m.tetrahedra.chunks_exact(4).map(|t| {
        let v = [t[0], t[1], t[2], t[3]];
        (v.map(pt), v.map(|x| m.vertex_dimensions[x as usize]))
    }))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::construct::dihedral_angles_deg;

    #[test]
    fn cosine_matches_the_smallest_dihedral_angle() {
        let mut rng = crate::rng::Rng::new(7);
        for _ in 0..2000 {
            let p = [0; 4].map(|_| DVec3::new(rng.next_f64(), rng.next_f64(), rng.next_f64()));
            let m = dihedral_angles_deg(p[0], p[1], p[2], p[3]).into_iter().fold(f64::INFINITY, f64::min);
            let c = cos_min_dihedral(p);
            assert!((deg_of_cos(c) - m).abs() < 1e-6 * (1.0 + m), "{} vs {m}", deg_of_cos(c));
            // Either orientation.
            assert!((c - cos_min_dihedral([p[1], p[0], p[2], p[3]])).abs() < 1e-12);
        }
        assert_eq!(cos_min_dihedral([DVec3::ZERO, DVec3::X, DVec3::Y, DVec3::X + DVec3::Y]), 1.0);
        let reg = [DVec3::new(1.0, 1.0, 1.0), DVec3::new(1.0, -1.0, -1.0), DVec3::new(-1.0, 1.0, -1.0), DVec3::new(-1.0, -1.0, 1.0)];
        assert!((cos_min_dihedral(reg) - 1.0 / 3.0).abs() < 1e-15);
    }

    #[test]
    fn six_cosines_are_the_six_angles() {
        let mut rng = crate::rng::Rng::new(3);
        for _ in 0..500 {
            let p = [0; 4].map(|_| DVec3::new(rng.next_f64(), rng.next_f64(), rng.next_f64()));
            let mut a: Vec<f64> = dihedral_angles_deg(p[0], p[1], p[2], p[3]).to_vec();
            let mut b: Vec<f64> = cos_dihedrals(p).iter().map(|&c| deg_of_cos(c)).collect();
            a.sort_by(f64::total_cmp);
            b.sort_by(f64::total_cmp);
            for (x, y) in a.iter().zip(&b) {
                assert!((x - y).abs() < 1e-6 * (1.0 + x), "{a:?} vs {b:?}");
            }
        }
    }

    #[test]
    fn fixed_slivers_count_small_angles_at_protected_vertices() {
        // A sliver (four nearly coplanar points: two angles near 0) and a regular cell.
        let sliver = [DVec3::new(0.0, 0.0, 0.0), DVec3::new(1.0, 0.0, 0.0), DVec3::new(0.0, 1.0, 0.0), DVec3::new(1.0, 1.0, 0.01)];
        let small = dihedral_angles_deg(sliver[0], sliver[1], sliver[2], sliver[3]).iter().filter(|&&d| d < 10.0).count() as u64;
        assert!(small >= 2);
        let reg = [DVec3::new(1.0, 1.0, 1.0), DVec3::new(1.0, -1.0, -1.0), DVec3::new(-1.0, 1.0, -1.0), DVec3::new(-1.0, -1.0, 1.0)];
        let free = [3u8; 4];
        let corner = [3u8, 0, 2, 3];
        let curve = [2u8, 2, 1, 3];
        assert_eq!(fixed_slivers([(sliver, free), (reg, corner)].into_iter()), 0);
        assert_eq!(fixed_slivers([(sliver, corner), (reg, corner)].into_iter()), small);
        assert_eq!(fixed_slivers([(sliver, curve), (sliver, corner), (sliver, free)].into_iter()), 2 * small);
    }

    #[test]
    fn arithmetic_cosine_agrees_with_the_library() {
        for i in 0..=1800 {
            let d = i as f64 * 0.1;
            assert!((cos_deg(d) - d.to_radians().cos()).abs() < 1e-15, "{d}");
        }
    }
}
