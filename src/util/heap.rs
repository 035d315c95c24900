//! An indexed max-heap: priorities by id, with removal of any id in O(log n).
//!
//! The refinement queues remove elements as soon as the triangulation destroys them (CGAL's
//! double map does the same), so the heap only holds live elements and its size stays
//! bounded by the number of bad elements.

const NONE: u32 = u32::MAX;

/// Max-heap of `(priority, id)`; ties pop the larger id first, so the order is deterministic.
#[derive(Clone, Debug, Default)]
pub struct IndexedHeap {
    heap: Vec<(f32, u32)>,
    pos: Vec<u32>,
}

impl IndexedHeap {
    /// An empty heap.
    pub fn new() -> Self {
        Self::default()
    }

    /// Number of queued ids.
    #[inline]
    pub fn len(&self) -> usize {
        self.heap.len()
    }

    /// Is the heap empty?
    #[inline]
    pub fn is_empty(&self) -> bool {
        self.heap.is_empty()
    }

    /// Is `id` queued?
    #[inline]
    pub fn contains(&self, id: u32) -> bool {
        (id as usize) < self.pos.len() && self.pos[id as usize] != NONE
    }

    #[inline]
    fn above(a: (f32, u32), b: (f32, u32)) -> bool {
        a.0 > b.0 || (a.0 == b.0 && a.1 > b.1)
    }

    /// Queues `id` with `priority` (stored in single precision: priorities only order the
    /// work), or updates its priority.
    pub fn push(&mut self, id: u32, priority: f64) {
        let priority = priority as f32;
        if (id as usize) >= self.pos.len() {
            self.pos.resize(id as usize + 1, NONE);
        }
        let p = self.pos[id as usize];
        if p != NONE {
            self.heap[p as usize].0 = priority;
            self.sift_up(p as usize);
            let p = self.pos[id as usize];
            self.sift_down(p as usize);
            return;
        }
        self.heap.push((priority, id));
        let i = self.heap.len() - 1;
        self.pos[id as usize] = i as u32;
        self.sift_up(i);
    }

    /// The top `(priority, id)` without removing it.
    pub fn peek(&self) -> Option<(f64, u32)> {
        self.heap.first().map(|&(p, i)| (p as f64, i))
    }

    /// Removes and returns the top.
    pub fn pop(&mut self) -> Option<(f64, u32)> {
        let top = *self.heap.first()?;
        self.remove(top.1);
        Some((top.0 as f64, top.1))
    }

    /// Removes `id` if queued.
    pub fn remove(&mut self, id: u32) {
        if !self.contains(id) {
            return;
        }
        let i = self.pos[id as usize] as usize;
        self.pos[id as usize] = NONE;
        let last = self.heap.pop().unwrap();
        if i < self.heap.len() {
            self.heap[i] = last;
            self.pos[last.1 as usize] = i as u32;
            self.sift_up(i);
            let j = self.pos[last.1 as usize] as usize;
            self.sift_down(j);
        }
    }

    /// Bytes held (capacities of the heap and of the position per id).
    pub fn memory_bytes(&self) -> u64 {
        (self.heap.capacity() * std::mem::size_of::<(f32, u32)>() + self.pos.capacity() * std::mem::size_of::<u32>()) as u64
    }

    /// Reserves the positions of ids below `n` (exactly), so that queuing them does not grow
    /// the position array by doubling.
    pub fn reserve_ids(&mut self, n: usize) {
        if n > self.pos.capacity() {
            self.pos.reserve_exact(n - self.pos.len());
        }
    }

    /// Reserves the positions of ids below `n` and room for `n` entries in the heap
    /// (exactly): a queue of ids below `n` (each queued at most once) then never grows.
    pub fn reserve_all(&mut self, n: usize) {
        self.reserve_ids(n);
        if n > self.heap.capacity() {
            self.heap.reserve_exact(n - self.heap.len());
        }
    }

    /// The bytes [`IndexedHeap::reserve_all`]`(n)` would add.
    pub fn all_growth_bytes(&self, n: usize) -> u64 {
        self.id_growth_bytes(n) + (n.saturating_sub(self.heap.capacity()) * std::mem::size_of::<(f32, u32)>()) as u64
    }

    /// The bytes [`IndexedHeap::reserve_ids`]`(n)` would add.
    pub fn id_growth_bytes(&self, n: usize) -> u64 {
        (n.saturating_sub(self.pos.capacity()) * std::mem::size_of::<u32>()) as u64
    }

    /// Bytes of the heap alone (it grows by doubling as entries are pushed).
    pub fn heap_bytes(&self) -> u64 {
        (self.heap.capacity() * std::mem::size_of::<(f32, u32)>()) as u64
    }

    /// Removes everything.
    pub fn clear(&mut self) {
        for &(_, id) in &self.heap {
            self.pos[id as usize] = NONE;
        }
        self.heap.clear();
    }

    // A 4-ary heap (children of `i`: `4i + 1 ..= 4i + 4`), sifted with a hole: half the
    // depth of a binary heap and one write per level, for queues of 10^5 cells that do not
    // fit in cache. The pop order does not depend on the shape: `(priority, id)` pairs are
    // distinct and totally ordered, so the top is always the same element.

    fn sift_up(&mut self, mut i: usize) {
        let x = self.heap[i];
        while i > 0 {
            let p = (i - 1) / 4;
            let up = self.heap[p];
            if !Self::above(x, up) {
                break;
            }
            self.heap[i] = up;
            self.pos[up.1 as usize] = i as u32;
            i = p;
        }
        self.heap[i] = x;
        self.pos[x.1 as usize] = i as u32;
    }

    fn sift_down(&mut self, mut i: usize) {
        let n = self.heap.len();
        let x = self.heap[i];
        loop {
            let first = 4 * i + 1;
            if first >= n {
                break;
            }
            let mut m = first;
            let mut best = self.heap[first];
            for c in first + 1..(first + 4).min(n) {
                let h = self.heap[c];
                if Self::above(h, best) {
                    m = c;
                    best = h;
                }
            }
            if !Self::above(best, x) {
                break;
            }
            self.heap[i] = best;
            self.pos[best.1 as usize] = i as u32;
            i = m;
        }
        self.heap[i] = x;
        self.pos[x.1 as usize] = i as u32;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rng::Rng;

    #[test]
    fn pops_in_priority_order_with_removals() {
        let mut h = IndexedHeap::new();
        let mut r = Rng::new(3);
        let mut live = std::collections::BTreeMap::new();
        for step in 0..5000u32 {
            let id = r.below(500) as u32;
            match r.below(3) {
                0 | 1 => {
                    let p = (r.below(100)) as f64;
                    h.push(id, p);
                    live.insert(id, p);
                }
                _ => {
                    h.remove(id);
                    live.remove(&id);
                }
            }
            assert_eq!(h.len(), live.len(), "step {step}");
        }
        let mut prev = (f64::INFINITY, u32::MAX);
        while let Some((p, id)) = h.pop() {
            assert_eq!(live.remove(&id), Some(p));
            assert!(p < prev.0 || (p == prev.0 && id < prev.1));
            prev = (p, id);
        }
        assert!(live.is_empty());
    }
}
