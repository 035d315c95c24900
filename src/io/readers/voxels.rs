//! Raw voxel data: element types, size checks against [`ImageLimits`], decoding with an
//! endianness, and axis flips.

use super::text::at_line;
use super::ImageLimits;
use crate::model::image::Voxels;
use crate::io::ReadError;

/// The element type of a voxel.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum VoxelType {
    U8,
    I8,
    U16,
    I16,
    U32,
    I32,
    F32,
    F64,
}

impl VoxelType {
    /// Bytes per voxel.
    pub(crate) fn size(self) -> usize {
        match self {
            VoxelType::U8 | VoxelType::I8 => 1,
            VoxelType::U16 | VoxelType::I16 => 2,
            VoxelType::U32 | VoxelType::I32 | VoxelType::F32 => 4,
            VoxelType::F64 => 8,
        }
    }
}

/// Checks `dims` (each at least 1) of voxels of type `ty` against `limits` and the address
/// space; returns the number of data bytes. Nothing is allocated.
pub(crate) fn checked_bytes(
    dims: [u64; 3],
    ty: VoxelType,
    limits: &ImageLimits,
    format: &'static str,
    line: usize,
) -> Result<usize, ReadError> {
    let [x, y, z] = dims;
    if x == 0 || y == 0 || z == 0 {
        return Err(at_line(
            format,
            line,
            format!("image dimensions {x} x {y} x {z}: each must be at least 1"),
        ));
    }
    let n = x.checked_mul(y).and_then(|v| v.checked_mul(z));
    let n = match n {
        Some(n) if n <= limits.max_voxels => n,
        _ => {
            return Err(at_line(
                format,
                line,
                format!(
                    "image of {x} x {y} x {z} voxels exceeds the limit of {} voxels (ImageLimits::max_voxels)",
                    limits.max_voxels
                ),
            ))
        }
    };
    let bytes = n.checked_mul(ty.size() as u64);
    match bytes {
        Some(b) if b <= limits.max_bytes && b <= isize::MAX as u64 => Ok(b as usize),
        _ => Err(at_line(
            format,
            line,
            format!(
                "image of {n} voxels of {} bytes exceeds the memory limit of {} bytes (ImageLimits::max_bytes)",
                ty.size(),
                limits.max_bytes.min(isize::MAX as u64)
            ),
        )),
    }
}

/// Decodes `raw` (a whole number of voxels of type `ty`, little or big endian).
pub(crate) fn decode(raw: &[u8], ty: VoxelType, big: bool) -> Voxels {
    macro_rules! conv {
        ($t:ty) => {{
            const N: usize = std::mem::size_of::<$t>();
            raw.chunks_exact(N)
                .map(|c| {
                    let mut a = [0u8; N];
                    a.copy_from_slice(c);
                    if big {
                        <$t>::from_be_bytes(a)
                    } else {
                        <$t>::from_le_bytes(a)
                    }
                })
                .collect()
        }};
    }
    match ty {
        VoxelType::U8 => Voxels::U8(raw.to_vec()),
        VoxelType::I8 => Voxels::I8(raw.iter().map(|&b| b as i8).collect()),
        VoxelType::U16 => Voxels::U16(conv!(u16)),
        VoxelType::I16 => Voxels::I16(conv!(i16)),
        VoxelType::U32 => Voxels::U32(conv!(u32)),
        VoxelType::I32 => Voxels::I32(conv!(i32)),
        VoxelType::F32 => Voxels::F32(conv!(f32)),
        VoxelType::F64 => Voxels::F64(conv!(f64)),
    }
}

/// Decodes the voxels at `buf[start..]` of an owned buffer; 8-bit data reuses the buffer.
pub(crate) fn decode_owned(mut buf: Vec<u8>, start: usize, ty: VoxelType, big: bool) -> Voxels {
    if ty == VoxelType::U8 {
        buf.drain(..start);
        buf.shrink_to_fit();
        Voxels::U8(buf)
    } else {
        decode(&buf[start..], ty, big)
    }
}

/// Reverses the order of the voxels along `axis` (0 = x) of an image of `dims`, x fastest.
pub(crate) fn flip(voxels: &mut Voxels, dims: [usize; 3], axis: usize) {
    fn go<T>(v: &mut [T], [nx, ny, nz]: [usize; 3], axis: usize) {
        let idx = |i: usize, j: usize, k: usize| (k * ny + j) * nx + i;
        match axis {
            0 => {
                for row in v.chunks_exact_mut(nx) {
                    row.reverse();
                }
            }
            1 => {
                for k in 0..nz {
                    for j in 0..ny / 2 {
                        for i in 0..nx {
                            v.swap(idx(i, j, k), idx(i, ny - 1 - j, k));
                        }
                    }
                }
            }
            _ => {
                let slice = nx * ny;
                for k in 0..nz / 2 {
                    let (a, b) = v.split_at_mut((nz - 1 - k) * slice);
                    a[k * slice..(k + 1) * slice].swap_with_slice(&mut b[..slice]);
                }
            }
        }
    }
    match voxels {
        Voxels::U8(v) => go(v, dims, axis),
        Voxels::I8(v) => go(v, dims, axis),
        Voxels::U16(v) => go(v, dims, axis),
        Voxels::I16(v) => go(v, dims, axis),
        Voxels::U32(v) => go(v, dims, axis),
        Voxels::I32(v) => go(v, dims, axis),
        Voxels::F32(v) => go(v, dims, axis),
        Voxels::F64(v) => go(v, dims, axis),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn flips_each_axis() {
        let dims = [2, 3, 2];
        let base: Vec<u8> = (0..12).collect();
        for axis in 0..3 {
            let mut v = Voxels::U8(base.clone());
            flip(&mut v, dims, axis);
            let Voxels::U8(f) = &v else { unreachable!() };
            for k in 0..2 {
                for j in 0..3 {
                    for i in 0..2 {
                        let mut s = [i, j, k];
                        s[axis] = dims[axis] - 1 - s[axis];
                        assert_eq!(f[(k * 3 + j) * 2 + i], base[(s[2] * 3 + s[1]) * 2 + s[0]]);
                    }
                }
            }
        }
    }

    #[test]
    fn decodes_both_endians() {
        let v = decode(&[1, 2, 3, 4], VoxelType::U16, false);
        assert_eq!(v, Voxels::U16(vec![0x0201, 0x0403]));
        let v = decode(&[1, 2, 3, 4], VoxelType::U16, true);
        assert_eq!(v, Voxels::U16(vec![0x0102, 0x0304]));
    }
}
