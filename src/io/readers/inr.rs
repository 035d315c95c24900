//! INR (Inrimage 4), the 3D image format of CGAL's examples and test data, plain or
//! gzip-compressed (`.inr.gz`, detected by the magic bytes `1f 8b`).
//!
//! The file is an ASCII header, `#INRIMAGE-4#{` on the first line, then `KEY=VALUE` lines,
//! padded with newlines to a multiple of 256 bytes and closed by the line `##}`; the voxels
//! follow immediately, x fastest, then y, then z. Keys read:
//!
//! | key | meaning |
//! | --- | --- |
//! | `XDIM YDIM ZDIM` | voxel counts (`ZDIM` defaults to 1) |
//! | `VDIM` | values per voxel: only 1 (the default) is supported |
//! | `TYPE` | `unsigned fixed`, `signed fixed` or `float` |
//! | `PIXSIZE` | bits per value, e.g. `8 bits`: 8/16/32 for fixed, 32/64 for float |
//! | `CPU` | byte order: `decm`, `alpha`, `pc` little endian (the default); `sun`, `sgi` big endian |
//! | `VX VY VZ` | voxel size (default 1), positive |
//! | `XO YO ZO` or `TX TY TZ` | origin, the position of voxel (0, 0, 0) (default 0) |
//!
//! Other keys (`SCALE`, ...) and lines starting with `#` are ignored. The header must end
//! within its first MiB. The data must hold exactly `XDIM * YDIM * ZDIM * PIXSIZE / 8` bytes;
//! that size is checked against the data length and [`ImageLimits`] before anything is
//! allocated, and a gzip stream is never inflated beyond it (plus one byte, to tell that it
//! is longer).

use super::gzip::{is_gzip, Inflater};
use super::text::{at_line, at_offset, empty_file, lines, parse_f64, parse_u64, show};
use super::voxels::{checked_bytes, decode, decode_owned, VoxelType};
use super::ImageLimits;
use crate::geometry::DVec3;
use crate::model::image::Image3;
use crate::io::ReadError;

const F: &str = "INR";
pub(crate) const MAGIC: &[u8] = b"#INRIMAGE-4#{";
const MAX_HEADER: usize = 1 << 20;

struct Header {
    dims: [u64; 3],
    ty: VoxelType,
    big: bool,
    spacing: DVec3,
    origin: DVec3,
    /// Data bytes.
    bytes: usize,
}

/// The offset just after the `##}` line, if `b` holds it.
fn header_end(b: &[u8]) -> Option<usize> {
    let b = &b[..b.len().min(MAX_HEADER)];
    let i = b.windows(4).position(|w| w == b"\n##}")? + 4;
    match b.get(i..) {
        Some([b'\n', ..]) => Some(i + 1),
        Some([b'\r', b'\n', ..]) => Some(i + 2),
        _ => None,
    }
}

fn parse_header(h: &[u8], limits: &ImageLimits) -> Result<Header, ReadError> {
    let mut dims: [Option<u64>; 3] = [None, None, Some(1)];
    let mut dims_line = 1;
    let mut ty_name: Option<(String, usize)> = None;
    let mut bits: Option<(u64, usize)> = None;
    let mut big = false;
    let mut spacing = DVec3::ONE;
    let mut origin = DVec3::ZERO;
    for (ln, line) in lines(h) {
        if ln == 1 {
            if !line.starts_with(MAGIC) {
                return Err(at_line(
                    F,
                    1,
                    "not an INR file: the first line must be '#INRIMAGE-4#{'",
                ));
            }
            continue;
        }
        let trimmed = line.trim_ascii();
        if trimmed.is_empty() || trimmed.starts_with(b"#") {
            continue;
        }
        let Some(eq) = trimmed.iter().position(|&c| c == b'=') else {
            return Err(at_line(
                F,
                ln,
                format!("header line '{}' is not KEY=VALUE", show(trimmed)),
            ));
        };
        let key = trimmed[..eq].trim_ascii();
        let val = trimmed[eq + 1..].trim_ascii();
        let uint = || {
            parse_u64(val).ok_or_else(|| {
                at_line(
                    F,
                    ln,
                    format!(
                        "{}='{}': expected a non-negative integer",
                        show(key),
                        show(val)
                    ),
                )
            })
        };
        let real = || {
            parse_f64(val).filter(|v| v.is_finite()).ok_or_else(|| {
                at_line(
                    F,
                    ln,
                    format!("{}='{}': expected a finite number", show(key), show(val)),
                )
            })
        };
        let positive = || {
            real().and_then(|v| {
                if v > 0.0 {
                    Ok(v)
                } else {
                    Err(at_line(
                        F,
                        ln,
                        format!("{}={v}: the voxel size must be positive", show(key)),
                    ))
                }
            })
        };
        match key {
            b"XDIM" => (dims[0], dims_line) = (Some(uint()?), ln),
            b"YDIM" => (dims[1], dims_line) = (Some(uint()?), ln),
            b"ZDIM" => (dims[2], dims_line) = (Some(uint()?), ln),
            b"VDIM" => {
                let vdim = uint()?;
                if vdim != 1 {
                    return Err(at_line(F, ln, format!("VDIM={vdim}: only scalar images (VDIM=1) are supported")));
                }
            }
            b"TYPE" => {
                let words: Vec<String> = val
                    .split(|c| c.is_ascii_whitespace())
                    .filter(|w| !w.is_empty())
                    .map(|w| String::from_utf8_lossy(w).to_ascii_lowercase())
                    .collect();
                ty_name = Some((words.join(" "), ln));
            }
            b"PIXSIZE" => {
                let n = val
                    .split(|c| c.is_ascii_whitespace())
                    .find(|w| !w.is_empty())
                    .and_then(parse_u64)
                    .ok_or_else(|| at_line(F, ln, format!("PIXSIZE='{}': expected e.g. '8 bits'", show(val))))?;
                bits = Some((n, ln));
            }
            b"CPU" => {
                big = match val.to_ascii_lowercase().as_slice() {
                    b"decm" | b"alpha" | b"pc" => false,
                    b"sun" | b"sgi" => true,
                    _ => {
                        return Err(at_line(
                            F,
                            ln,
                            format!("CPU='{}': expected decm, alpha or pc (little endian), sun or sgi (big endian)", show(val)),
                        ))
                    }
                }
            }
            b"VX" => spacing.x = positive()?,
            b"VY" => spacing.y = positive()?,
            b"VZ" => spacing.z = positive()?,
            b"XO" | b"TX" => origin.x = real()?,
            b"YO" | b"TY" => origin.y = real()?,
            b"ZO" | b"TZ" => origin.z = real()?,
            _ => {}
        }
    }
    let last = lines(h).count();
    let [Some(x), Some(y), Some(z)] = dims else {
        return Err(at_line(F, last, "the header lacks XDIM or YDIM"));
    };
    let (ty_name, ty_line) = ty_name.ok_or_else(|| at_line(F, last, "the header lacks TYPE"))?;
    let (bits, bits_line) = bits.ok_or_else(|| at_line(F, last, "the header lacks PIXSIZE"))?;
    let ty = voxel_type(&ty_name, ty_line, bits, bits_line)?;
    let bytes = checked_bytes([x, y, z], ty, limits, F, dims_line)?;
    Ok(Header {
        dims: [x, y, z],
        ty,
        big,
        spacing,
        origin,
        bytes,
    })
}

/// The voxel type of `TYPE` (its words in lower case, line `ty_line`) and `PIXSIZE` (`bits`,
/// line `bits_line`).
fn voxel_type(ty_name: &str, ty_line: usize, bits: u64, bits_line: usize) -> Result<VoxelType, ReadError> {
    Ok(match (ty_name, bits) {
        ("unsigned fixed", 8) => VoxelType::U8,
        ("unsigned fixed", 16) => VoxelType::U16,
        ("unsigned fixed", 32) => VoxelType::U32,
        ("signed fixed", 8) => VoxelType::I8,
        ("signed fixed", 16) => VoxelType::I16,
        ("signed fixed", 32) => VoxelType::I32,
        ("float", 32) => VoxelType::F32,
        ("float", 64) => VoxelType::F64,
        ("unsigned fixed" | "signed fixed" | "float", _) => {
            return Err(at_line(
                F,
                bits_line,
                format!("PIXSIZE={bits} bits is not supported for TYPE={ty_name} (8, 16 or 32 for fixed; 32 or 64 for float)"),
            ))
        }
        _ => {
            return Err(at_line(
                F,
                ty_line,
                format!("TYPE='{ty_name}': expected 'unsigned fixed', 'signed fixed' or 'float'"),
            ))
        }
    })
}

fn image(h: &Header, voxels: crate::model::image::Voxels) -> Image3 {
    Image3 {
        dims: [h.dims[0] as usize, h.dims[1] as usize, h.dims[2] as usize],
        spacing: h.spacing,
        origin: h.origin,
        voxels,
    }
}

/// Reads an INR image, plain or gzip-compressed.
///
/// # Errors
/// A [`ReadError`] when the file is empty, is not INR, its header is malformed or does not
/// end (with the header line), declares a type or `VDIM` that is not supported or more
/// voxels than `limits` allow (header line), the data is shorter or longer than declared
/// (byte offset), or the gzip stream is corrupt or inflates beyond the declared size.
pub fn read_inr(bytes: &[u8], limits: &ImageLimits) -> Result<Image3, ReadError> {
    if bytes.is_empty() {
        return Err(empty_file(F));
    }
    if is_gzip(bytes) {
        let mut inf = Inflater::new(bytes, F);
        let end = loop {
            if let Some(end) = header_end(&inf.out) {
                break end;
            }
            if inf.at_end() || inf.out.len() >= MAX_HEADER {
                if !inf
                    .out
                    .starts_with(&MAGIC[..inf.out.len().min(MAGIC.len())])
                    || inf.out.is_empty()
                {
                    return Err(at_line(F, 1, "not an INR file: the decompressed data does not start with '#INRIMAGE-4#{'"));
                }
                return Err(at_line(
                    F,
                    lines(&inf.out).count(),
                    "the header has no closing '##}' line",
                ));
            }
            // Doubling keeps the repeated search for the header's end linear.
            let n = (inf.out.len() * 2).clamp(4096, MAX_HEADER);
            inf.fill_to(n)?;
            if inf.out.len() >= MAGIC.len() && !inf.out.starts_with(MAGIC) {
                return Err(at_line(
                    F,
                    1,
                    "not an INR file: the decompressed data does not start with '#INRIMAGE-4#{'",
                ));
            }
        };
        let h = parse_header(&inf.out[..end], limits)?;
        let total = end
            .checked_add(h.bytes)
            .ok_or_else(|| at_offset(F, end as u64, "image too large"))?;
        let buf = inf.finish_exact(total, "the INR header")?;
        let voxels = decode_owned(buf, end, h.ty, h.big);
        return Ok(image(&h, voxels));
    }
    if !bytes.starts_with(MAGIC) {
        return Err(at_line(
            F,
            1,
            "not an INR file: the first line must be '#INRIMAGE-4#{'",
        ));
    }
    let end = header_end(bytes).ok_or_else(|| {
        at_line(
            F,
            lines(&bytes[..bytes.len().min(MAX_HEADER)]).count(),
            "the header has no closing '##}' line within its first MiB (truncated?)",
        )
    })?;
    let h = parse_header(&bytes[..end], limits)?;
    let have = bytes.len() - end;
    if have != h.bytes {
        return Err(at_offset(
            F,
            end as u64,
            format!(
                "the header declares {} x {} x {} voxels of {} bytes ({} bytes of data after the \
                 header at this offset) but the file has {have}: {}",
                h.dims[0],
                h.dims[1],
                h.dims[2],
                h.ty.size(),
                h.bytes,
                if have < h.bytes {
                    "truncated?"
                } else {
                    "wrong dimensions or trailing bytes"
                }
            ),
        ));
    }
    Ok(image(&h, decode(&bytes[end..], h.ty, h.big)))
}
