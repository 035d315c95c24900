//! Readers for the inputs of the polyhedral and image domains: triangle surfaces (OFF, STL,
//! OBJ, PLY) and 3D images (INR, NRRD).
//!
//! Every reader takes the file's bytes (`&[u8]`), so the same code serves files, the
//! command line and the browser (where the wasm build receives uploaded bytes), and returns
//! a [`TriangleMesh`] or an [`Image3`], or a [`ReadError`] naming the line (text) or byte
//! offset (binary) and saying what is wrong. No input makes a reader panic; the test suite
//! feeds them random bytes and truncated and mutated files to hold them to that.
//!
//! # Surfaces
//!
//! | format | module | read |
//! | --- | --- | --- |
//! | OFF | [`off`] | `OFF`, `COFF`, `NOFF`, `STOFF`, `nOFF` (n = 3) variants, extra columns ignored, `#` comments |
//! | STL | [`stl`] | binary (size `84 + 50 n`) and ASCII, told apart by content; each ASCII `solid` is a patch |
//! | OBJ | [`obj`] | `v`, `f` with `i`, `i/t`, `i//n`, `i/t/n` and negative indices; `g`/`o` groups are patches |
//! | PLY | [`ply`] | ASCII, binary little and big endian; `x y z` of any numeric type, `vertex_indices` lists |
//!
//! Polygons are triangulated by a fan from their first vertex when convex, by ear clipping in
//! their plane when not (a concave fan overlaps itself). Vertices with exactly equal
//! coordinates are merged ([`merge_exact`]; an STL cube's 36 vertex records become 8
//! vertices); [`weld`] merges within a tolerance. Triangles that merging makes degenerate (a
//! repeated index) are kept, for the domain to report: [`degenerate_triangles`] lists them.
//! Coordinates must be finite and within `±1e30` (the crate's `MAX_COORDINATE`). Indices
//! out of range are errors. Patch ids (a CAD model's faces) come from the formats' groups:
//! ASCII STL solids and OBJ `g`/`o` groups numbered from 1 in order of first appearance, a PLY
//! face property `patch`; [`read_surface_named`] also gives the groups' names. Without groups
//! a mesh's `patches` is empty.
//!
//! # Images
//!
//! | format | module | read |
//! | --- | --- | --- |
//! | INR | [`inr`] | Inrimage 4 as in CGAL's data: 256-byte-padded `KEY=VALUE` header, raw voxels; `.inr.gz` |
//! | NRRD | [`nrrd`] | attached data, `raw` or `gzip` encoding, `spacings` or diagonal `space directions`, `space origin` |
//!
//! Scalar voxels of 8, 16 or 32-bit integers or 32/64-bit floats, in either byte order, are
//! kept in their file type ([`Voxels`](crate::model::image::Voxels)), x fastest. A gzip file is
//! recognised by its magic bytes `1f 8b`, whatever its name.
//!
//! # Limits
//!
//! * Sizes declared in headers (vertex, face and element counts; image dimensions) are
//!   checked against the data that remains before anything is allocated: buffers are sized
//!   from what the bytes can hold, never from a count alone.
//! * Images are limited by [`ImageLimits`]: by default 2^31 voxels and 16 GiB of voxel data
//!   (less on 32-bit targets such as wasm32: `isize::MAX` bytes).
//! * gzip output grows only as the stream produces it and stops one byte past the size the
//!   header declares, so a small file that would inflate to gigabytes is an error, not an
//!   out-of-memory abort. Headers must end within their first MiB.
//! * Vertex counts are limited to `2^32 - 1` (indices are `u32`).
//!
//! # Detection
//!
//! [`detect_surface_format`] and [`detect_image_format`] look at the content first (the
//! `OFF` keyword, `ply`, the binary STL size rule, `solid` followed by text, OBJ statements,
//! `#INRIMAGE`, `NRRD000X`, gzip magic) and at the file name's extension only when the
//! content is not conclusive. [`read_surface`] and [`read_image`] use them when no format is
//! given.
//!
//! See also [`crate::io::off`] and the other writers.

pub mod inr;
pub mod nrrd;
pub mod obj;
pub mod off;
pub mod ply;
pub mod polylines;
pub mod stl;
pub mod weld;

mod gzip;
pub(crate) mod text;
mod voxels;

pub use inr::read_inr;
pub use nrrd::read_nrrd;
pub use obj::{read_obj, read_obj_named};
pub use off::read_off;
pub use ply::read_ply;
pub use polylines::read_polylines;
pub use stl::{read_stl, read_stl_named};
pub use weld::{degenerate_triangles, merge_exact, weld};

use crate::model::image::Image3;
use crate::io::ReadError;
use crate::model::{PatchNames, TriangleMesh};
use gzip::is_gzip;
use text::{empty_file, lines, Tokens};

/// A triangle-surface file format.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum SurfaceFormat {
    /// Object File Format (Geomview).
    Off,
    /// Stereolithography, ASCII or binary.
    Stl,
    /// Wavefront OBJ.
    Obj,
    /// Stanford polygon format, ASCII or binary.
    Ply,
}

impl SurfaceFormat {
    /// The format's usual name, e.g. `"OFF"`.
    pub fn name(self) -> &'static str {
        match self {
            SurfaceFormat::Off => "OFF",
            SurfaceFormat::Stl => "STL",
            SurfaceFormat::Obj => "OBJ",
            SurfaceFormat::Ply => "PLY",
        }
    }

    /// The format of a file name's extension (`.off`, `.stl`, `.obj`, `.ply`, any case), or
    /// of a bare format name (`"off"`).
    pub fn from_file_name(name: &str) -> Option<SurfaceFormat> {
        let ext = name.rsplit('.').next().unwrap_or(name).to_ascii_lowercase();
        Some(match ext.as_str() {
            "off" => SurfaceFormat::Off,
            "stl" => SurfaceFormat::Stl,
            "obj" => SurfaceFormat::Obj,
            "ply" => SurfaceFormat::Ply,
            _ => return None,
        })
    }
}

/// A 3D image file format (either may be gzip-compressed as a whole).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum ImageFormat {
    /// Inrimage 4 (`.inr`, `.inr.gz`).
    Inr,
    /// NRRD with attached data (`.nrrd`).
    Nrrd,
}

impl ImageFormat {
    /// The format's usual name, e.g. `"INR"`.
    pub fn name(self) -> &'static str {
        match self {
            ImageFormat::Inr => "INR",
            ImageFormat::Nrrd => "NRRD",
        }
    }

    /// The format of a file name's extension (`.inr`, `.inr.gz`, `.nrrd`, `.nhdr`, any
    /// case), or of a bare format name (`"inr"`).
    pub fn from_file_name(name: &str) -> Option<ImageFormat> {
        let lower = name.to_ascii_lowercase();
        let stem = lower.strip_suffix(".gz").unwrap_or(&lower);
        let ext = stem.rsplit('.').next().unwrap_or(stem);
        Some(match ext {
            "inr" => ImageFormat::Inr,
            "nrrd" | "nhdr" => ImageFormat::Nrrd,
            _ => return None,
        })
    }
}

/// Memory limits for images, checked against the header before anything is allocated.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct ImageLimits {
    /// The largest number of voxels accepted (default 2^31).
    pub max_voxels: u64,
    /// The largest voxel data size in bytes (default 16 GiB, at most `isize::MAX`).
    pub max_bytes: u64,
}

impl Default for ImageLimits {
    fn default() -> Self {
        ImageLimits {
            max_voxels: 1 << 31,
            max_bytes: (1u64 << 34).min(isize::MAX as u64),
        }
    }
}

/// The surface format of a file, from its content, else from `file_name`'s extension.
///
/// Content rules, in order: the binary STL size rule (`84 + 50 n` bytes, `n` at byte 80);
/// a first line `ply`; an OFF keyword (`OFF`, `COFF`, `NOFF`, ...) as the first token;
/// `solid` followed by text (ASCII STL); an OBJ statement (`v`, `vn`, `vt`, `f`, `g`, `o`,
/// `s`, `mtllib`, `usemtl`, ...) as the first statement. `None` when neither content nor name
/// tells (gzip-compressed surfaces are not read).
pub fn detect_surface_format(bytes: &[u8], file_name: Option<&str>) -> Option<SurfaceFormat> {
    detect_surface_content(bytes).or_else(|| file_name.and_then(SurfaceFormat::from_file_name))
}

fn detect_surface_content(b: &[u8]) -> Option<SurfaceFormat> {
    if b.is_empty() || is_gzip(b) {
        return None;
    }
    if stl::binary_size_matches(b) {
        return Some(SurfaceFormat::Stl);
    }
    let head = &b[..b.len().min(1 << 16)];
    if lines(head)
        .next()
        .is_some_and(|(_, l)| l.trim_ascii() == b"ply")
    {
        return Some(SurfaceFormat::Ply);
    }
    if Tokens::new(&head[..head.len().min(4096)], 1, true)
        .next_token()
        .is_some_and(|t| off::off_keyword(t).is_some())
    {
        return Some(SurfaceFormat::Off);
    }
    if stl::looks_ascii(b) {
        return Some(SurfaceFormat::Stl);
    }
    for (_, line) in lines(head) {
        let line = line.split(|&c| c == b'#').next().unwrap_or(line);
        let Some(kw) = line.split(|&c| text::is_space(c)).find(|t| !t.is_empty()) else {
            continue;
        };
        return match kw {
            b"v" | b"vn" | b"vt" | b"vp" | b"f" | b"fo" | b"g" | b"o" | b"s" | b"l" | b"p"
            | b"mtllib" | b"usemtl" => Some(SurfaceFormat::Obj),
            _ => None,
        };
    }
    None
}

/// The image format of a file, from its content (after inflating the first bytes of a gzip
/// file): `#INRIMAGE` or `NRRD000X`; else from `file_name`'s extension.
pub fn detect_image_format(bytes: &[u8], file_name: Option<&str>) -> Option<ImageFormat> {
    let inflated;
    let head: &[u8] = if is_gzip(bytes) {
        inflated = gzip::peek(bytes, 64);
        &inflated
    } else {
        &bytes[..bytes.len().min(64)]
    };
    if head.starts_with(b"#INRIMAGE") {
        Some(ImageFormat::Inr)
    } else if nrrd::is_nrrd(head) {
        Some(ImageFormat::Nrrd)
    } else {
        file_name.and_then(ImageFormat::from_file_name)
    }
}

/// Reads a triangle surface in `format`, or in the format detected from the content when
/// `None` (see [`detect_surface_format`]; pass its result to use a file name too).
///
/// # Errors
/// The reader's [`ReadError`]; or, with `format` `None`, an error when the file is empty,
/// gzip-compressed, or not recognisably OFF, STL, OBJ or PLY.
pub fn read_surface(
    bytes: &[u8],
    format: Option<SurfaceFormat>,
) -> Result<TriangleMesh, ReadError> {
    read_surface_named(bytes, format).map(|(m, _)| m)
}

/// As [`read_surface`], with the names of the patches the file gives (OBJ groups, ASCII STL
/// solids).
///
/// # Errors
/// As [`read_surface`].
pub fn read_surface_named(bytes: &[u8], format: Option<SurfaceFormat>) -> Result<(TriangleMesh, PatchNames), ReadError> {
    let format =
        match format.or_else(|| detect_surface_format(bytes, None)) {
            Some(f) => f,
            None if bytes.is_empty() => return Err(empty_file("surface")),
            None if is_gzip(bytes) => return Err(text::at_offset(
                "surface",
                0,
                "the file is gzip-compressed: decompress it first (surfaces are read uncompressed)",
            )),
            None => {
                return Err(text::at_offset(
                    "surface",
                    0,
                    "unrecognised surface format: expected OFF, STL, OBJ or PLY (name the format \
                 explicitly if the content is unusual)",
                ))
            }
        };
    match format {
        SurfaceFormat::Off => read_off(bytes).map(|m| (m, Vec::new())),
        SurfaceFormat::Stl => read_stl_named(bytes),
        SurfaceFormat::Obj => read_obj_named(bytes),
        SurfaceFormat::Ply => read_ply(bytes).map(|m| (m, Vec::new())),
    }
}

/// Reads a 3D image in `format`, or in the format detected from the content when `None`,
/// with the default [`ImageLimits`].
///
/// # Errors
/// As [`read_image_with_limits`].
pub fn read_image(bytes: &[u8], format: Option<ImageFormat>) -> Result<Image3, ReadError> {
    read_image_with_limits(bytes, format, &ImageLimits::default())
}

/// Reads a 3D image in `format` (detected from the content when `None`) within `limits`.
///
/// # Errors
/// The reader's [`ReadError`]; or, with `format` `None`, an error when the file is empty or
/// not recognisably INR or NRRD.
pub fn read_image_with_limits(
    bytes: &[u8],
    format: Option<ImageFormat>,
    limits: &ImageLimits,
) -> Result<Image3, ReadError> {
    let format = match format.or_else(|| detect_image_format(bytes, None)) {
        Some(f) => f,
        None if bytes.is_empty() => return Err(empty_file("image")),
        None => {
            return Err(text::at_offset(
                "image",
                0,
                "unrecognised image format: expected INR (#INRIMAGE-4#{) or NRRD (NRRD000X), \
                 possibly gzip-compressed",
            ))
        }
    };
    match format {
        ImageFormat::Inr => read_inr(bytes, limits),
        ImageFormat::Nrrd => read_nrrd(bytes, limits),
    }
}
