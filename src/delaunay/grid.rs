//! A jump-and-walk accelerator for point location without a good hint (Mücke, Saias, Zhu,
//! "Fast randomized point location without preprocessing", 1996, with a grid of recent
//! vertices instead of a random sample): a uniform grid over a box stores, per grid cell,
//! a cell created by the last insertion there; a walk then starts from that cell (if it is
//! still alive; recycled cells stay nearby in practice),
//! so its expected length is constant instead of growing with the cube root of the vertex
//! count. The grid doubles its resolution as vertices accumulate (amortized linear work).

use super::*;

#[derive(Clone, Debug)]
pub(super) struct LocateGrid {
    lo: DVec3,
    hi: DVec3,
    res: usize,
    scale: DVec3,
    slots: Vec<u32>,
    count: usize,
}

const EMPTY: u32 = u32::MAX;

impl LocateGrid {
    pub(super) fn new(lo: DVec3, hi: DVec3) -> Self {
        let mut g = LocateGrid {
            lo,
            hi,
            res: 0,
            scale: DVec3::ZERO,
            slots: Vec::new(),
            count: 0,
        };
        g.resize(1);
        g
    }

    /// Changes the resolution; each new slot starts with the vertex of the old slot that
    /// covers its center, so that slots stay filled.
    fn resize(&mut self, res: usize) {
        let old = std::mem::take(&mut self.slots);
        let old_res = self.res;
        self.res = res;
        let ext = (self.hi - self.lo).max(DVec3::splat(f64::MIN_POSITIVE));
        self.scale = DVec3::splat(res as f64) / ext;
        self.slots = vec![EMPTY; res * res * res];
        if old_res > 0 {
            for x in 0..res {
                for y in 0..res {
                    for z in 0..res {
                        let (ox, oy, oz) = (x * old_res / res, y * old_res / res, z * old_res / res);
                        self.slots[(x * res + y) * res + z] = old[(ox * old_res + oy) * old_res + oz];
                    }
                }
            }
        }
    }

    #[inline]
    fn slot(&self, p: DVec3) -> usize {
        let r = self.res as f64 - 1.0;
        let q = ((p - self.lo) * self.scale).clamp(DVec3::ZERO, DVec3::splat(r));
        let (x, y, z) = (q.x as usize, q.y as usize, q.z as usize);
        (x * self.res + y) * self.res + z
    }

    /// The cell last recorded near `p`, if any (it may have died since).
    #[inline]
    pub(super) fn near(&self, p: DVec3) -> Option<u32> {
        let v = self.slots[self.slot(p)];
        (v != EMPTY).then_some(v)
    }

    /// Bytes of the slots.
    pub(super) fn memory_bytes(&self) -> u64 {
        self.slots.capacity() as u64 * std::mem::size_of::<u32>() as u64
    }

    /// The bytes that the refinements happening within the next `records` records add, at
    /// their peak (the last one's old slots are still there while the new ones fill): 0 if
    /// there is none.
    pub(super) fn growth_bytes(&self, records: usize) -> u64 {
        let (mut res, mut slots, mut old) = (self.res, self.slots.len(), 0);
        while res < 256 && self.count + records > 2 * slots {
            old = slots;
            res *= 2;
            slots = res * res * res;
        }
        if old == 0 {
            return 0;
        }
        (slots + old) as u64 * std::mem::size_of::<u32>() as u64 - self.memory_bytes()
    }

    /// Records cell `c` (containing a vertex at `p`). The grid refines itself when it holds
    /// about two records per slot.
    #[inline]
    pub(super) fn record(&mut self, c: u32, p: DVec3) {
        let s = self.slot(p);
        self.slots[s] = c;
        self.count += 1;
        if self.count > 2 * self.slots.len() && self.res < 256 {
            self.resize(self.res * 2);
        }
    }
}
