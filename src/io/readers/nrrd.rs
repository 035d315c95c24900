//! NRRD (Nearly Raw Raster Data, Teem) with attached data, raw or gzip-encoded; the whole
//! file may also be gzip-compressed.
//!
//! The header is `NRRD000X` (X from 1 to 5), then `field: value` lines (`#` comments and
//! `key:=value` pairs ignored) up to a blank line; the data follows it. Fields read:
//!
//! | field | accepted |
//! | --- | --- |
//! | `type` | the signed/unsigned 8, 16, 32-bit integer names (`uchar`, `unsigned char`, `uint8`, `uint8_t`, `short`, `int16`, `ushort`, `int`, `uint`, ...), `float`, `double` |
//! | `dimension` | 3 |
//! | `sizes` | three positive integers, x fastest |
//! | `endian` | `little` or `big` (required for types wider than a byte) |
//! | `encoding` | `raw`, `gzip` or `gz` |
//! | `spacings` | three positive numbers |
//! | `space directions` | three vectors `(a,b,c)`: must be diagonal; a negative diagonal entry flips that axis (the voxels are reordered and the origin moved, so the spacing is positive) |
//! | `space origin` | `(x,y,z)`, the position of voxel (0, 0, 0) |
//!
//! Detached data (`data file:`), `line skip`/`byte skip`, other encodings (`ascii`, `hex`,
//! `bzip2`), 64-bit integer types and non-axis-aligned `space directions` are errors saying
//! so. Other fields (`kinds`, `space`, `units`, `centers`, ...) are ignored. The data size
//! implied by `type` and `sizes` is checked against [`ImageLimits`] and the data (raw) before
//! anything is allocated; a gzip stream is never inflated beyond it plus one byte.

use super::gzip::{gunzip_exact, is_gzip, Inflater};
use super::text::{at_line, at_offset, empty_file, lines, parse_u64, show};
use super::voxels::{checked_bytes, decode, flip, VoxelType};
use super::ImageLimits;
use crate::geometry::DVec3;
use crate::model::image::Image3;
use crate::io::ReadError;

const F: &str = "NRRD";
const MAX_HEADER: usize = 1 << 20;

struct Header {
    dims: [u64; 3],
    ty: VoxelType,
    big: bool,
    gzip: bool,
    spacing: DVec3,
    origin: DVec3,
    /// Axes whose direction is negative.
    flips: [bool; 3],
    bytes: usize,
}

/// Is `b` the start of a NRRD file (`NRRD000` and a digit)?
pub(crate) fn is_nrrd(b: &[u8]) -> bool {
    b.len() >= 8 && b.starts_with(b"NRRD000") && b[7].is_ascii_digit()
}

/// The offset just after the blank line that ends the header, if `b` holds it.
fn header_end(b: &[u8]) -> Option<usize> {
    let b = &b[..b.len().min(MAX_HEADER)];
    let mut pos = 0;
    while pos < b.len() {
        let nl = pos + b[pos..].iter().position(|&c| c == b'\n')?;
        let line = &b[pos..nl];
        if line.is_empty() || line == b"\r" {
            return Some(nl + 1);
        }
        pos = nl + 1;
    }
    None
}

fn parse_type(v: &str) -> Option<VoxelType> {
    Some(match v {
        "signed char" | "int8" | "int8_t" => VoxelType::I8,
        "uchar" | "unsigned char" | "uint8" | "uint8_t" => VoxelType::U8,
        "short" | "short int" | "signed short" | "signed short int" | "int16" | "int16_t" => {
            VoxelType::I16
        }
        "ushort" | "unsigned short" | "unsigned short int" | "uint16" | "uint16_t" => {
            VoxelType::U16
        }
        "int" | "signed int" | "int32" | "int32_t" => VoxelType::I32,
        "uint" | "unsigned int" | "uint32" | "uint32_t" => VoxelType::U32,
        "float" => VoxelType::F32,
        "double" => VoxelType::F64,
        _ => return None,
    })
}

/// Parses `(a,b,c)`.
fn parse_vector(v: &str) -> Option<[f64; 3]> {
    let inner = v.trim().strip_prefix('(')?.strip_suffix(')')?;
    let mut out = [0.0; 3];
    let mut it = inner.split(',');
    for o in &mut out {
        *o = it.next()?.trim().parse().ok()?;
    }
    if it.next().is_some() || out.iter().any(|x: &f64| !x.is_finite()) {
        return None;
    }
    Some(out)
}

fn parse_header(h: &[u8], limits: &ImageLimits) -> Result<Header, ReadError> {
    let mut fields = Fields::default();
    let mut last = 1;
    for (ln, line) in lines(h) {
        last = ln;
        if ln == 1 {
            if !is_nrrd(line) {
                return Err(at_line(
                    F,
                    1,
                    "not a NRRD file: the first line must be NRRD0001 to NRRD0005",
                ));
            }
            continue;
        }
        if line.is_empty() {
            break;
        }
        if line.starts_with(b"#") {
            continue;
        }
        let text = String::from_utf8_lossy(line);
        if let Some(i) = text.find(":=") {
            if !text[..i].contains(':') {
                continue; // key/value pair
            }
        }
        let Some((field, value)) = text.split_once(':') else {
            return Err(at_line(
                F,
                ln,
                format!("header line '{}' is not 'field: value'", show(line)),
            ));
        };
        let field = field.trim().to_ascii_lowercase();
        let value = value.trim();
        fields.read(&field, value, ln)?;
    }
    fields.finish(last, limits)
}

/// The header's fields read so far.
struct Fields {
    ty: Option<VoxelType>,
    dim_ok: bool,
    sizes: Option<([u64; 3], usize)>,
    endian: Option<bool>,
    gzip: bool,
    spacing: DVec3,
    origin: DVec3,
    flips: [bool; 3],
}

impl Default for Fields {
    fn default() -> Self {
        Fields {
            ty: None,
            dim_ok: false,
            sizes: None,
            endian: None,
            gzip: false,
            spacing: DVec3::ONE,
            origin: DVec3::ZERO,
            flips: [false; 3],
        }
    }
}

impl Fields {
    /// Reads the line `field: value` (line `ln`; `field` in lower case).
    fn read(&mut self, field: &str, value: &str, ln: usize) -> Result<(), ReadError> {
        let err = |m: String| at_line(F, ln, m);
        match field {
            "type" => {
                let v = value.to_ascii_lowercase();
                self.ty = Some(parse_type(&v).ok_or_else(|| {
                    err(format!(
                        "type '{}' is not supported (8, 16 or 32-bit integers, float or double)",
                        show(value.as_bytes())
                    ))
                })?);
            }
            "dimension" => {
                if value != "3" {
                    return Err(err(format!(
                        "dimension {}: only 3D scalar images are supported",
                        show(value.as_bytes())
                    )));
                }
                self.dim_ok = true;
            }
            "sizes" => {
                let v: Vec<u64> = value
                    .split_whitespace()
                    .filter_map(|s| parse_u64(s.as_bytes()))
                    .collect();
                if v.len() != 3 || value.split_whitespace().count() != 3 {
                    return Err(err(format!(
                        "sizes '{}': expected three integers",
                        show(value.as_bytes())
                    )));
                }
                self.sizes = Some(([v[0], v[1], v[2]], ln));
            }
            "endian" => {
                self.endian = Some(match value {
                    "little" => false,
                    "big" => true,
                    _ => {
                        return Err(err(format!(
                            "endian '{}': expected little or big",
                            show(value.as_bytes())
                        )))
                    }
                })
            }
            "encoding" => {
                self.gzip = match value {
                    "raw" => false,
                    "gzip" | "gz" => true,
                    _ => {
                        return Err(err(format!(
                            "encoding '{}' is not supported: use raw or gzip",
                            show(value.as_bytes())
                        )))
                    }
                }
            }
            "spacings" => {
                let v: Vec<f64> = value
                    .split_whitespace()
                    .filter_map(|s| s.parse().ok())
                    .collect();
                if v.len() != 3
                    || value.split_whitespace().count() != 3
                    || v.iter().any(|x| !(x.is_finite() && *x > 0.0))
                {
                    return Err(err(format!(
                        "spacings '{}': expected three positive numbers",
                        show(value.as_bytes())
                    )));
                }
                self.spacing = DVec3::new(v[0], v[1], v[2]);
            }
            "space directions" => self.space_directions(value, ln)?,
            "space origin" => {
                let v = parse_vector(value).ok_or_else(|| {
                    err(format!(
                        "space origin '{}': expected (x,y,z)",
                        show(value.as_bytes())
                    ))
                })?;
                self.origin = DVec3::from_array(v);
            }
            "data file" | "datafile" => {
                return Err(err(format!(
                    "detached data file '{}' is not supported: the voxels must follow the header \
                     in the same file (save as .nrrd, not .nhdr)",
                    show(value.as_bytes())
                )));
            }
            "line skip" | "lineskip" | "byte skip" | "byteskip" if value != "0" => {
                return Err(err(format!("{field} is not supported")));
            }
            _ => {}
        }
        Ok(())
    }

    /// `space directions: (a,b,c) (d,e,f) (g,h,i)`: diagonal only; a negative entry flips
    /// its axis.
    fn space_directions(&mut self, value: &str, ln: usize) -> Result<(), ReadError> {
        let err = |m: String| at_line(F, ln, m);
        let parts: Vec<&str> = value.split_whitespace().collect();
        // Vectors may contain spaces after commas: split on ')' instead.
        let vecs: Vec<String> = value
            .split_inclusive(')')
            .map(|s| s.trim().to_string())
            .filter(|s| !s.is_empty())
            .collect();
        if parts.contains(&"none") {
            return Err(err("space directions with 'none': only 3D images whose three axes are spatial are supported".into()));
        }
        let v: Option<Vec<[f64; 3]>> = vecs.iter().map(|s| parse_vector(s)).collect();
        let Some(v) = v.filter(|v| v.len() == 3) else {
            return Err(err(format!(
                "space directions '{}': expected three vectors (a,b,c)",
                show(value.as_bytes())
            )));
        };
        for (a, d) in v.iter().enumerate() {
            for (b, &x) in d.iter().enumerate() {
                if a != b && x != 0.0 {
                    return Err(err(
                        "space directions are not axis-aligned (a rotated or sheared image): \
                         resample it to an axis-aligned grid first"
                            .into(),
                    ));
                }
            }
            if d[a] == 0.0 {
                return Err(err(format!("space direction {a} is zero")));
            }
            self.spacing[a] = d[a].abs();
            self.flips[a] = d[a] < 0.0;
        }
        Ok(())
    }

    /// The header from the fields read (`last`: the header's last line, for messages).
    fn finish(self, last: usize, limits: &ImageLimits) -> Result<Header, ReadError> {
        let Fields { ty, dim_ok, sizes, endian, gzip, spacing, mut origin, flips } = self;
        let ty = ty.ok_or_else(|| at_line(F, last, "the header lacks 'type'"))?;
        if !dim_ok {
            return Err(at_line(F, last, "the header lacks 'dimension: 3'"));
        }
        let (dims, sizes_line) = sizes.ok_or_else(|| at_line(F, last, "the header lacks 'sizes'"))?;
        let big = match endian {
            Some(b) => b,
            None if ty.size() == 1 => false,
            None => {
                return Err(at_line(
                    F,
                    last,
                    "the header lacks 'endian' (needed for types wider than a byte)",
                ))
            }
        };
        for (a, &f) in flips.iter().enumerate() {
            if f {
                origin[a] -= (dims[a].saturating_sub(1)) as f64 * spacing[a];
            }
        }
        if !origin.is_finite() {
            return Err(at_line(F, last, "the space origin is not finite"));
        }
        let bytes = checked_bytes(dims, ty, limits, F, sizes_line)?;
        Ok(Header {
            dims,
            ty,
            big,
            gzip,
            spacing,
            origin,
            flips,
            bytes,
        })
    }
}

/// Reads a NRRD image (attached data, raw or gzip encoding; the whole file may be gzipped).
///
/// # Errors
/// A [`ReadError`] when the file is empty, is not NRRD, the header is malformed, lacks a
/// required field or asks for something unsupported (detached data, another encoding,
/// rotated axes; with the header line), declares more voxels than `limits` allow, or the data
/// is shorter or longer than declared or its gzip stream corrupt (byte offset).
pub fn read_nrrd(bytes: &[u8], limits: &ImageLimits) -> Result<Image3, ReadError> {
    if bytes.is_empty() {
        return Err(empty_file(F));
    }
    if is_gzip(bytes) {
        // The whole file is compressed: inflate the header, then the rest within the bound the
        // header implies.
        let mut inf = Inflater::new(bytes, F);
        let end = loop {
            if inf.out.len() >= 8 && !is_nrrd(&inf.out) {
                return Err(at_line(
                    F,
                    1,
                    "not a NRRD file: the decompressed data does not start with NRRD000X",
                ));
            }
            if let Some(end) = header_end(&inf.out) {
                break end;
            }
            if inf.at_end() || inf.out.len() >= MAX_HEADER {
                return Err(at_line(
                    F,
                    lines(&inf.out).count().max(1),
                    "the header has no blank line ending it (a detached header?)",
                ));
            }
            // Doubling keeps the repeated search for the header's end linear.
            let n = (inf.out.len() * 2).clamp(4096, MAX_HEADER);
            inf.fill_to(n)?;
        };
        let h = parse_header(&inf.out[..end], limits)?;
        let total = if h.gzip {
            // Compressed data inside: bounded by the limit on its raw size (deflate never
            // expands data by more than a small fraction).
            end.saturating_add(h.bytes)
                .saturating_add(h.bytes / 8 + (1 << 16))
        } else {
            end.saturating_add(h.bytes)
        };
        inf.fill_to(total.saturating_add(1))?;
        if inf.out.len() > total {
            return Err(at_offset(F, 0, format!("the gzip-compressed file inflates beyond the {total} bytes its header implies: stopped there (a corrupt header or a gzip bomb)")));
        }
        let buf = std::mem::take(&mut inf.out);
        return finish(&h, &buf, end);
    }
    if !is_nrrd(bytes) {
        return Err(at_line(
            F,
            1,
            "not a NRRD file: the first line must be NRRD0001 to NRRD0005",
        ));
    }
    let end = header_end(bytes).ok_or_else(|| {
        at_line(
            F,
            lines(&bytes[..bytes.len().min(MAX_HEADER)]).count(),
            "the header has no blank line ending it: a detached header (.nhdr) is not supported, \
             the data must follow the header in the same file",
        )
    })?;
    let h = parse_header(&bytes[..end], limits)?;
    finish(&h, bytes, end)
}

fn finish(h: &Header, bytes: &[u8], end: usize) -> Result<Image3, ReadError> {
    let data = &bytes[end..];
    let mut voxels = if h.gzip {
        let raw = gunzip_exact(data, h.bytes, F, "the NRRD header").map_err(|e| ReadError {
            offset: e.offset.map(|o| o + end as u64),
            ..e
        })?;
        decode(&raw, h.ty, h.big)
    } else {
        if data.len() != h.bytes {
            return Err(at_offset(
                F,
                end as u64,
                format!(
                    "the header declares {} x {} x {} voxels of {} bytes ({} bytes of data after \
                     the header at this offset) but the file has {}: {}",
                    h.dims[0],
                    h.dims[1],
                    h.dims[2],
                    h.ty.size(),
                    h.bytes,
                    data.len(),
                    if data.len() < h.bytes {
                        "truncated?"
                    } else {
                        "wrong sizes or trailing bytes"
                    }
                ),
            ));
        }
        decode(data, h.ty, h.big)
    };
    let dims = [h.dims[0] as usize, h.dims[1] as usize, h.dims[2] as usize];
    for (a, &f) in h.flips.iter().enumerate() {
        if f {
            flip(&mut voxels, dims, a);
        }
    }
    Ok(Image3 {
        dims,
        spacing: h.spacing,
        origin: h.origin,
        voxels,
    })
}
