//! The bounding volume hierarchy over a surface's triangle boxes, built here (binned
//! surface-area heuristic) and traversed by `obvhs` (see [`super::polyhedral`]).

use glam::Vec3A;
use obvhs::aabb::Aabb as FAabb;
use obvhs::bvh2::Bvh2;

/// Most primitives in one leaf of the tree.
const BVH_MAX_LEAF: usize = 4;
/// Bins per axis of the surface-area-heuristic split search.
const BVH_BINS: usize = 16;

/// A bounding volume hierarchy over `boxes`, built top-down with the binned surface area
/// heuristic (split planes at bin boundaries of the centroids along their longest extent; leaves of
/// up to [`BVH_MAX_LEAF`] boxes). Its scratch is one centroid and one index per box: the
/// tree is built once per domain, for inputs of up to millions of triangles, and this is
/// the run's peak memory on small parts.
pub(crate) fn build_sah_bvh(boxes: &[FAabb]) -> Bvh2 {
    use obvhs::bvh2::node::Bvh2Node;
    let n = boxes.len();
    let mut bvh = Bvh2::default();
    if n == 0 {
        return bvh;
    }
    let cent: Vec<Vec3A> = boxes.iter().map(|b| (b.min + b.max) * 0.5).collect();
    let mut idx: Vec<u32> = (0..n as u32).collect();
    let half_area = |b: &FAabb| {
        let d = (b.max - b.min).max(Vec3A::ZERO);
        d.x * d.y + d.y * d.z + d.z * d.x
    };
    let union = |a: &FAabb, b: &FAabb| FAabb::new(a.min.min(b.min), a.max.max(b.max));
    let empty = FAabb::new(Vec3A::splat(f32::INFINITY), Vec3A::splat(f32::NEG_INFINITY));
    let bounds_of = |ids: &[u32]| ids.iter().fold(empty, |acc, &i| union(&acc, &boxes[i as usize]));
    let mut nodes: Vec<Bvh2Node> = Vec::with_capacity(2 * n.div_ceil(BVH_MAX_LEAF));
    nodes.push(Bvh2Node::new(bounds_of(&idx), 0, 0));
    // (node, first, end, depth)
    let mut stack: Vec<(usize, usize, usize, usize)> = vec![(0, 0, n, 1)];
    let mut max_depth = 1;
    while let Some((ni, s, e, depth)) = stack.pop() {
        max_depth = max_depth.max(depth);
        let count = e - s;
        let nb = nodes[ni].aabb;
        let make_leaf = |nodes: &mut Vec<Bvh2Node>| nodes[ni] = Bvh2Node::new(nb, count as u32, s as u32);
        if count == 1 {
            make_leaf(&mut nodes);
            continue;
        }
        let ids = &mut idx[s..e];
        let (clo, chi) = ids.iter().fold((Vec3A::splat(f32::INFINITY), Vec3A::splat(f32::NEG_INFINITY)), |(lo, hi), &i| {
            (lo.min(cent[i as usize]), hi.max(cent[i as usize]))
        });
        let ext = chi - clo;
        // Best split over the three axes: (cost, axis, bins to the left).
        let mut best: Option<(f32, usize, usize)> = None;
        // On the axis where the centroids spread most (the others rarely win and would
        // triple the build's cost).
        let axis = if ext.x >= ext.y && ext.x >= ext.z { 0 } else if ext.y >= ext.z { 1 } else { 2 };
        if ext[axis] > 0.0 {
            let mut bin_box = [empty; BVH_BINS];
            let mut bin_n = [0usize; BVH_BINS];
            let scale = BVH_BINS as f32 / ext[axis];
            for &i in ids.iter() {
                let b = (((cent[i as usize][axis] - clo[axis]) * scale) as usize).min(BVH_BINS - 1);
                bin_n[b] += 1;
                bin_box[b] = union(&bin_box[b], &boxes[i as usize]);
            }
            // Sweep from the right, then from the left.
            let mut right_area = [0.0f32; BVH_BINS];
            let mut acc = empty;
            let mut acc_n = 0;
            for b in (1..BVH_BINS).rev() {
                acc = union(&acc, &bin_box[b]);
                acc_n += bin_n[b];
                right_area[b] = if acc_n > 0 { half_area(&acc) * acc_n as f32 } else { 0.0 };
            }
            let mut acc = empty;
            let mut acc_n = 0;
            for b in 0..BVH_BINS - 1 {
                acc = union(&acc, &bin_box[b]);
                acc_n += bin_n[b];
                if acc_n == 0 || acc_n == count {
                    continue;
                }
                let cost = half_area(&acc) * acc_n as f32 + right_area[b + 1];
                if best.is_none_or(|(c, _, _)| cost < c) {
                    best = Some((cost, axis, b + 1));
                }
            }
        }
        let area = half_area(&nb).max(f32::MIN_POSITIVE);
        // Leaf cost: one test per box; split cost: one node test plus the children's tests
        // weighted by the probability of reaching them.
        let split_cost = best.map(|(c, _, _)| 1.0 + c / area);
        if count <= BVH_MAX_LEAF && split_cost.is_none_or(|c| c >= count as f32) {
            make_leaf(&mut nodes);
            continue;
        }
        let mid = match best {
            Some((_, axis, left_bins)) => {
                let scale = BVH_BINS as f32 / ext[axis];
                let bin = |i: u32| (((cent[i as usize][axis] - clo[axis]) * scale) as usize).min(BVH_BINS - 1);
                // In-place partition: boxes of the left bins first.
                let mut l = 0;
                for k in 0..count {
                    if bin(ids[k]) < left_bins {
                        ids.swap(l, k);
                        l += 1;
                    }
                }
                l
            }
            // Every centroid at one point: halves by index.
            None => count / 2,
        };
        let (lb, rb) = (bounds_of(&ids[..mid]), bounds_of(&ids[mid..]));
        let first = nodes.len();
        nodes.push(Bvh2Node::new(lb, 0, 0));
        nodes.push(Bvh2Node::new(rb, 0, 0));
        nodes[ni] = Bvh2Node::new(nb, 0, first as u32);
        stack.push((first + 1, s + mid, e, depth + 1));
        stack.push((first, s, s + mid, depth + 1));
    }
    nodes.shrink_to_fit();
    bvh.nodes = nodes;
    bvh.primitive_indices = idx;
    bvh.max_depth = max_depth.max(obvhs::bvh2::DEFAULT_MAX_STACK_DEPTH);
    bvh
}
