//! Bulk construction: Biased Randomized Insertion Order with Hilbert-sorted rounds.
//!
//! BRIO (Amenta, Choi, Rote, "Incremental constructions con BRIO", SoCG 2003): shuffle the
//! points, split them into rounds of geometrically growing size (the last round holds three
//! quarters of the points, the one before three sixteenths, ...), and sort each round along a space-filling
//! curve. Randomness between rounds keeps the expected work of randomized incremental
//! construction; the curve order inside a round makes consecutive points close, so the
//! location walk is short and memory access is local.

use super::*;
use crate::rng::Rng;

/// Position of `(x, y, z)` (each `bits` bits) along the 3D Hilbert curve (Skilling,
/// "Programming the Hilbert curve", 2004).
#[inline]
fn hilbert_index(mut x: [u32; 3], bits: u32) -> u64 {
    let m = 1u32 << (bits - 1);
    // Inverse undo excess work.
    let mut q = m;
    while q > 1 {
        let p = q - 1;
        // Without branches (their outcome is a coin toss on random points): when bit q
        // of x[i] is set, invert the low bits of x[0]; else exchange them with x[i]'s.
        for i in 0..3 {
            let set = 0u32.wrapping_sub(((x[i] & q) != 0) as u32);
            let t = (x[0] ^ x[i]) & p & !set;
            x[0] ^= (p & set) | t;
            x[i] ^= t;
        }
        q >>= 1;
    }
    // Gray encode.
    x[1] ^= x[0];
    x[2] ^= x[1];
    let mut t = 0;
    q = m;
    while q > 1 {
        t ^= (q - 1) & 0u32.wrapping_sub(((x[2] & q) != 0) as u32);
        q >>= 1;
    }
    for xi in &mut x {
        *xi ^= t;
    }
    // Interleave the transposed form, most significant bits first.
    let mut h = 0u64;
    for b in (0..bits).rev() {
        for xi in &x {
            h = (h << 1) | ((xi >> b) & 1) as u64;
        }
    }
    h
}

/// Sorts `idx` (indices into `points`) along a Hilbert curve over the points' bounding box.
///
/// The curve's resolution follows the number of points (about 4 grid cells per point along
/// the curve, at most 2^21 per axis), so that the key fits beside the index in one `u64` and
/// the sort is a plain integer sort.
pub fn hilbert_sort(points: &[DVec3], idx: &mut [u32]) {
    if idx.len() < 2 {
        return;
    }
    let mut lo = DVec3::splat(f64::INFINITY);
    let mut hi = DVec3::splat(f64::NEG_INFINITY);
    for &i in idx.iter() {
        lo = lo.min(points[i as usize]);
        hi = hi.max(points[i as usize]);
    }
    // 3 * bits >= log2(n) + 2, and 3 * bits + 32 <= 64 (bits <= 10): more resolution than
    // that cannot separate points a walk step apart anyway.
    let need = (usize::BITS - idx.len().leading_zeros()) + 2;
    let bits = need.div_ceil(3).clamp(1, 10);
    let ext = (hi - lo).max_element();
    let scale = if ext > 0.0 {
        ((1u32 << bits) - 1) as f64 / ext
    } else {
        0.0
    };
    let mut keyed: Vec<u64> = idx
        .iter()
        .map(|&i| {
            let p = (points[i as usize] - lo) * scale;
            let c = [p.x as u32, p.y as u32, p.z as u32];
            (hilbert_index(c, bits) << 32) | i as u64
        })
        .collect();
    keyed.sort_unstable();
    for (dst, k) in idx.iter_mut().zip(keyed) {
        *dst = k as u32;
    }
}

/// The BRIO insertion order of `points`: a permutation of `0..points.len()`. Hilbert keys are
/// computed once, in input order, over the whole bounding box; each round sorts its points by
/// key.
pub fn brio_order(points: &[DVec3], seed: u64) -> Vec<u32> {
    let n = points.len();
    let mut idx: Vec<u32> = (0..n as u32).collect();
    let mut rng = Rng::new(seed);
    rng.shuffle(&mut idx);
    if n < 2 {
        return idx;
    }
    let mut lo = DVec3::splat(f64::INFINITY);
    let mut hi = DVec3::splat(f64::NEG_INFINITY);
    for p in points {
        lo = lo.min(*p);
        hi = hi.max(*p);
    }
    let need = (usize::BITS - n.leading_zeros()) + 2;
    let bits = need.div_ceil(3).clamp(1, 10);
    let ext = (hi - lo).max_element();
    let scale = if ext > 0.0 { ((1u32 << bits) - 1) as f64 / ext } else { 0.0 };
    let keys: Vec<u32> = points
        .iter()
        .map(|&p| {
            let q = (p - lo) * scale;
            hilbert_index([q.x as u32, q.y as u32, q.z as u32], bits) as u32
        })
        .collect();
    // Round boundaries from the end: [n/4, n), [n/16, n/4), ... down to a first small round
    // (ratio 4: measured 4% faster than 2 on 1M random points, 8 about the same, 32 slower).
    const FIRST_ROUND: usize = 64;
    let mut ends = vec![n];
    let mut m = n;
    while m > FIRST_ROUND {
        m /= 4;
        ends.push(m);
    }
    ends.push(0);
    ends.reverse();
    let mut keyed: Vec<u64> = Vec::with_capacity(n - n / 2);
    for w in ends.windows(2) {
        let round = &mut idx[w[0]..w[1]];
        keyed.clear();
        keyed.extend(round.iter().map(|&i| ((keys[i as usize] as u64) << 32) | i as u64));
        keyed.sort_unstable();
        for (dst, k) in round.iter_mut().zip(&keyed) {
            *dst = *k as u32;
        }
    }
    idx
}

/// `n` points uniform in the unit cube from `seed`, and weights (all zero unless `weighted`:
/// then uniform up to `(0.1 / n^(1/3))^2`, so that some points are hidden). The benchmark
/// inputs of the CLI and of the wasm build, identical on both.
pub fn random_points(n: usize, seed: u64, weighted: bool) -> (Vec<DVec3>, Vec<f64>) {
    let mut r = Rng::new(seed);
    let pts: Vec<DVec3> = (0..n).map(|_| DVec3::new(r.next_f64(), r.next_f64(), r.next_f64())).collect();
    let wmax = (0.1 / (n as f64).cbrt()).powi(2);
    let wts = if weighted {
        (0..n).map(|_| r.next_f64() * wmax).collect()
    } else {
        vec![0.0; n]
    };
    (pts, wts)
}

/// A random insertion order of `n` points from `seed` (the CLI's `--incremental` order).
pub fn random_order(n: usize, seed: u64) -> Vec<u32> {
    let mut order: Vec<u32> = (0..n as u32).collect();
    Rng::new(seed ^ 0x5EED_0F_0DE5).shuffle(&mut order);
    order
}

/// Checks points and weights before anything is stored; indices are reported from `first`.
fn validate(points: &[DVec3], weights: Option<&[f64]>, first: usize) -> Result<(), TriangulationError> {
    if let Some(w) = weights {
        if w.len() != points.len() {
            return Err(TriangulationError::InvalidWeight {
                index: first + w.len().min(points.len()),
                weight: f64::NAN,
            });
        }
    }
    for (i, &p) in points.iter().enumerate() {
        if !crate::geometry::is_valid_point(p) {
            return Err(TriangulationError::InvalidPoint {
                index: first + i,
                point: p.to_array(),
            });
        }
        let w = weights.map(|w| w[i]).unwrap_or(0.0);
        if !(w.is_finite() && (0.0..=1e60).contains(&w)) {
            return Err(TriangulationError::InvalidWeight { index: first + i, weight: w });
        }
    }
    Ok(())
}

impl Triangulation {
    /// The Delaunay triangulation of `points` (vertex `i` is `points[i]`), built in BRIO
    /// order.
    ///
    /// # Errors
    /// [`TriangulationError::InvalidPoint`] for the first invalid point.
    pub fn from_points(points: &[DVec3]) -> Result<Self, TriangulationError> {
        Self::bulk(points, None, 0)
    }

    /// The regular triangulation of weighted `points`.
    ///
    /// # Errors
    /// [`TriangulationError::InvalidPoint`], [`TriangulationError::InvalidWeight`] (also for
    /// a length mismatch, at the first missing index).
    pub fn from_weighted_points(points: &[DVec3], weights: &[f64]) -> Result<Self, TriangulationError> {
        Self::bulk(points, Some(weights), 0)
    }

    /// Bulk construction with an explicit seed for the BRIO shuffle. The triangulation does
    /// not depend on the seed (the perturbed Delaunay triangulation is unique); only the
    /// running time does.
    ///
    /// # Errors
    /// As [`Triangulation::from_weighted_points`].
    pub fn bulk(points: &[DVec3], weights: Option<&[f64]>, seed: u64) -> Result<Self, TriangulationError> {
        validate(points, weights, 0)?;
        Self::build_validated(points, weights, &brio_order(points, seed), false)
    }

    /// Builds the triangulation by inserting the points one at a time in `order` (a
    /// permutation of `0..points.len()`), each located from the cell created by the previous
    /// insertion. Vertex `i` is still `points[i]`.
    ///
    /// # Errors
    /// As [`Triangulation::from_points`]; an `order` that is not a permutation is reported as
    /// an invalid point at the first bad index.
    pub fn build_in_order(points: &[DVec3], weights: Option<&[f64]>, order: &[u32]) -> Result<Self, TriangulationError> {
        validate(points, weights, 0)?;
        let mut seen = vec![false; points.len()];
        for &i in order {
            if (i as usize) >= points.len() || std::mem::replace(&mut seen[i as usize], true) {
                return Err(TriangulationError::InvalidPoint { index: i as usize, point: [f64::NAN; 3] });
            }
        }
        if order.len() != points.len() {
            return Err(TriangulationError::InvalidPoint { index: order.len(), point: [f64::NAN; 3] });
        }
        let mut t = Self::build_validated(points, weights, order, true)?;
        t.grid = None;
        Ok(t)
    }

    /// Inserts the points in `order`. Internally the points are stored in insertion order, so
    /// that consecutive insertions touch nearby memory, with their input ids as perturbation
    /// ranks; at the end every id is relabelled to the input index.
    ///
    /// `grid`: locate through a grid of recent vertices (for orders without spatial
    /// coherence) instead of from the previous insertion.
    fn build_validated(points: &[DVec3], weights: Option<&[f64]>, order: &[u32], grid: bool) -> Result<Self, TriangulationError> {
        let n = points.len();
        let mut t = Triangulation::with_capacity(n);
        t.ranks = order.to_vec();
        // Incident cells are restored on demand (ensure_incident_cells), not kept up to date.
        t.vcell_fresh = false;
        let (mut lo, mut hi) = (DVec3::splat(f64::INFINITY), DVec3::splat(f64::NEG_INFINITY));
        for &i in order {
            let w = weights.map(|w| w[i as usize]).unwrap_or(0.0);
            let p = points[i as usize];
            lo = lo.min(p);
            hi = hi.max(p);
            t.push_point(p, w)?;
        }
        if grid && n > 0 {
            t.enable_locate_grid(lo, hi);
        }
        for k in 0..n as u32 {
            let hint = if grid { NO_CELL } else { t.last_cell };
            t.insert_stored(k, hint)?;
        }
        t.relabel(order);
        Ok(t)
    }

    /// Renames every vertex `k` to `new_id[k]` (a permutation of all point ids) and drops
    /// the rank table.
    fn relabel(&mut self, new_id: &[u32]) {
        let map = |v: u32| if v == INFINITE { INFINITE } else { new_id[v as usize] };
        for cell in self.cells.iter_mut() {
            let c = &mut cell.v;
            if c[0] == DEAD {
                continue;
            }
            *c = [map(c[0]), map(c[1]), map(c[2]), map(c[3])];
        }
        let n = new_id.len();
        let mut pts = vec![DVec3::ZERO; n];
        let mut wts = vec![0.0; n];
        let mut vcell = vec![V_PENDING; n];
        for k in 0..n {
            let j = new_id[k] as usize;
            pts[j] = self.pts[k];
            wts[j] = self.wts[k];
            vcell[j] = self.vcell[k];
        }
        self.pts = pts;
        self.wts = wts;
        self.vcell = vcell;
        for h in self.hidden.iter_mut() {
            *h = new_id[*h as usize];
        }
        for (d, v) in self.duplicates.iter_mut() {
            *d = new_id[*d as usize];
            *v = new_id[*v as usize];
        }
        for p in self.pending.iter_mut() {
            *p = new_id[*p as usize];
        }
        self.ranks = Vec::new();
        self.vmark.clear();
    }

    /// Appends many points (unweighted or weighted) and inserts them in BRIO order. Returns
    /// the id of the first point; the others follow consecutively.
    ///
    /// # Errors
    /// As [`Triangulation::from_points`]; nothing is inserted when a point is invalid.
    pub fn insert_many(&mut self, points: &[DVec3], weights: Option<&[f64]>, seed: u64) -> Result<VertexId, TriangulationError> {
        validate(points, weights, self.pts.len())?;
        let first = self.pts.len() as u32;
        self.reserve(points.len());
        for (i, &p) in points.iter().enumerate() {
            let w = weights.map(|w| w[i]).unwrap_or(0.0);
            self.push_point(p, w)?;
        }
        let mut hint = NO_CELL;
        for i in brio_order(points, seed) {
            self.insert_stored(first + i, hint)?;
            hint = self.last_cell;
        }
        Ok(VertexId(first))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hilbert_index_is_a_bijection_with_unit_steps() {
        // On a 8x8x8 grid, consecutive curve positions are grid neighbours.
        let bits = 3;
        let mut by_index = vec![[0u32; 3]; 512];
        let mut seen = vec![false; 512];
        for x in 0..8 {
            for y in 0..8 {
                for z in 0..8 {
                    let h = hilbert_index([x, y, z], bits) as usize;
                    assert!(!seen[h]);
                    seen[h] = true;
                    by_index[h] = [x, y, z];
                }
            }
        }
        for w in by_index.windows(2) {
            let d: u32 = (0..3).map(|i| w[0][i].abs_diff(w[1][i])).sum();
            assert_eq!(d, 1, "{:?} -> {:?}", w[0], w[1]);
        }
    }

    #[test]
    fn brio_is_a_permutation() {
        let mut r = Rng::new(5);
        let pts: Vec<DVec3> = (0..1000).map(|_| DVec3::new(r.next_f64(), r.next_f64(), r.next_f64())).collect();
        let mut o = brio_order(&pts, 1);
        o.sort_unstable();
        assert_eq!(o, (0..1000).collect::<Vec<u32>>());
    }
}
