//! One builder for the domains that front ends describe with options: built-in shapes,
//! triangle surfaces (file bytes or arrays, one surface or a polyhedral complex) and 3D images
//! (labeled or grey-level). The command-line tool (`src/bin/delmesh.rs`) and the WebAssembly
//! binding (`src/wasm/`) both call [`build_domain`]; they only parse their own syntax (flags,
//! a JavaScript object) into a [`DomainSpec`].
//!
//! Messages name the input as the caller does (`name`) and say how to fix a problem in the
//! caller's terms ([`Caller`]: `--accept-defects` or `acceptDefects: true`). Every error has a
//! stable [`ErrorCode`].

use crate::domain::image::{grey_image_domain, labeled_image_domain, Inside, LabelInterpolation};
use crate::domain::polyhedral::{PolyhedralDomain, Surface};
use crate::domain::{Domain, Label, MIN_MODEL_SIZE};
use crate::error::ErrorCode;
use crate::io::readers::{merge_exact, read_image, read_surface_named, weld, ImageFormat, SurfaceFormat};
use crate::model::{PatchNames, TriangleMesh};
use std::fmt;
use std::sync::Arc;

/// Who describes the domain: decides how messages spell options.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Caller {
    /// The `delmesh` command line (`--accept-defects`).
    CommandLine,
    /// The JavaScript API (`acceptDefects: true`).
    JavaScript,
}

impl Caller {
    /// How this caller asks to mesh a surface despite its defects.
    pub fn accept_defects(self) -> &'static str {
        match self {
            Caller::CommandLine => "--accept-defects",
            Caller::JavaScript => "acceptDefects: true",
        }
    }

    /// How this caller names the weld tolerance.
    pub fn weld(self) -> &'static str {
        match self {
            Caller::CommandLine => "--weld",
            Caller::JavaScript => "domain.weld",
        }
    }
}

/// The largest weld tolerance accepted, relative to the surface's bounding box diagonal:
/// beyond it welding merges vertices that are distinct parts of the shape (a tolerance is
/// meant to close gaps far smaller than any feature).
pub const MAX_WELD_FRACTION: f64 = 0.01;

/// Where a surface's triangles come from.
#[derive(Clone, Debug)]
pub enum SurfaceSource {
    /// A file's bytes (OFF, STL, OBJ, PLY), in `format` or detected from the content.
    Bytes {
        /// The file's content.
        bytes: Vec<u8>,
        /// The format, or `None` to detect it (from the content, then the name's extension).
        format: Option<SurfaceFormat>,
    },
    /// Triangles given as arrays (e.g. a renderer's geometry): indices are checked against
    /// the vertex count, and vertices with exactly equal coordinates are merged, as the file
    /// readers do.
    Mesh(TriangleMesh),
}

/// One closed surface and the subdomains on its two sides.
#[derive(Clone, Debug)]
pub struct SurfaceInput {
    /// The triangles.
    pub source: SurfaceSource,
    /// How messages name this surface (a path, a file name).
    pub name: String,
    /// The subdomain inside (behind the outward normal); 1 for a single surface.
    pub inside: Label,
    /// The subdomain outside; 0 for a single surface.
    pub outside: Label,
}

/// How an image is read as a domain.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum ImageMode {
    /// Voxels are subdomain labels (0 outside), interpolated as given.
    Labels(LabelInterpolation),
    /// A grey-level image: the domain is where the trilinear value is on the `inside` of `iso`.
    Grey {
        /// The iso-value.
        iso: f64,
        /// Which side of the iso-value is inside.
        inside: Inside,
    },
}

/// A 3D image as a domain.
#[derive(Clone, Debug)]
pub struct ImageInput {
    /// The file's content (INR, `.inr.gz`, NRRD).
    pub bytes: Vec<u8>,
    /// The format, or `None` to detect it.
    pub format: Option<ImageFormat>,
    /// How messages name the file (read errors are prefixed with it).
    pub name: String,
    /// How the domain describes itself (e.g. in "no surface found in ...").
    pub description: String,
    /// Labels or iso-surface.
    pub mode: ImageMode,
}

/// A domain described by options.
#[derive(Clone, Debug)]
pub enum DomainSpec {
    /// A built-in shape ([`crate::domain::implicit::SHAPES`]).
    Implicit {
        /// Its name, e.g. `"sphere"`.
        name: String,
    },
    /// The inside of one closed surface, or a polyhedral complex of several.
    Surfaces {
        /// The surfaces (at least one).
        surfaces: Vec<SurfaceInput>,
        /// Mesh despite defects (holes, non-manifold edges, degenerate triangles,
        /// self-intersections) instead of failing.
        accept_defects: bool,
        /// Merge vertices closer than this first (a non-negative length).
        weld: Option<f64>,
        /// How messages name the whole domain (e.g. the paths joined with ` + `).
        description: String,
        /// Detect sharp features with this angle (degrees; see
        /// [`crate::domain::features::detect`]): without face ids the patches are renumbered
        /// by crease; the feature graph is returned in [`BuiltDomain::features`].
        features: Option<f64>,
        /// Protect the borders between the faces of a surface given with two or more face
        /// ids ([`crate::domain::detect`]), whatever their dihedral angle (default true).
        face_borders: bool,
        /// Names of face ids (a surface's patches), added to (and overriding) those the file
        /// gives (OBJ groups, STL solids).
        patch_names: PatchNames,
        /// Names of subdomains.
        subdomain_names: PatchNames,
    },
    /// A 3D image.
    Image(ImageInput),
}

/// A built domain and what the caller should report before meshing.
pub struct BuiltDomain {
    /// The oracle.
    pub domain: Box<dyn Domain>,
    /// Warnings to show (e.g. defects accepted).
    pub warnings: Vec<String>,
    /// The sharp features detected (surfaces with `features`, face borders).
    pub features: Option<crate::domain::features::FeatureGraph>,
    /// Names of the output's patch ids (the input's face names), sorted by id.
    pub patch_names: PatchNames,
    /// Names of subdomains, sorted by id.
    pub subdomain_names: PatchNames,
}

/// Why a domain could not be built: the message says what and how to fix it.
#[derive(Clone, Debug, PartialEq)]
pub struct BuildError {
    /// [`ErrorCode::InvalidOption`] (an unknown shape, an invalid bound) or
    /// [`ErrorCode::InvalidInput`] (a malformed file or array, defects, nothing to mesh).
    pub code: ErrorCode,
    /// What was wrong, naming the input.
    pub message: String,
}

impl BuildError {
    fn input(message: String) -> Self {
        BuildError { code: ErrorCode::InvalidInput, message }
    }

    fn option(message: String) -> Self {
        BuildError { code: ErrorCode::InvalidOption, message }
    }
}

impl fmt::Display for BuildError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.message)
    }
}

impl std::error::Error for BuildError {}

/// The error when the points span less than [`MIN_MODEL_SIZE`] along every axis.
fn too_small(points: impl Iterator<Item = crate::geometry::DVec3>, name: &str) -> Option<String> {
    use crate::geometry::DVec3;
    let (mut lo, mut hi) = (DVec3::splat(f64::INFINITY), DVec3::splat(f64::NEG_INFINITY));
    for p in points {
        lo = lo.min(p);
        hi = hi.max(p);
    }
    // The largest extent (a diagonal's square would underflow for the smallest models).
    let d = (hi - lo).max_element();
    (d.is_finite() && d < MIN_MODEL_SIZE).then(|| {
        format!(
            "{name}: the model is too small for double-precision geometry (its largest extent is {d:.1e}; sizes from \
             {MIN_MODEL_SIZE:e} up are supported): scale it up (and the mesh back down after)"
        )
    })
}

/// A warning when the points are so far from the origin for their extent that doubles
/// resolve them only coarsely (a unit model shifted by 1e15 lives on a grid of 0.125): the
/// mesh's vertices would be snapped to that grid.
pub fn far_from_origin(points: impl Iterator<Item = crate::geometry::DVec3>, name: &str) -> Option<String> {
    use crate::geometry::DVec3;
    let (mut lo, mut hi) = (DVec3::splat(f64::INFINITY), DVec3::splat(f64::NEG_INFINITY));
    for p in points {
        lo = lo.min(p);
        hi = hi.max(p);
    }
    let size = (hi - lo).length();
    let far = lo.abs().max(hi.abs()).max_element();
    if !(size.is_finite() && far.is_finite() && size > 0.0) {
        return None;
    }
    // The spacing of doubles at the farthest coordinate, against the model's size.
    let resolution = far * f64::EPSILON;
    if resolution <= 1e-7 * size {
        return None;
    }
    Some(format!(
        "{name}: the coordinates are far from the origin for the model's size ({} against a size of {}): \
         doubles resolve only {} there ({:.0e} of the size), so mesh vertices are placed on that grid; \
         translate the model near the origin (and back after meshing)",
        crate::criteria::length(far),
        crate::criteria::length(size),
        crate::criteria::length(resolution),
        resolution / size
    ))
}

/// The triangles of an array-given surface, checked: every index names a vertex.
fn checked_mesh(mesh: TriangleMesh, name: &str) -> Result<TriangleMesh, BuildError> {
    let n = mesh.vertices.len();
    for (k, t) in mesh.triangles.iter().enumerate() {
        if let Some(&i) = t.iter().find(|&&i| i as usize >= n) {
            return Err(BuildError::input(format!(
                "{name}: triangle {k} uses vertex {i}, but there are {n} vertices (indices start at 0)"
            )));
        }
    }
    if !mesh.patches.is_empty() && mesh.patches.len() != mesh.triangles.len() {
        return Err(BuildError::input(format!(
            "{name}: {} patch ids for {} triangles: give one per triangle, or none",
            mesh.patches.len(),
            mesh.triangles.len()
        )));
    }
    if let Some((k, p)) = mesh.patches.iter().enumerate().find(|(_, &p)| p < 0) {
        return Err(BuildError::input(format!("{name}: triangle {k} has patch id {p}: face ids are non-negative integers")));
    }
    Ok(merge_exact(&mesh))
}

/// Builds the domain that `spec` describes. `relative_error` is the bisection precision
/// relative to the domain's size (default [`crate::domain::labeled::DEFAULT_RELATIVE_ERROR`]).
///
/// # Errors
/// A [`BuildError`] naming the input: an unknown shape, a read error (with its line or
/// offset), surface defects (unless `accept_defects`), an image with nothing to mesh.
pub fn build_domain(spec: DomainSpec, relative_error: Option<f64>, caller: Caller) -> Result<BuiltDomain, BuildError> {
    let rel = relative_error.unwrap_or(crate::domain::labeled::DEFAULT_RELATIVE_ERROR);
    match spec {
        DomainSpec::Implicit { name } => {
            // An unknown name, or a relative error out of range: both options.
            let domain = crate::domain::implicit::builtin(&name, relative_error).map_err(|e| BuildError::option(e.message))?;
            Ok(BuiltDomain { domain, warnings: Vec::new(), features: None, patch_names: Vec::new(), subdomain_names: Vec::new() })
        }
        DomainSpec::Image(img) => {
            let image = read_image(&img.bytes, img.format).map_err(|e| BuildError::input(format!("{}: {e}", img.name)))?;
            drop(img.bytes);
            let image = Arc::new(image);
            let d = match img.mode {
                ImageMode::Grey { iso, inside } => grey_image_domain(image, iso, inside, rel, img.description),
                ImageMode::Labels(interp) => labeled_image_domain(image, interp, rel, img.description),
            };
            let domain = d.map_err(|e| BuildError::input(format!("{}: {}", img.name, e.message)))?;
            Ok(BuiltDomain { domain, warnings: Vec::new(), features: None, patch_names: Vec::new(), subdomain_names: Vec::new() })
        }
        DomainSpec::Surfaces { surfaces, accept_defects, weld: tol, description, features, face_borders, patch_names, subdomain_names } => {
            if surfaces.is_empty() {
                return Err(BuildError::option(format!("{description}: no surface given")));
            }
            if let Some(w) = tol {
                if !(w.is_finite() && w >= 0.0) {
                    return Err(BuildError::option(format!("the weld tolerance must be a non-negative length, got {w}")));
                }
            }
            let single = surfaces.len() == 1;
            let mut parts = Vec::with_capacity(surfaces.len());
            let mut names: PatchNames = Vec::new();
            for (si, s) in surfaces.into_iter().enumerate() {
                let (mut mesh, file_names) = match s.source {
                    SurfaceSource::Bytes { bytes, format } => {
                        read_surface_named(&bytes, format).map_err(|e| BuildError::input(format!("{}: {e}", s.name)))?
                    }
                    SurfaceSource::Mesh(m) => (checked_mesh(m, &s.name)?, Vec::new()),
                };
                // In a complex, patch ids are 1 + the input's id + 1000 per surface.
                let shift = if single { 0 } else { 1000 * si as i32 + 1 };
                names.extend(file_names.into_iter().map(|(id, n)| (id + shift, n)));
                if let Some(w) = tol {
                    mesh = welded(&mesh, w, &s.name, caller)?;
                }
                parts.push(Surface { mesh, inside: s.inside, outside: s.outside });
            }
            let mut warnings = Vec::new();
            if let Some(e) = too_small(parts.iter().flat_map(|p| p.mesh.vertices.iter().copied()), &description) {
                return Err(BuildError::input(e));
            }
            if let Some(w) = far_from_origin(parts.iter().flat_map(|p| p.mesh.vertices.iter().copied()), &description) {
                warnings.push(w);
            }
            let mut d = PolyhedralDomain::complex_with_hint(parts, accept_defects, &description, caller.accept_defects())
                .map_err(|e| BuildError::input(e.message))?;
            if accept_defects && d.defects.is_blocking() {
                warnings.push(format!("meshing despite input defects ({})", caller.accept_defects()));
            }
            if let Some(angle) = features {
                if !(angle.is_finite() && angle > 0.0 && angle < 180.0) {
                    return Err(BuildError::option(format!("the feature angle must be in (0, 180) degrees, got {angle}")));
                }
            }
            let patch_names = merged_names(names, patch_names, &d, &description)?;
            // Face borders: on one surface with two or more face ids.
            let borders = face_borders && d.has_face_ids() && d.distinct_patches().len() >= 2;
            let graph = (features.is_some() || borders).then(|| d.detect_features_with(features, borders));
            let subdomain_names = sorted(subdomain_names);
            d.set_names(patch_names.clone(), subdomain_names.clone());
            Ok(BuiltDomain { domain: Box::new(d), warnings, features: graph, patch_names, subdomain_names })
        }
    }
}

/// Names sorted by id, the last given for an id kept.
fn sorted(names: PatchNames) -> PatchNames {
    let map: std::collections::BTreeMap<i32, String> = names.into_iter().collect();
    map.into_iter().collect()
}

/// The patch names of the file(s) and those given as options (which override them), checked
/// against the domain's patches: a name for an id no triangle carries is an error.
fn merged_names(from_files: PatchNames, given: PatchNames, d: &PolyhedralDomain, description: &str) -> Result<PatchNames, BuildError> {
    if !given.is_empty() {
        let ids = d.distinct_patches();
        if !d.has_face_ids() {
            return Err(BuildError::option(format!(
                "{description}: patch names are given but the surface has no face ids: give one id per triangle (patches)"
            )));
        }
        if let Some((id, n)) = given.iter().find(|(id, _)| ids.binary_search(id).is_err()) {
            return Err(BuildError::option(format!(
                "{description}: the name '{n}' is given to face id {id}, which no triangle carries (the ids are {})",
                ids.iter().map(|i| i.to_string()).collect::<Vec<_>>().join(", ")
            )));
        }
    }
    Ok(sorted(from_files.into_iter().chain(given).collect()))
}

/// The surface welded with tolerance `w`, checked against its size.
fn welded(mesh: &TriangleMesh, w: f64, name: &str, caller: Caller) -> Result<TriangleMesh, BuildError> {
    let (mut lo, mut hi) = (crate::geometry::DVec3::splat(f64::INFINITY), crate::geometry::DVec3::splat(f64::NEG_INFINITY));
    for p in &mesh.vertices {
        lo = lo.min(*p);
        hi = hi.max(*p);
    }
    let diag = (hi - lo).length();
    if w > MAX_WELD_FRACTION * diag {
        return Err(BuildError::option(format!(
            "{} {w} is too large for {} (its bounding box diagonal is {}): welding would merge \
             vertices that are distinct parts of the shape; give a tolerance below {} (the gaps to \
             close, far smaller than any feature)",
            caller.weld(),
            name,
            crate::criteria::length(diag),
            crate::criteria::length(MAX_WELD_FRACTION * diag)
        )));
    }
    Ok(weld(mesh, w))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::DVec3;

    fn tetrahedron(indices: [[u32; 3]; 4]) -> TriangleMesh {
        TriangleMesh {
            vertices: vec![DVec3::ZERO, DVec3::X, DVec3::Y, DVec3::Z],
            triangles: indices.to_vec(),
            patches: Vec::new(),
        }
    }

    fn surfaces(mesh: TriangleMesh, accept_defects: bool, caller: Caller) -> Result<BuiltDomain, BuildError> {
        let s = SurfaceInput { source: SurfaceSource::Mesh(mesh), name: "arrays".into(), inside: 1, outside: 0 };
        build_domain(
            DomainSpec::Surfaces {
                surfaces: vec![s],
                accept_defects,
                weld: None,
                description: "arrays".into(),
                features: None,
                face_borders: true,
                patch_names: Vec::new(),
                subdomain_names: Vec::new(),
            },
            None,
            caller,
        )
    }

    #[test]
    fn a_closed_array_surface_is_a_domain() {
        let built = surfaces(tetrahedron([[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]]), false, Caller::JavaScript).unwrap();
        assert!(built.warnings.is_empty());
        assert_eq!(built.domain.label(DVec3::splat(0.1)).unwrap(), 1);
        assert_eq!(built.domain.label(DVec3::splat(0.9)).unwrap(), 0);
    }

    #[test]
    fn indices_out_of_range_are_input_errors() {
        let e = surfaces(tetrahedron([[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 4]]), false, Caller::JavaScript).err().unwrap();
        assert_eq!(e.code, ErrorCode::InvalidInput);
        assert!(e.message.contains("triangle 3 uses vertex 4, but there are 4 vertices"), "{}", e.message);
    }

    #[test]
    fn defects_say_how_to_accept_them_in_the_callers_terms() {
        let open = || TriangleMesh { triangles: vec![[0, 2, 1], [0, 1, 3]], ..tetrahedron([[0, 0, 0]; 4]) };
        let e = surfaces(open(), false, Caller::JavaScript).err().unwrap();
        assert_eq!(e.code, ErrorCode::InvalidInput);
        assert!(e.message.contains("boundary edges") && e.message.contains("pass acceptDefects: true"), "{}", e.message);
        let e = surfaces(open(), false, Caller::CommandLine).err().unwrap();
        assert!(e.message.contains("pass --accept-defects"), "{}", e.message);
        let built = surfaces(open(), true, Caller::JavaScript).unwrap();
        assert_eq!(built.warnings, vec!["meshing despite input defects (acceptDefects: true)".to_string()]);
    }

    #[test]
    fn unknown_shapes_are_option_errors() {
        let e = build_domain(DomainSpec::Implicit { name: "cube".into() }, None, Caller::JavaScript).err().unwrap();
        assert_eq!(e.code, ErrorCode::InvalidOption);
        assert!(e.message.contains("unknown implicit shape 'cube'"), "{}", e.message);
    }

    #[test]
    fn unreadable_images_are_input_errors_named_by_the_file() {
        let img = ImageInput {
            bytes: vec![1, 2, 3],
            format: Some(ImageFormat::Inr),
            name: "junk.inr".into(),
            description: "image junk.inr".into(),
            mode: ImageMode::Labels(LabelInterpolation::Smooth),
        };
        let e = build_domain(DomainSpec::Image(img), None, Caller::CommandLine).err().unwrap();
        assert_eq!(e.code, ErrorCode::InvalidInput);
        assert!(e.message.starts_with("junk.inr: "), "{}", e.message);
    }
}
