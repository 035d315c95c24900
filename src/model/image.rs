//! 3D images (INR, NRRD): voxel values with spacing and origin.

use crate::geometry::DVec3;

/// Voxel values, stored once in their file type.
#[derive(Clone, Debug, PartialEq)]
pub enum Voxels {
    /// Unsigned 8-bit.
    U8(Vec<u8>),
    /// Signed 8-bit.
    I8(Vec<i8>),
    /// Unsigned 16-bit.
    U16(Vec<u16>),
    /// Signed 16-bit.
    I16(Vec<i16>),
    /// Unsigned 32-bit.
    U32(Vec<u32>),
    /// Signed 32-bit.
    I32(Vec<i32>),
    /// 32-bit float.
    F32(Vec<f32>),
    /// 64-bit float.
    F64(Vec<f64>),
}

impl Voxels {
    /// Number of voxels.
    pub fn len(&self) -> usize {
        match self {
            Voxels::U8(v) => v.len(),
            Voxels::I8(v) => v.len(),
            Voxels::U16(v) => v.len(),
            Voxels::I16(v) => v.len(),
            Voxels::U32(v) => v.len(),
            Voxels::I32(v) => v.len(),
            Voxels::F32(v) => v.len(),
            Voxels::F64(v) => v.len(),
        }
    }

    /// Is it empty?
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Value of voxel `i` as f64.
    #[inline]
    pub fn get(&self, i: usize) -> f64 {
        match self {
            Voxels::U8(v) => v[i] as f64,
            Voxels::I8(v) => v[i] as f64,
            Voxels::U16(v) => v[i] as f64,
            Voxels::I16(v) => v[i] as f64,
            Voxels::U32(v) => v[i] as f64,
            Voxels::I32(v) => v[i] as f64,
            Voxels::F32(v) => v[i] as f64,
            Voxels::F64(v) => v[i],
        }
    }
}

/// A 3D image: `dims[0] * dims[1] * dims[2]` voxels, x fastest. Voxel `(i, j, k)` is
/// centered at `origin + (i, j, k) * spacing`.
#[derive(Clone, Debug, PartialEq)]
pub struct Image3 {
    /// Voxel counts along x, y, z.
    pub dims: [usize; 3],
    /// Voxel size along x, y, z.
    pub spacing: DVec3,
    /// Position of voxel (0, 0, 0).
    pub origin: DVec3,
    /// Values, x fastest, then y, then z.
    pub voxels: Voxels,
}

impl Image3 {
    /// Value of voxel `(i, j, k)`.
    #[inline]
    pub fn at(&self, i: usize, j: usize, k: usize) -> f64 {
        self.voxels.get((k * self.dims[1] + j) * self.dims[0] + i)
    }
}
