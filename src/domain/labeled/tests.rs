use super::*;

fn ball() -> LabeledDomain<impl Fn(DVec3) -> Result<Label, DomainError>> {
    LabeledDomain::new(
        |p: DVec3| Ok((p.length_squared() < 1.0) as Label),
        Bounds::Sphere { center: DVec3::ZERO, radius: 2.0 },
        1e-3,
        "ball",
    )
    .unwrap()
}

#[test]
fn bisection_finds_the_sphere_within_tolerance() {
    let d = ball();
    let q = SegmentQuery { a: DVec3::ZERO, b: DVec3::new(1.7, 0.3, 0.1), la: 1, lb: 0 };
    let s = d.intersect_segment(&q).unwrap().unwrap();
    assert!((s.point.length() - 1.0).abs() <= d.tolerance());
    assert_eq!(s.sides, (1, 0));
    let same = SegmentQuery { lb: 1, ..q };
    assert!(d.intersect_segment(&same).unwrap().is_none());
    assert_eq!(d.label(DVec3::new(3.0, 0.0, 0.0)).unwrap(), 0);
}

#[test]
fn lockstep_bisection_matches_one_at_a_time() {
    let d = ball();
    let bd = BatchLabeledDomain::new(
        |p: &[DVec3], o: &mut [Label]| {
            for (x, y) in p.iter().zip(o.iter_mut()) {
                *y = (x.length_squared() < 1.0) as Label;
            }
            Ok(())
        },
        Bounds::Sphere { center: DVec3::ZERO, radius: 2.0 },
        1e-3,
        "ball",
    )
    .unwrap();
    let mut r = crate::rng::Rng::new(1);
    let qs: Vec<SegmentQuery> = (0..50)
        .map(|_| {
            let a = DVec3::new(r.range_f64(-0.5, 0.5), r.range_f64(-0.5, 0.5), r.range_f64(-0.5, 0.5));
            let b = a + DVec3::new(r.range_f64(-3., 3.), r.range_f64(-3., 3.), r.range_f64(-3., 3.));
            SegmentQuery { a, b, la: d.label(a).unwrap(), lb: d.label(b).unwrap() }
        })
        .collect();
    let mut o1 = Vec::new();
    let mut o2 = Vec::new();
    d.intersect_segments(&qs, &mut o1).unwrap();
    bd.intersect_segments(&qs, &mut o2).unwrap();
    assert_eq!(o1, o2);
    assert!(o1.iter().any(|x| x.is_some()));
}

/// Random segments from inside the unit ball to outside it, within radius 2.
fn crossing_segments(seed: u64, n: usize) -> Vec<SegmentQuery> {
    let mut r = crate::rng::Rng::new(seed);
    (0..n)
        .map(|_| {
            let a = DVec3::new(r.range_f64(-0.5, 0.5), r.range_f64(-0.5, 0.5), r.range_f64(-0.5, 0.5));
            let dir = DVec3::new(r.range_f64(-1., 1.), r.range_f64(-1., 1.), r.range_f64(-1., 1.)).normalize();
            let b = a + dir * 1.9;
            SegmentQuery { a, b, la: 1, lb: (b.length_squared() < 1.0) as Label }
        })
        .collect()
}

#[test]
fn scalar_domains_polish_to_the_zero_on_the_segment() {
    let count = std::cell::Cell::new(0usize);
    let d = LabeledDomain::scalar(
        |p: DVec3| {
            count.set(count.get() + 1);
            Ok(p.length_squared() - 1.0)
        },
        Bounds::Sphere { center: DVec3::ZERO, radius: 2.0 },
        1e-3,
        "ball",
    )
    .unwrap();
    let label_only = ball();
    let qs = crossing_segments(7, 200);
    let mut worst: f64 = 0.0;
    for q in &qs {
        let s = d.intersect_segment(q).unwrap().unwrap();
        let e = (s.point.length() - 1.0).abs();
        worst = worst.max(e);
        // On the segment: its distance to the line through a and b, and its parameter.
        let t = (s.point - q.a).dot(q.b - q.a) / (q.b - q.a).length_squared();
        assert!((0.0..=1.0).contains(&t));
        assert!((q.a + (q.b - q.a) * t - s.point).length() < 1e-14);
        // Within the bisection's bracket: near the label domain's point.
        let b = label_only.intersect_segment(q).unwrap().unwrap();
        assert!((b.point - s.point).length() <= d.tolerance());
        assert_eq!(s.sides, b.sides);
    }
    assert!(worst <= 2.0 * POLISH_RELATIVE_ERROR + 4.0 * f64::EPSILON, "{worst:e}");
    // A handful of evaluations beyond bisection's (about 11 here).
    let per = count.get() as f64 / qs.len() as f64;
    assert!(per < 16.0, "{per} evaluations per segment");
}

#[test]
fn lockstep_polish_matches_one_at_a_time() {
    let f = |p: DVec3| {
        let r = (p.x * p.x + p.y * p.y).sqrt() - 1.0;
        r * r + p.z * p.z - 0.16
    };
    let bounds = Bounds::Sphere { center: DVec3::ZERO, radius: 2.0 };
    let d = LabeledDomain::scalar(|p| Ok(f(p)), bounds, 1e-3, "torus").unwrap();
    let bd = BatchLabeledDomain::scalar(
        |p: &[DVec3], o: &mut [f64]| {
            for (x, y) in p.iter().zip(o.iter_mut()) {
                *y = f(*x);
            }
            Ok(())
        },
        bounds,
        1e-3,
        "torus",
    )
    .unwrap();
    let mut r = crate::rng::Rng::new(3);
    let qs: Vec<SegmentQuery> = (0..300)
        .map(|_| {
            let a = DVec3::new(r.range_f64(-1.9, 1.9), r.range_f64(-1.9, 1.9), r.range_f64(-0.6, 0.6));
            let b = a + DVec3::new(r.range_f64(-0.5, 0.5), r.range_f64(-0.5, 0.5), r.range_f64(-0.5, 0.5));
            SegmentQuery { a, b, la: d.label(a).unwrap(), lb: d.label(b).unwrap() }
        })
        .collect();
    let (mut o1, mut o2) = (Vec::new(), Vec::new());
    d.intersect_segments(&qs, &mut o1).unwrap();
    bd.intersect_segments(&qs, &mut o2).unwrap();
    assert_eq!(o1, o2);
    let found: Vec<_> = o1.iter().flatten().collect();
    assert!(found.len() > 20);
    for s in found {
        let p = s.point;
        let dist = (((p.x * p.x + p.y * p.y).sqrt() - 1.0).powi(2) + p.z * p.z).sqrt() - 0.4;
        assert!(dist.abs() <= 2.0 * 1e-12, "{dist:e}");
    }
}

#[test]
fn polish_keeps_bisection_where_the_bounds_cut_the_function() {
    // Negative everywhere: the surface is the bounding sphere (label 0 outside it, no
    // value there), so the point stays bisection's.
    let d = LabeledDomain::scalar(|_| Ok(-1.0), Bounds::Sphere { center: DVec3::ZERO, radius: 1.0 }, 1e-3, "all").unwrap();
    let q = SegmentQuery { a: DVec3::ZERO, b: DVec3::new(2.0, 0.0, 0.0), la: 1, lb: 0 };
    let s = d.intersect_segment(&q).unwrap().unwrap();
    assert!((s.point.x - 1.0).abs() <= d.tolerance());
    // A kink (|x| - 0.5 along a line, not smooth at the zero... of its derivative's sign)
    // still converges inside the bracket.
    let k = LabeledDomain::scalar(|p: DVec3| Ok(p.x.abs().max(0.3 * p.y.abs()) - 0.5), Bounds::Sphere { center: DVec3::ZERO, radius: 2.0 }, 1e-3, "box").unwrap();
    let q = SegmentQuery { a: DVec3::new(0.0, 0.1, 0.0), b: DVec3::new(1.5, 2.0, 0.0), la: 1, lb: 0 };
    let s = k.intersect_segment(&q).unwrap().unwrap();
    assert!((s.point.x.abs().max(0.3 * s.point.y.abs()) - 0.5).abs() < 1e-12);
}

#[test]
fn invalid_bounds_are_errors() {
    let f = |_: DVec3| Ok(0);
    assert!(LabeledDomain::new(f, Bounds::Sphere { center: DVec3::ZERO, radius: 0.0 }, 1e-3, "x").is_err());
    assert!(LabeledDomain::new(f, Bounds::Sphere { center: DVec3::ZERO, radius: f64::NAN }, 1e-3, "x").is_err());
    assert!(LabeledDomain::new(f, Bounds::Sphere { center: DVec3::ZERO, radius: 1.0 }, 0.0, "x").is_err());
}
