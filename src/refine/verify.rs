//! Checks of a finished mesh against what the domain knows of itself (issue 14): a result
//! that does not match its input is reported, never silently complete.
//!
//! * An empty result (no cell of `Del|Ω`, or no surface facet in surface-only mode) is an
//!   error ([`super::MeshError::NoSurface`]): refinement never added a part of the domain.
//! * When the domain knows its subdomains' volumes ([`Domain::known_volumes`]: a triangle
//!   surface's enclosed volume, an image's voxels), the mesh's volumes are compared with
//!   them: a difference of more than [`VOLUME_TOLERANCE`] of the whole (or of a subdomain's
//!   own volume, for one that is not a sliver of the whole) is a warning naming the volumes
//!   and what to do. A part of the domain left out, a cavity filled, a plate meshed as one
//!   tetrahedron: all change the volume by far more than any approximation error of a
//!   surface mesh within its facet distance.

use crate::complex::Complex;
use crate::domain::{Domain, Label, ProbeVolumes};
use crate::criteria::{Criteria, CriteriaError, SizingField};
use std::collections::BTreeMap;

/// How the volume warning starts (callers test for it: the CLI's `volume_mismatch`).
pub const VOLUME_WARNING: &str = "the mesh does not match its domain";

/// The largest relative volume difference accepted without a warning.
pub const VOLUME_TOLERANCE: f64 = 0.05;

/// The volume of each subdomain of the complex's `Del|Ω` (label 0 left out).
pub fn mesh_volumes(cx: &Complex) -> BTreeMap<Label, f64> {
    let tri = cx.triangulation();
    let mut out = BTreeMap::new();
    for c in tri.cells() {
        let l = cx.cell_label(c.0);
        if l == 0 {
            continue;
        }
        let v = tri.cell_raw(c.0).map(|x| tri.point(crate::VertexId(x)));
        let vol = (v[1] - v[0]).dot((v[2] - v[0]).cross(v[3] - v[0])).abs() / 6.0;
        *out.entry(l).or_insert(0.0) += vol;
    }
    out
}

/// A warning when the mesh's volumes differ from the domain's known ones (see the module
/// documentation), or `None`.
///
/// A domain that does not know its volumes (a function, a callback) is checked against the
/// estimate of its initial grid probe (`probe`, see [`ProbeVolumes`]), with the estimate's
/// error allowance added to the tolerance.
pub fn volume_warning(cx: &Complex, domain: &dyn Domain, probe: Option<&ProbeVolumes>) -> Option<String> {
    if cx.surface_only() {
        return None;
    }
    let (known, slack, whose) = match domain.known_volumes() {
        Some(k) => (k, 0.0, "the domain's is"),
        None => {
            let p = probe?;
            (p.volumes.clone(), p.tolerance(), "grid probing of the domain estimates")
        }
    };
    let total_known: f64 = known.iter().map(|(_, v)| v.abs()).sum();
    if !(total_known.is_finite() && total_known > 0.0) {
        return None;
    }
    let mesh = mesh_volumes(cx);
    let total_mesh: f64 = mesh.values().sum();
    let mut worst: Option<(Label, f64, f64, f64)> = None;
    for &(l, v) in &known {
        let m = mesh.get(&l).copied().unwrap_or(0.0);
        // Subdomains smaller than a hundredth of the whole are only checked through the total.
        if v.abs() < 0.01 * total_known {
            continue;
        }
        let r = (m - v).abs() / v.abs();
        if (m - v).abs() > 2.0 * VOLUME_TOLERANCE * v.abs() + slack && worst.is_none_or(|w| r > w.3) {
            worst = Some((l, m, v, r));
        }
    }
    if (total_mesh - total_known).abs() <= VOLUME_TOLERANCE * total_known + slack && worst.is_none() {
        return None;
    }
    let g = crate::criteria::length;
    let mut msg = format!(
        "{VOLUME_WARNING}: its volume is {} where {whose} {} ({:+.1}%)",
        crate::criteria::length(total_mesh),
        crate::criteria::length(total_known),
        100.0 * (total_mesh - total_known) / total_known
    );
    if let Some((l, m, v, _)) = worst {
        msg.push_str(&format!("; subdomain {l}: {} for {}", g(m), g(v)));
    }
    msg.push_str(
        ": parts thinner than the sizes may be missing or filled, or a curved surface approximated too \
         coarsely; give smaller sizes (facet_size, facet_distance, cell_size) and check the input's sides \
         (nested or overlapping surfaces)",
    );
    Some(msg)
}

/// How the warning about facets between equal labels starts.
pub const THIN_WARNING: &str = "the surface is crossed twice within";

/// A warning when facets of `Del|S` between two cells of one label are left (see
/// [`crate::complex::SurfaceFacet::equal_labels`]): there the surface passes through a part
/// or a gap thinner than the sampling, which the mesh misses or fills.
pub fn thin_warning(cx: &Complex) -> Option<String> {
    let mut n = 0usize;
    let mut largest: Option<(f64, crate::geometry::DVec3)> = None;
    for f in cx.equal_label_facets() {
        n += 1;
        if largest.is_none_or(|(r, _)| f.radius > r) {
            largest = Some((f.radius, f.center));
        }
    }
    let (r, p) = largest?;
    let g = crate::criteria::length;
    Some(format!(
        "{THIN_WARNING} {n} surface facets (the largest of radius {} near ({}, {}, {})): a part or a gap \
         thinner than the sampling there is missing or filled in the mesh; give smaller sizes there \
         (facet_size, facet_min_size)",
        g(r),
        g(p.x),
        g(p.y),
        g(p.z)
    ))
}

/// The warning when options for tetrahedra (`given`, named as the caller spells them) come
/// with a surface-only run, which makes none: they are ignored, and that is said.
pub fn surface_only_ignores(given: &[&str]) -> Option<String> {
    if given.is_empty() {
        return None;
    }
    Some(format!(
        "{} {} to tetrahedra, and a surface-only run makes none: ignored; remove {}, or mesh the volume",
        given.join(", "),
        if given.len() == 1 { "applies" } else { "apply" },
        if given.len() == 1 { "it" } else { "them" },
    ))
}

/// The warning when polylines given to protect have no edge in the mesh (they lie outside
/// the domain, or in a part not meshed): a feature edge is in the mesh when both its ends are
/// vertices of a cell of the domain or of a surface facet, as the mesh's extraction keeps
/// them. `polylines`: how many curves there are (ids 1 to `polylines`).
pub fn polylines_left_out(cx: &Complex, polylines: usize) -> Option<String> {
    if polylines == 0 {
        return None;
    }
    let used = used_vertices(cx);
    let mut kept = vec![false; polylines + 1];
    for ((a, b), curve) in cx.feature_edges_sorted() {
        if (1..=polylines as i32).contains(&curve) && used[a as usize] && used[b as usize] && cx.is_edge(a, b) {
            kept[curve as usize] = true;
        }
    }
    let out: Vec<String> = (1..=polylines).filter(|&k| !kept[k]).map(|k| k.to_string()).collect();
    if out.is_empty() {
        return None;
    }
    let shown = if out.len() > 5 { format!("{}, ...", out[..5].join(", ")) } else { out.join(", ") };
    Some(format!(
        "{} of {polylines} polylines ({shown}) have no edge in the mesh: they lie outside the domain (or in a part \
         not meshed); move them into the domain or remove them",
        out.len()
    ))
}

/// Cells asked again by [`determinism_error`].
pub const RECHECKED_CELLS: usize = 128;

/// Asks the domain again for the label of up to [`RECHECKED_CELLS`] cells next to the
/// surface (where a wavering answer changes the mesh), at the very points their labels came
/// from (their orthocenters): a deterministic oracle gives the same answers, so a different
/// one proves that the oracle's answers depend on more than the point (random noise, state
/// kept between calls) and the mesh follows no one shape. Domains that label cells with
/// hints from their neighbours (surfaces) are left out: their answers are exact.
///
/// # Errors
/// The oracle's own failure.
pub fn determinism_error(cx: &Complex, domain: &dyn Domain) -> Result<Option<String>, crate::domain::DomainError> {
    if domain.uses_label_hints() || cx.surface_only() {
        return Ok(None);
    }
    let tri = cx.triangulation();
    let near: Vec<u32> = tri
        .finite_cells()
        .filter(|(c, _)| (0..4).any(|i| cx.surface_facet(c.0, i).is_some()))
        .map(|(c, _)| c.0)
        .collect();
    let step = near.len().div_ceil(RECHECKED_CELLS).max(1);
    let picked: Vec<(u32, crate::geometry::DVec3)> =
        near.iter().step_by(step).filter_map(|&c| tri.orthocenter(crate::CellId(c)).map(|p| (c, p))).collect();
    let points: Vec<_> = picked.iter().map(|&(_, p)| p).collect();
    let mut labels = vec![0; points.len()];
    domain.label_batch(&points, &mut labels)?;
    for (&(c, p), &l) in picked.iter().zip(&labels) {
        let first = cx.cell_label(c);
        if l != first {
            return Ok(Some(format!(
                "{} answered differently for the same point: at ({}, {}, {}) first subdomain {first}, then {l}; its \
                 answers must depend on the point only (no random noise, no state kept between calls), or the mesh \
                 follows no one shape",
                domain.describe(),
                p.x,
                p.y,
                p.z
            )));
        }
    }
    Ok(None)
}

/// Is the finished complex empty (nothing of the domain in the mesh)?
pub fn is_empty(cx: &Complex) -> bool {
    if cx.surface_only() {
        cx.num_surface_facets() == 0
    } else {
        cx.num_domain_cells() == 0
    }
}

/// The error for sizes that would need far more vertices than the machine holds: names the
/// smallest size criterion, the estimate and the fix.
pub fn too_small(criteria: &Criteria, size: f64, estimate: f64, capacity: f64) -> CriteriaError {
    let name = [("facet_size", &criteria.facet_size), ("cell_size", &criteria.cell_size)]
        .iter()
        .find(|(_, f)| f.as_ref().and_then(|f| f.min_constant()) == Some(size))
        .map_or("facet_size", |(n, _)| n);
    CriteriaError {
        criterion: name.to_string(),
        value: size,
        expected: format!(
            "a size this domain can be meshed with: it would need about {estimate:.0e} vertices, far beyond \
             this machine's memory (about {capacity:.0e}); give larger sizes, or set a vertex budget \
             (--max-vertices, maxVertices) to run anyway"
        ),
    }
}

/// The warning when the initial points alone reach the vertex budget.
pub fn budget_below_initial(n: usize, budget: usize) -> String {
    format!(
        "initialization alone placed {n} vertices, at or over the vertex budget of {budget}: the run \
         stops with the initial points only (no refinement); raise the vertex budget above {n}"
    )
}

/// Every label of a per-subdomain size must be one of the domain's `labels` (the edge size's
/// labels are polyline ids: [`check_polyline_ids`]).
pub fn check_labels(criteria: &Criteria, labels: &[Label]) -> Result<(), CriteriaError> {
    for (name, f) in [
        ("facet_size", &criteria.facet_size),
        ("facet_distance", &criteria.facet_distance),
        ("cell_size", &criteria.cell_size),
        ("edge_distance", &criteria.edge_distance),
    ] {
        if let Some(SizingField::PerSubdomain { values, .. }) = f {
            if let Some((l, _)) = values.iter().find(|(l, _)| !labels.contains(l)) {
                let known: Vec<String> = labels.iter().map(|l| l.to_string()).collect();
                return Err(CriteriaError {
                    criterion: format!("{name}.bySubdomain"),
                    value: *l as f64,
                    expected: format!(
                        "a subdomain of the domain (its subdomains: {}); remove the entry for {l} or fix its label",
                        known.join(", ")
                    ),
                });
            }
        }
    }
    Ok(())
}

/// A minimum size above its size criterion (both constant) contradicts it: nothing would be
/// refined for that size (`cell_min_size` 1 with `cell_size` 0.1), or the protecting balls
/// could not be as small as asked. Refused, naming both.
pub fn check_min_sizes(criteria: &Criteria) -> Result<(), CriteriaError> {
    for (min_name, min, name, size) in [
        ("facet_min_size", criteria.facet_min_size, "facet_size", &criteria.facet_size),
        ("cell_min_size", criteria.cell_min_size, "cell_size", &criteria.cell_size),
        ("edge_min_size", criteria.edge_min_size, "edge_size", &criteria.edge_size),
    ] {
        let (Some(m), Some(s)) = (min, size.as_ref().and_then(|f| f.min_constant())) else { continue };
        if m > s {
            return Err(CriteriaError {
                criterion: min_name.into(),
                value: m,
                expected: format!(
                    "a minimum below {name} ({s}): with a larger one no element is refined down to {name}; give \
                     {min_name} below {name}, or remove one of them"
                ),
            });
        }
    }
    Ok(())
}

/// The protecting balls a constant edge size would place along the features: their length
/// over the size (or over the minimum size, `edge_min_size` or 1e-5 of the domain's diagonal
/// `diag`, when larger: the balls are never smaller). Far beyond the machine's memory
/// (`capacity` vertices, ten times over) it is refused, budget or not: the balls are all
/// placed at initialization, before any budget applies.
pub fn check_edge_size(
    criteria: &Criteria,
    features: Option<&crate::domain::features::FeatureGraph>,
    diag: f64,
    capacity: f64,
) -> Result<(), CriteriaError> {
    let (Some(g), Some(s)) = (features, criteria.edge_size.as_ref().and_then(|f| f.min_constant())) else { return Ok(()) };
    let length: f64 = g.curves.iter().flat_map(|c| c.points.windows(2)).map(|w| (w[1] - w[0]).length()).sum();
    let estimate = length / s.max(criteria.edge_min_size.unwrap_or(1e-5 * diag));
    if estimate > 10.0 * capacity {
        return Err(CriteriaError {
            criterion: "edge_size".into(),
            value: s,
            expected: format!(
                "a size these features can be protected with: {} of polylines would need about {estimate:.0e} \
                 protecting balls, far beyond this machine's memory (about {capacity:.0e} vertices), all placed \
                 before any budget applies; give a larger edge_size (or edge_min_size)",
                crate::criteria::length(length)
            ),
        });
    }
    Ok(())
}

/// Every polyline id of a per-polyline edge size must be one of the `polylines` curves
/// (ids from 1, as the mesh's edge labels number them).
pub fn check_polyline_ids(criteria: &Criteria, polylines: usize) -> Result<(), CriteriaError> {
    if let Some(SizingField::PerSubdomain { values, .. }) = &criteria.edge_size {
        if let Some((l, _)) = values.iter().find(|(l, _)| *l < 1 || *l as usize > polylines) {
            return Err(CriteriaError {
                criterion: "edge_size.byPolyline".into(),
                value: *l as f64,
                expected: format!(
                    "a polyline id of the features (1 to {polylines}, as the mesh's edge labels number them); \
                     remove the entry for {l} or fix its id"
                ),
            });
        }
    }
    Ok(())
}

/// The vertices the mesh's extraction keeps: those of a cell of the domain or of a surface
/// facet (as [`crate::mesh::Mesh::from_complex`]).
fn used_vertices(cx: &Complex) -> Vec<bool> {
    let tri = cx.triangulation();
    let mut used = vec![false; tri.num_points()];
    for (c, v) in tri.finite_cells() {
        let inside = cx.cell_label(c.0) != 0;
        for i in 0..4 {
            if inside || cx.surface_facet(c.0, i).is_some() {
                for (k, &x) in v.iter().enumerate() {
                    if inside || k != i {
                        used[x as usize] = true;
                    }
                }
            }
        }
    }
    used
}

/// How the warning of [`missing_features`] about feature edges starts.
pub const MISSING_FEATURE_EDGES: &str = "feature edges are missing from the mesh";
/// How the warning of [`missing_features`] about corners starts.
pub const MISSING_CORNERS: &str = "corners are missing from the mesh";

/// The warnings, at the end of refinement, for protected features that are not in the mesh,
/// checked on the mesh (so that a warning is only given when something is missing):
///
/// * feature edges that are no edge of the final triangulation, or whose ends the output
///   does not keep (outside every cell of the domain and every surface facet), except the
///   edges of polylines that are left out as a whole ([`polylines_left_out`] says those);
///   `near_miss`, when the protection could not keep its balls apart (features closer than
///   the minimum edge size, see [`super::protect::Protection::near_miss`]), says where and why;
/// * corners (vertices of dimension 0: `corners` of them, feature indices `0..corners`) that
///   are not a vertex of the output, named by index and position (`corner_at`).
pub fn missing_features(cx: &Complex, corners: usize, corner_at: &dyn Fn(usize) -> crate::geometry::DVec3, near_miss: Option<&str>) -> Vec<String> {
    let mut out = Vec::new();
    let used = used_vertices(cx);
    let tri = cx.triangulation();
    let edges = cx.feature_edges_sorted();
    // Polylines with no edge in the mesh at all are reported as left out, not here.
    let mut kept_curve: BTreeMap<i32, bool> = BTreeMap::new();
    let ok = |a: u32, b: u32| cx.is_edge(a, b) && used[a as usize] && used[b as usize];
    for &((a, b), c) in &edges {
        *kept_curve.entry(c).or_insert(false) |= ok(a, b);
    }
    let lost: Vec<&((u32, u32), i32)> = edges.iter().filter(|((a, b), c)| kept_curve[c] && !ok(*a, *b)).collect();
    if let Some(((a, _), c)) = lost.first() {
        let p = tri.point(crate::VertexId(*a));
        let g = crate::criteria::length;
        let why = match near_miss {
            Some(m) => format!("{m}: lower edge_min_size or check the input for nearly touching creases"),
            None => "the features are not fully protected there; try a smaller edge_size".to_string(),
        };
        out.push(format!(
            "{} of {} {MISSING_FEATURE_EDGES} (the first on polyline {c}, near ({}, {}, {})): {why}",
            lost.len(),
            edges.len(),
            g(p.x),
            g(p.y),
            g(p.z)
        ));
    }
    if corners > 0 {
        let mut found = vec![false; corners];
        for v in tri.vertices() {
            let v = v.0;
            if cx.vertex_dimension(v) == crate::complex::DIM_CORNER && used[v as usize] {
                let k = cx.vertex_feature(v);
                if k >= 0 && (k as usize) < corners {
                    found[k as usize] = true;
                }
            }
        }
        let missing: Vec<usize> = (0..corners).filter(|&k| !found[k]).collect();
        if let Some(&k) = missing.first() {
            let p = corner_at(k);
            let g = crate::criteria::length;
            out.push(format!(
                "{} of {corners} {MISSING_CORNERS} (no output vertex of dimension 0 at corner {} ({}, {}, {}){}): the \
                 cells around them lie outside the domain (a needle tip or a corner sharper than the sizes resolve); \
                 give smaller sizes near them (facet_size, cell_size) or a smaller edge_size",
                missing.len(),
                k,
                g(p.x),
                g(p.y),
                g(p.z),
                if missing.len() > 1 { ", and others" } else { "" }
            ));
        }
    }
    out
}
