//! Implicit-function domains on top of [`LabeledDomain`], and the built-in shapes.
//!
//! * One function: inside where `f < 0` (label 1), outside where `f >= 0` (label 0).
//! * Several functions (CGAL's multi-domain implicit example): each point gets a vector of
//!   signs, one per function; listed sign vectors map to subdomains 1, 2, ... in order, any
//!   other vector is outside.
//! * Built-in shapes with the formulas and bounding radii of the reference benchmarks.

use super::labeled::{Bounds, LabelFunction, LabeledDomain, DEFAULT_RELATIVE_ERROR};
use super::*;

/// Wraps a scalar function: label 1 where `f < 0`. A NaN value is an error naming the point.
pub fn sign_label(f: impl Fn(DVec3) -> f64) -> impl Fn(DVec3) -> Result<Label, DomainError> {
    let value = checked_value(f);
    move |p: DVec3| value(p).map(|v| (v < 0.0) as Label)
}

/// Wraps a scalar function as a value function: a NaN value is an error naming the point.
pub fn checked_value(f: impl Fn(DVec3) -> f64) -> impl Fn(DVec3) -> Result<f64, DomainError> {
    move |p: DVec3| {
        let v = f(p);
        if v.is_nan() {
            Err(DomainError::new(format!(
                "the implicit function returned NaN at ({}, {}, {})",
                p.x, p.y, p.z
            )))
        } else {
            Ok(v)
        }
    }
}

/// The domain `{ f < 0 }` inside `bounds`, its surface points polished to `f`'s zero (see
/// [`LabeledDomain::scalar`]).
///
/// # Errors
/// As [`LabeledDomain::new`].
pub fn implicit_domain<F: Fn(DVec3) -> f64>(
    f: F,
    bounds: Bounds,
    relative_error: f64,
    name: impl Into<String>,
) -> Result<LabeledDomain<impl LabelFunction>, DomainError> {
    LabeledDomain::scalar(checked_value(f), bounds, relative_error, name)
}

/// A multi-domain from several functions and sign vectors such as `"-+"` (one character per
/// function, `-` for `f < 0`). Vector `k` of `vectors` is subdomain `k + 1`. With no vectors,
/// every vector with at least one `-` is a subdomain, in lexicographic order (`-` first).
///
/// # Errors
/// A [`DomainError`] for an empty function list, a vector of the wrong length or with
/// characters other than `+`/`-`, a repeated vector, or invalid bounds.
pub fn multi_implicit_domain(
    fs: Vec<Box<dyn Fn(DVec3) -> f64>>,
    vectors: &[&str],
    bounds: Bounds,
    relative_error: f64,
    name: impl Into<String>,
) -> Result<LabeledDomain<impl Fn(DVec3) -> Result<Label, DomainError>>, DomainError> {
    let k = fs.len();
    if k == 0 || k > 16 {
        return Err(DomainError::new(format!("a multi-domain needs 1 to 16 functions, got {k}")));
    }
    // Map from a sign bit pattern (bit i set = function i negative) to a label.
    let mut table = vec![0 as Label; 1 << k];
    if vectors.is_empty() {
        let mut label = 0;
        // Lexicographic with '-' first: pattern bits read from function 0 as most significant.
        for code in 0..(1usize << k) {
            let neg = (0..k).map(|i| (code >> (k - 1 - i)) & 1 == 0).collect::<Vec<_>>();
            if neg.iter().any(|&x| x) {
                label += 1;
                let bits = (0..k).filter(|&i| neg[i]).fold(0usize, |b, i| b | (1 << i));
                table[bits] = label;
            }
        }
    } else {
        for (n, v) in vectors.iter().enumerate() {
            if v.len() != k || !v.chars().all(|c| c == '+' || c == '-') {
                return Err(DomainError::new(format!(
                    "sign vector '{v}' must have {k} characters, each '+' or '-'"
                )));
            }
            let bits = v.chars().enumerate().filter(|(_, c)| *c == '-').fold(0usize, |b, (i, _)| b | (1 << i));
            if table[bits] != 0 {
                return Err(DomainError::new(format!("sign vector '{v}' is listed twice")));
            }
            table[bits] = (n + 1) as Label;
        }
    }
    let f = move |p: DVec3| {
        let mut bits = 0usize;
        for (i, f) in fs.iter().enumerate() {
            let v = f(p);
            if v.is_nan() {
                return Err(DomainError::new(format!(
                    "implicit function {i} returned NaN at ({}, {}, {})",
                    p.x, p.y, p.z
                )));
            }
            if v < 0.0 {
                bits |= 1 << i;
            }
        }
        Ok(table[bits])
    };
    LabeledDomain::new(f, bounds, relative_error, name)
}

/// A built-in shape: formula and bounding radius (sphere centered at the origin).
#[derive(Clone, Copy, Debug)]
pub struct Shape {
    /// Name, as on the command line.
    pub name: &'static str,
    /// Label function.
    pub label: fn(DVec3) -> Label,
    /// Radius of the bounding sphere.
    pub radius: f64,
}

fn sphere(p: DVec3) -> f64 {
    p.length_squared() - 1.0
}
fn ellipsoid(p: DVec3) -> f64 {
    p.x * p.x + 2.0 * p.y * p.y + 4.0 * p.z * p.z - 1.0
}
fn torus(p: DVec3) -> f64 {
    let r = (p.x * p.x + p.y * p.y).sqrt() - 1.0;
    r * r + p.z * p.z - 0.4 * 0.4
}
fn tanglecube(p: DVec3) -> f64 {
    let (x2, y2, z2) = (p.x * p.x, p.y * p.y, p.z * p.z);
    x2 * x2 - 5.0 * x2 + y2 * y2 - 5.0 * y2 + z2 * z2 - 5.0 * z2 + 11.8
}
fn chair(p: DVec3) -> f64 {
    let (x, y, z) = (p.x, p.y, p.z);
    let a = x * x + y * y + z * z - 0.95 * 25.0;
    a * a - 0.8 * ((z - 5.0) * (z - 5.0) - 2.0 * x * x) * ((z + 5.0) * (z + 5.0) - 2.0 * y * y)
}
fn klein(p: DVec3) -> f64 {
    let (x, y, z) = (p.x, p.y, p.z);
    let r2 = x * x + y * y + z * z;
    let b = r2 - 2.0 * y - 1.0;
    (r2 + 2.0 * y - 1.0) * (b * b - 8.0 * z * z) + 16.0 * x * z * b
}
fn heart(p: DVec3) -> f64 {
    let (x, y, z) = (p.x, p.y, p.z);
    let a = x * x + 2.25 * y * y + z * z - 1.0;
    a * a * a - x * x * z * z * z - 0.1125 * y * y * z * z * z
}

macro_rules! signed {
    ($f:ident) => {{
        fn l(p: DVec3) -> Label {
            ($f(p) < 0.0) as Label
        }
        l
    }};
}

fn nested_spheres(p: DVec3) -> Label {
    let r2 = p.length_squared();
    if r2 < 0.25 {
        1
    } else if r2 < 1.0 {
        2
    } else {
        0
    }
}

/// The built-in shapes.
pub const SHAPES: &[Shape] = &[
    Shape { name: "sphere", label: signed!(sphere), radius: 2.0 },
    Shape { name: "ellipsoid", label: signed!(ellipsoid), radius: 2.0 },
    Shape { name: "torus", label: signed!(torus), radius: 2.0 },
    Shape { name: "tanglecube", label: signed!(tanglecube), radius: 4.0 },
    Shape { name: "chair", label: signed!(chair), radius: 6.0 },
    Shape { name: "klein", label: signed!(klein), radius: 6.0 },
    Shape { name: "heart", label: signed!(heart), radius: 2.0 },
    Shape { name: "nested_spheres", label: nested_spheres, radius: 2.0 },
];

/// The names of the built-in shapes, comma-separated (for messages).
pub fn shape_names() -> String {
    SHAPES.iter().map(|s| s.name).collect::<Vec<_>>().join(", ")
}

/// The scalar function of a built-in single-function shape (not `nested_spheres`).
pub fn shape_function(name: &str) -> Option<fn(DVec3) -> f64> {
    Some(match name {
        "sphere" => sphere,
        "ellipsoid" => ellipsoid,
        "torus" => torus,
        "tanglecube" => tanglecube,
        "chair" => chair,
        "klein" => klein,
        "heart" => heart,
        _ => return None,
    })
}

/// The exact volume of each subdomain of a built-in shape, where it has a closed form: the
/// unit ball (4/3 pi), the ellipsoid with semi-axes 1, 1/sqrt(2), 1/2 (4/3 pi times their
/// product), the torus of radii 1 and 0.4 (2 pi^2 R r^2), and the nested spheres (a ball of
/// radius 1/2 in a shell up to 1). `None` for the others (tanglecube, chair, klein, heart).
/// The mesher checks its result against these ([`crate::refine::verify`]).
pub fn shape_volumes(name: &str) -> Option<Vec<(Label, f64)>> {
    use std::f64::consts::PI;
    let ball = |r: f64| 4.0 / 3.0 * PI * r * r * r;
    Some(match name {
        "sphere" => vec![(1, ball(1.0))],
        "ellipsoid" => vec![(1, ball(1.0) * (0.5f64).sqrt() * 0.5)],
        "torus" => vec![(1, 2.0 * PI * PI * 1.0 * 0.4 * 0.4)],
        "nested_spheres" => vec![(1, ball(0.5)), (2, ball(1.0) - ball(0.5))],
        _ => return None,
    })
}

/// A built-in shape as a domain (knowing its volumes where [`shape_volumes`] does).
///
/// # Errors
/// A [`DomainError`] listing the known names when `name` is unknown.
pub fn builtin(name: &str, relative_error: Option<f64>) -> Result<Box<dyn Domain>, DomainError> {
    let Some(s) = SHAPES.iter().find(|s| s.name == name) else {
        return Err(DomainError::new(format!(
            "unknown implicit shape '{name}' (known: {})",
            shape_names()
        )));
    };
    let bounds = Bounds::Sphere { center: DVec3::ZERO, radius: s.radius };
    let rel = relative_error.unwrap_or(DEFAULT_RELATIVE_ERROR);
    let description = format!("implicit '{name}'");
    let volumes = shape_volumes(name);
    // A single-function shape carries its value (surface points polished to its zero); the
    // nested spheres are a label function.
    if let Some(f) = shape_function(name) {
        let d = LabeledDomain::scalar(move |p| Ok(f(p)), bounds, rel, description)?;
        return Ok(match volumes {
            Some(v) => Box::new(d.with_known_volumes(v)),
            None => Box::new(d),
        });
    }
    let label = s.label;
    let d = LabeledDomain::new(move |p| Ok(label(p)), bounds, rel, description)?;
    Ok(match volumes {
        Some(v) => Box::new(d.with_known_volumes(v)),
        None => Box::new(d),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shapes_have_inside_and_outside_points() {
        for s in SHAPES {
            let d = builtin(s.name, None).unwrap();
            let pts = d.initial_points(s.radius / 10.0, 0).unwrap();
            assert!(pts.len() > 10, "{}: {} points", s.name, pts.len());
            for sp in &pts {
                assert_ne!(sp.sides.0, sp.sides.1);
            }
        }
        let Err(e) = builtin("cube", None) else { panic!("'cube' accepted") };
        assert!(e.message.contains("sphere"));
    }

    #[test]
    fn formulas_match_the_reference() {
        assert!(sphere(DVec3::ZERO) < 0.0 && sphere(DVec3::new(1.1, 0., 0.)) > 0.0);
        assert!(torus(DVec3::new(1.0, 0.0, 0.0)) < 0.0 && torus(DVec3::ZERO) > 0.0);
        assert_eq!(nested_spheres(DVec3::new(0.2, 0., 0.)), 1);
        assert_eq!(nested_spheres(DVec3::new(0.7, 0., 0.)), 2);
        assert_eq!(nested_spheres(DVec3::new(1.5, 0., 0.)), 0);
        // Tanglecube at the origin: 11.8 > 0 (a hole).
        assert!((tanglecube(DVec3::ZERO) - 11.8).abs() < 1e-12);
    }

    #[test]
    fn shape_volumes_match_the_formulas() {
        // The midpoint rule on a 160^3 grid over each shape's bounding cube: the closed forms
        // within its error (a percent or two for the small inner ball of nested_spheres).
        for s in SHAPES {
            let Some(v) = shape_volumes(s.name) else { continue };
            let (r, n) = (s.radius, 160);
            let h = 2.0 * r / n as f64;
            let mut counts = std::collections::BTreeMap::<Label, usize>::new();
            for k in 0..n {
                for j in 0..n {
                    for i in 0..n {
                        let c = |i: usize| -r + (i as f64 + 0.5) * h;
                        *counts.entry((s.label)(DVec3::new(c(i), c(j), c(k)))).or_default() += 1;
                    }
                }
            }
            for (l, vol) in v {
                let est = counts.get(&l).copied().unwrap_or(0) as f64 * h * h * h;
                assert!((est - vol).abs() < 0.02 * vol, "{} subdomain {l}: {vol} against {est}", s.name);
            }
        }
        assert!(shape_volumes("tanglecube").is_none());
        // The domain carries them.
        let d = builtin("nested_spheres", None).unwrap();
        assert_eq!(d.known_volumes().unwrap().len(), 2);
    }

    #[test]
    fn multi_domain_sign_vectors() {
        let fs: Vec<Box<dyn Fn(DVec3) -> f64>> = vec![
            Box::new(|p: DVec3| p.length_squared() - 1.0),
            Box::new(|p: DVec3| (p - DVec3::X).length_squared() - 1.0),
        ];
        let b = Bounds::Sphere { center: DVec3::ZERO, radius: 3.0 };
        let d = multi_implicit_domain(fs, &["--", "-+", "+-"], b, 1e-3, "two balls").unwrap();
        assert_eq!(d.label(DVec3::new(0.5, 0., 0.)).unwrap(), 1);
        assert_eq!(d.label(DVec3::new(-0.5, 0., 0.)).unwrap(), 2);
        assert_eq!(d.label(DVec3::new(1.5, 0., 0.)).unwrap(), 3);
        assert_eq!(d.label(DVec3::new(0., 2.5, 0.)).unwrap(), 0);
        let fs: Vec<Box<dyn Fn(DVec3) -> f64>> = vec![Box::new(|p: DVec3| p.x)];
        assert!(multi_implicit_domain(fs, &["-+"], b, 1e-3, "bad").is_err());
        let nan = implicit_domain(|_| f64::NAN, b, 1e-3, "nan").unwrap();
        assert!(nan.label(DVec3::ZERO).unwrap_err().message.contains("NaN"));
    }
}
