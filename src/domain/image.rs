//! 3D image domains (CGAL's labeled-image and grey-level-image mesh domains).
//!
//! * A labeled (segmented) image gives a multi-domain: the voxel label is the subdomain (0 =
//!   outside), so all interfaces between labels come out of one refinement. Labels between
//!   voxel centers are interpolated either by the nearest voxel or, as CGAL does for labeled
//!   images, by the label with the largest total trilinear weight among the 8 surrounding
//!   voxels ("smooth").
//! * A grey-level image with an iso-value: trilinear interpolation of the values; the inside
//!   is where the value is above (or below) the iso-value.
//!
//! Voxel `(i, j, k)` is centered at `origin + (i, j, k) * spacing`. Outside the image the
//! label is 0. A labeled image is held once, in bricks of 8^3 voxels where a brick of a single
//! label is stored as that label only (segmented images are mostly uniform: the liver example
//! shrinks from 25 MB to a few MB); the decoded image is released once compacted.

use super::labeled::{Bounds, LabeledDomain};
use super::*;
use crate::model::image::Image3;
use std::sync::Arc;

/// How labels are interpolated between voxel centers.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum LabelInterpolation {
    /// The label of the nearest voxel.
    Nearest,
    /// The label with the largest total trilinear weight among the 8 surrounding voxels
    /// (CGAL's labeled-image interpolation): smoother interfaces.
    Smooth,
}

/// Which side of the iso-value is inside.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Inside {
    /// Values above the iso-value are inside.
    Above,
    /// Values below the iso-value are inside.
    Below,
}

const B: usize = 8;

/// Storage of the non-uniform bricks, in the smallest integer type that holds every label.
enum BrickData {
    U8(Vec<u8>),
    U16(Vec<u16>),
    I32(Vec<i32>),
}

/// A labeled image in 8^3 bricks: uniform bricks keep one label, the others their voxels.
pub struct BrickedLabels {
    dims: [usize; 3],
    nb: [usize; 3],
    spacing: DVec3,
    origin: DVec3,
    /// Per brick: `u32::MAX` when uniform, else the index of its block in `data`.
    offsets: Vec<u32>,
    /// Per brick: its label when uniform.
    uniform: Vec<i32>,
    data: BrickData,
}

impl BrickedLabels {
    /// Compacts the labels (voxel values as integers) of `img`.
    pub fn new(img: &Image3) -> Self {
        let nb = [img.dims[0].div_ceil(B), img.dims[1].div_ceil(B), img.dims[2].div_ceil(B)];
        let nbricks = nb[0] * nb[1] * nb[2];
        let (mut lo, mut hi) = (i64::MAX, i64::MIN);
        for i in 0..img.voxels.len() {
            let v = img.voxels.get(i) as i64;
            lo = lo.min(v);
            hi = hi.max(v);
        }
        let mut offsets = vec![u32::MAX; nbricks];
        let mut uniform = vec![0i32; nbricks];
        let mut data = if lo >= 0 && hi <= u8::MAX as i64 {
            BrickData::U8(Vec::new())
        } else if lo >= 0 && hi <= u16::MAX as i64 {
            BrickData::U16(Vec::new())
        } else {
            BrickData::I32(Vec::new())
        };
        let mut nblocks = 0u32;
        let mut block = vec![0i32; B * B * B];
        for bz in 0..nb[2] {
            for by in 0..nb[1] {
                for bx in 0..nb[0] {
                    let b = (bz * nb[1] + by) * nb[0] + bx;
                    let mut first = None;
                    let mut same = true;
                    for z in 0..B {
                        for y in 0..B {
                            for x in 0..B {
                                let (i, j, k) = (bx * B + x, by * B + y, bz * B + z);
                                let v = if i < img.dims[0] && j < img.dims[1] && k < img.dims[2] {
                                    img.at(i, j, k) as i32
                                } else {
                                    0
                                };
                                block[(z * B + y) * B + x] = v;
                                match first {
                                    None => first = Some(v),
                                    Some(f) if f != v => same = false,
                                    _ => {}
                                }
                            }
                        }
                    }
                    if same {
                        uniform[b] = first.unwrap_or(0);
                    } else {
                        offsets[b] = nblocks;
                        nblocks += 1;
                        match &mut data {
                            BrickData::U8(d) => d.extend(block.iter().map(|&v| v as u8)),
                            BrickData::U16(d) => d.extend(block.iter().map(|&v| v as u16)),
                            BrickData::I32(d) => d.extend_from_slice(&block),
                        }
                    }
                }
            }
        }
        BrickedLabels { dims: img.dims, nb, spacing: img.spacing, origin: img.origin, offsets, uniform, data }
    }

    /// Bytes used by the voxel storage.
    pub fn memory_bytes(&self) -> usize {
        let d = match &self.data {
            BrickData::U8(v) => v.len(),
            BrickData::U16(v) => 2 * v.len(),
            BrickData::I32(v) => 4 * v.len(),
        };
        d + 8 * self.offsets.len()
    }

    /// Label of voxel `(i, j, k)` (inside the image).
    #[inline]
    fn at(&self, i: usize, j: usize, k: usize) -> Label {
        let b = ((k / B) * self.nb[1] + j / B) * self.nb[0] + i / B;
        let o = self.offsets[b];
        if o == u32::MAX {
            return self.uniform[b];
        }
        let idx = o as usize * B * B * B + ((k % B) * B + j % B) * B + i % B;
        match &self.data {
            BrickData::U8(v) => v[idx] as Label,
            BrickData::U16(v) => v[idx] as Label,
            BrickData::I32(v) => v[idx],
        }
    }

    /// Label of voxel `(i, j, k)`, 0 outside the image.
    #[inline]
    fn get(&self, i: i64, j: i64, k: i64) -> Label {
        if i < 0 || j < 0 || k < 0 || i >= self.dims[0] as i64 || j >= self.dims[1] as i64 || k >= self.dims[2] as i64 {
            0
        } else {
            self.at(i as usize, j as usize, k as usize)
        }
    }

    #[inline]
    fn nearest(&self, p: DVec3) -> Label {
        let q = (p - self.origin) / self.spacing + DVec3::splat(0.5);
        if q.x < 0.0 || q.y < 0.0 || q.z < 0.0 {
            return 0;
        }
        self.get(q.x as i64, q.y as i64, q.z as i64)
    }

    /// The label with the largest total trilinear weight among the 8 voxels around `p`
    /// (ties: the smaller label).
    #[inline]
    fn smooth(&self, p: DVec3) -> Label {
        let q = (p - self.origin) / self.spacing;
        let f = q.floor();
        let t = q - f;
        let (i0, j0, k0) = (f.x as i64, f.y as i64, f.z as i64);
        let mut lab = [0 as Label; 8];
        let mut w = [0.0f64; 8];
        for c in 0..8 {
            let (di, dj, dk) = ((c & 1) as i64, ((c >> 1) & 1) as i64, ((c >> 2) & 1) as i64);
            w[c] = (if di == 1 { t.x } else { 1.0 - t.x }) * (if dj == 1 { t.y } else { 1.0 - t.y }) * (if dk == 1 { t.z } else { 1.0 - t.z });
            lab[c] = self.get(i0 + di, j0 + dj, k0 + dk);
        }
        if lab.iter().all(|&l| l == lab[0]) {
            return lab[0];
        }
        let mut best = (f64::NEG_INFINITY, 0 as Label);
        for k in 0..8 {
            if lab[..k].contains(&lab[k]) {
                continue;
            }
            let total: f64 = (0..8).filter(|&m| lab[m] == lab[k]).map(|m| w[m]).sum();
            if total > best.0 || (total == best.0 && lab[k] < best.1) {
                best = (total, lab[k]);
            }
        }
        best.1
    }
}

/// The image's extent (voxel boxes included), grown by one voxel so that the bounding box's
/// boundary is outside the domain.
fn image_bounds(img: &Image3) -> Result<Bounds, DomainError> {
    if img.dims.contains(&0) {
        return Err(DomainError::new("the image is empty (a dimension is 0)"));
    }
    if !(img.spacing.is_finite() && img.spacing.min_element() > 0.0) {
        return Err(DomainError::new(format!(
            "the image's voxel spacing must be positive, got ({}, {}, {})",
            img.spacing.x, img.spacing.y, img.spacing.z
        )));
    }
    if !img.origin.is_finite() {
        return Err(DomainError::new("the image's origin is not finite"));
    }
    let d = DVec3::new(img.dims[0] as f64, img.dims[1] as f64, img.dims[2] as f64);
    let lo = img.origin - img.spacing * 1.5;
    let hi = img.origin + img.spacing * (d + DVec3::splat(0.5));
    Ok(Bounds::Box(Aabb::new(lo, hi)))
}

/// Continuous voxel coordinates of `p` (voxel centers at integers).
#[inline]
fn voxel_coords(img: &Image3, p: DVec3) -> DVec3 {
    (p - img.origin) / img.spacing
}

/// The 8 voxels around `p` and their trilinear weights; beyond the last voxel centers (the
/// half voxel along the image's border) the border voxels are repeated, so the border does
/// not fade towards 0.
#[inline]
fn corners(img: &Image3, p: DVec3) -> [(f64, f64); 8] {
    let q = voxel_coords(img, p);
    let f = q.floor();
    let t = q - f;
    let (i0, j0, k0) = (f.x as i64, f.y as i64, f.z as i64);
    let mut out = [(0.0, 0.0); 8];
    for c in 0..8 {
        let (di, dj, dk) = ((c & 1) as i64, ((c >> 1) & 1) as i64, ((c >> 2) & 1) as i64);
        let w = (if di == 1 { t.x } else { 1.0 - t.x })
            * (if dj == 1 { t.y } else { 1.0 - t.y })
            * (if dk == 1 { t.z } else { 1.0 - t.z });
        let (i, j, k) = (i0 + di, j0 + dj, k0 + dk);
        let clamp = |x: i64, n: usize| x.clamp(0, n as i64 - 1) as usize;
        let v = img.at(clamp(i, img.dims[0]), clamp(j, img.dims[1]), clamp(k, img.dims[2]));
        out[c] = (w, v);
    }
    out
}

/// Each nonzero label's volume: its voxels' boxes, where a voxel on the image's border reaches
/// one voxel further out (labels are not faded at the border: they extend to the domain's
/// box, [`image_bounds`]).
fn label_volumes(img: &Image3) -> Vec<(Label, f64)> {
    let w = |i: usize, n: usize| -> f64 { 1.0 + (i == 0) as u8 as f64 + (i + 1 == n) as u8 as f64 };
    let mut by: std::collections::BTreeMap<Label, f64> = Default::default();
    let [nx, ny, nz] = img.dims;
    for k in 0..nz {
        let wk = w(k, nz);
        for j in 0..ny {
            let wjk = w(j, ny) * wk;
            let row = (k * ny + j) * nx;
            for i in 0..nx {
                let l = img.voxels.get(row + i) as Label;
                if l != 0 {
                    *by.entry(l).or_insert(0.0) += w(i, nx) * wjk;
                }
            }
        }
    }
    let cell = img.spacing.x * img.spacing.y * img.spacing.z;
    by.into_iter().map(|(l, v)| (l, v * cell)).collect()
}

/// A multi-domain from a labeled image. The image is compacted into bricks and released when
/// `img` is its only owner.
///
/// # Errors
/// A [`DomainError`] for an empty image, a non-positive spacing, or an image without any
/// nonzero label.
pub fn labeled_image_domain(
    img: Arc<Image3>,
    interpolation: LabelInterpolation,
    relative_error: f64,
    name: impl Into<String>,
) -> Result<Box<dyn Domain>, DomainError> {
    let bounds = image_bounds(&img)?;
    if (0..img.voxels.len()).all(|i| img.voxels.get(i) as Label == 0) {
        return Err(DomainError::new(
            "the image has no voxel with a nonzero label: nothing to mesh (0 is outside); for a grey-level \
             image give an iso-value",
        ));
    }
    let volumes = label_volumes(&img);
    let labels = Arc::new(BrickedLabels::new(&img));
    drop(img);
    let d: Box<dyn Domain> = match interpolation {
        LabelInterpolation::Nearest => {
            Box::new(LabeledDomain::new(move |p| Ok(labels.nearest(p)), bounds, relative_error, name)?.with_known_volumes(volumes))
        }
        LabelInterpolation::Smooth => {
            Box::new(LabeledDomain::new(move |p| Ok(labels.smooth(p)), bounds, relative_error, name)?.with_known_volumes(volumes))
        }
    };
    Ok(d)
}

/// The domain where the trilinearly interpolated image value is above (or below) `iso`
/// (subdomain 1).
///
/// # Errors
/// As [`labeled_image_domain`]; also when no voxel is on the inside of `iso`, or `iso` is not
/// finite.
pub fn grey_image_domain(
    img: Arc<Image3>,
    iso: f64,
    inside: Inside,
    relative_error: f64,
    name: impl Into<String>,
) -> Result<Box<dyn Domain>, DomainError> {
    let bounds = image_bounds(&img)?;
    if !iso.is_finite() {
        return Err(DomainError::new(format!("the iso-value must be finite, got {iso}")));
    }
    let is_in = move |v: f64| match inside {
        Inside::Above => v > iso,
        Inside::Below => v < iso,
    };
    let side = match inside {
        Inside::Above => "above",
        Inside::Below => "below",
    };
    let iso_shown = if iso != 0.0 && !(1e-4..1e9).contains(&iso.abs()) { format!("{iso:e}") } else { format!("{iso}") };
    if !(0..img.voxels.len()).any(|i| is_in(img.voxels.get(i))) {
        return Err(DomainError::new(format!("no voxel is {side} the iso-value {iso_shown}: nothing to mesh")));
    }
    // Every voxel inside: no iso-surface in the image, only its box (a mesh of the box
    // would look like a result). The values' range says which iso-values cut the image.
    if (0..img.voxels.len()).all(|i| is_in(img.voxels.get(i))) {
        let (lo, hi) = (0..img.voxels.len())
            .map(|i| img.voxels.get(i))
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| (a.min(v), b.max(v)));
        return Err(DomainError::new(format!(
            "every voxel is {side} the iso-value {iso_shown}: the image holds no iso-surface, only its box; give an \
             iso-value between the voxels' values ({lo} to {hi})"
        )));
    }
    let d = LabeledDomain::new(
        move |p| {
            // Outside the image the value is taken as "not inside".
            let q = voxel_coords(&img, p);
            let n = DVec3::new(img.dims[0] as f64, img.dims[1] as f64, img.dims[2] as f64);
            if q.cmplt(DVec3::splat(-0.5)).any() || q.cmpgt(n - DVec3::splat(0.5)).any() {
                return Ok(0);
            }
            let v: f64 = corners(&img, p).iter().map(|&(w, v)| w * v).sum();
            Ok(is_in(v) as Label)
        },
        bounds,
        relative_error,
        name,
    )?;
    Ok(Box::new(d))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::image::Voxels;

    /// A 20^3 image: label 1 in a ball of radius 6 voxels, label 2 in a smaller ball inside.
    fn balls() -> Image3 {
        let n = 20;
        let mut v = vec![0u8; n * n * n];
        for k in 0..n {
            for j in 0..n {
                for i in 0..n {
                    let p = DVec3::new(i as f64, j as f64, k as f64) - DVec3::splat(9.5);
                    let r = p.length();
                    v[(k * n + j) * n + i] = if r < 3.0 { 2 } else if r < 6.0 { 1 } else { 0 };
                }
            }
        }
        Image3 { dims: [n, n, n], spacing: DVec3::new(0.5, 0.5, 1.0), origin: DVec3::new(1.0, 2.0, 3.0), voxels: Voxels::U8(v) }
    }

    #[test]
    fn labels_respect_spacing_and_origin() {
        let img = Arc::new(balls());
        let d = labeled_image_domain(img.clone(), LabelInterpolation::Nearest, 1e-3, "balls").unwrap();
        let center = img.origin + img.spacing * 9.5;
        assert_eq!(d.label(center).unwrap(), 2);
        assert_eq!(d.label(center + DVec3::new(4.5 * 0.5, 0.0, 0.0)).unwrap(), 1);
        assert_eq!(d.label(center + DVec3::new(0.0, 0.0, 8.0)).unwrap(), 0);
        assert_eq!(d.label(DVec3::splat(-100.0)).unwrap(), 0);
        let s = labeled_image_domain(img.clone(), LabelInterpolation::Smooth, 1e-3, "balls").unwrap();
        assert_eq!(s.label(center).unwrap(), 2);
        assert_eq!(s.label(center + DVec3::new(0.0, 4.5 * 0.5, 0.0)).unwrap(), 1);
        // The bounding box's boundary is outside.
        let b = d.bbox();
        assert_eq!(d.label(b.min).unwrap(), 0);
        assert_eq!(d.label(b.max).unwrap(), 0);
    }

    #[test]
    fn bricks_match_the_flat_image() {
        let img = balls();
        let b = BrickedLabels::new(&img);
        assert!(b.memory_bytes() < img.voxels.len());
        for k in 0..img.dims[2] {
            for j in 0..img.dims[1] {
                for i in 0..img.dims[0] {
                    assert_eq!(b.at(i, j, k), img.at(i, j, k) as Label);
                }
            }
        }
        // Nearest and smooth interpolation against direct evaluation on the flat image.
        let mut r = crate::rng::Rng::new(2);
        for _ in 0..2000 {
            let p = img.origin + DVec3::new(r.range_f64(-1.0, 11.0), r.range_f64(-1.0, 11.0), r.range_f64(-2.0, 22.0));
            let q = voxel_coords(&img, p) + DVec3::splat(0.5);
            let direct = if q.cmplt(DVec3::ZERO).any() || q.x >= 20.0 || q.y >= 20.0 || q.z >= 20.0 {
                0
            } else {
                img.at(q.x as usize, q.y as usize, q.z as usize) as Label
            };
            assert_eq!(b.nearest(p), direct);
            // Reference: trilinear weights of the 8 voxels, label 0 outside the image.
            let c = corners(&img, p);
            let q0 = voxel_coords(&img, p).floor();
            let c: Vec<(f64, f64)> = (0..8)
                .map(|k| {
                    let o = q0 + DVec3::new((k & 1) as f64, ((k >> 1) & 1) as f64, ((k >> 2) & 1) as f64);
                    let out = o.cmplt(DVec3::ZERO).any() || o.cmpge(DVec3::splat(20.0)).any();
                    (c[k].0, if out { 0.0 } else { c[k].1 })
                })
                .collect();
            let mut best = (f64::NEG_INFINITY, 0);
            for l in [0, 1, 2] {
                let w: f64 = c.iter().filter(|x| x.1 as Label == l).map(|x| x.0).sum();
                if w > best.0 {
                    best = (w, l);
                }
            }
            let s = b.smooth(p);
            let ws: f64 = c.iter().filter(|x| x.1 as Label == s).map(|x| x.0).sum();
            assert!((ws - best.0).abs() < 1e-12, "{p:?}: {s} vs {best:?}");
        }
    }

    #[test]
    fn grey_level_iso_surface() {
        let n = 16;
        let mut v = vec![0.0f32; n * n * n];
        for k in 0..n {
            for j in 0..n {
                for i in 0..n {
                    let p = DVec3::new(i as f64, j as f64, k as f64) - DVec3::splat(7.5);
                    v[(k * n + j) * n + i] = (10.0 - p.length()) as f32;
                }
            }
        }
        let img = Arc::new(Image3 { dims: [n, n, n], spacing: DVec3::ONE, origin: DVec3::ZERO, voxels: Voxels::F32(v) });
        let d = grey_image_domain(img.clone(), 5.0, Inside::Above, 1e-3, "grey").unwrap();
        assert_eq!(d.label(DVec3::splat(7.5)).unwrap(), 1);
        assert_eq!(d.label(DVec3::new(7.5, 7.5, 0.5)).unwrap(), 0);
        // Trilinear: the crossing along x from the center is near radius 5.
        let q = SegmentQuery { a: DVec3::splat(7.5), b: DVec3::new(15.0, 7.5, 7.5), la: 1, lb: 0 };
        let s = d.intersect_segment(&q).unwrap().unwrap();
        assert!((s.point.x - 12.5).abs() < 0.1, "{:?}", s.point);
        let below = grey_image_domain(img.clone(), 5.0, Inside::Below, 1e-3, "grey").unwrap();
        assert_eq!(below.label(DVec3::new(7.5, 7.5, 0.5)).unwrap(), 1);
        assert!(grey_image_domain(img, 100.0, Inside::Above, 1e-3, "grey").is_err());
    }

    #[test]
    fn empty_images_are_errors() {
        let img = Image3 { dims: [2, 2, 2], spacing: DVec3::ONE, origin: DVec3::ZERO, voxels: Voxels::U8(vec![0; 8]) };
        assert!(labeled_image_domain(Arc::new(img), LabelInterpolation::Nearest, 1e-3, "zero").is_err());
        let img = Image3 { dims: [2, 0, 2], spacing: DVec3::ONE, origin: DVec3::ZERO, voxels: Voxels::U8(vec![]) };
        assert!(labeled_image_domain(Arc::new(img), LabelInterpolation::Nearest, 1e-3, "empty").is_err());
    }
}
