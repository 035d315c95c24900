//! Exact floating-point expansion arithmetic (Shewchuk, "Adaptive Precision Floating-Point
//! Arithmetic and Fast Robust Geometric Predicates", 1997).
//!
//! An expansion is a sum of non-overlapping `f64` components stored in increasing order of
//! magnitude; its sign is the sign of its last (largest) component. Products use Dekker's
//! splitting, never a fused multiply-add, and nothing here depends on the FPU rounding mode,
//! so the results are the same natively and in WebAssembly (round-to-nearest is assumed, which
//! both guarantee). Overflow and underflow are not handled: callers keep inputs in the
//! validated coordinate range (see [`crate::geometry::MAX_COORDINATE`]).
//!
//! This is the slow exact fallback of the filtered predicates; it allocates.

/// Splitter for Dekker's product: 2^27 + 1.
const SPLITTER: f64 = 134_217_729.0;

#[inline]
pub(crate) fn two_sum(a: f64, b: f64) -> (f64, f64) {
    let x = a + b;
    let bv = x - a;
    let av = x - bv;
    let br = b - bv;
    let ar = a - av;
    (x, ar + br)
}

#[inline]
fn split(a: f64) -> (f64, f64) {
    let c = SPLITTER * a;
    let abig = c - a;
    let hi = c - abig;
    (hi, a - hi)
}

#[inline]
pub(crate) fn two_product(a: f64, b: f64) -> (f64, f64) {
    let x = a * b;
    let (ahi, alo) = split(a);
    let (bhi, blo) = split(b);
    let err1 = x - ahi * bhi;
    let err2 = err1 - alo * bhi;
    let err3 = err2 - ahi * blo;
    (x, alo * blo - err3)
}

/// An exact sum of non-overlapping doubles, smallest first. Empty means zero.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Expansion(Vec<f64>);

impl Expansion {
    /// The exact value `a`.
    pub fn from_f64(a: f64) -> Self {
        if a == 0.0 {
            Expansion(Vec::new())
        } else {
            Expansion(vec![a])
        }
    }

    /// The exact difference `a - b` of two doubles.
    pub fn diff(a: f64, b: f64) -> Self {
        let (x, y) = two_sum(a, -b);
        Self::from_pair(x, y)
    }

    /// The exact product `a * b` of two doubles.
    #[cfg(test)]
    pub fn product(a: f64, b: f64) -> Self {
        let (x, y) = two_product(a, b);
        Self::from_pair(x, y)
    }

    fn from_pair(hi: f64, lo: f64) -> Self {
        let mut v = Vec::with_capacity(2);
        if lo != 0.0 {
            v.push(lo);
        }
        if hi != 0.0 {
            v.push(hi);
        }
        Expansion(v)
    }

    /// -1, 0 or 1: the exact sign.
    pub fn sign(&self) -> i32 {
        match self.0.last() {
            None => 0,
            Some(&x) if x > 0.0 => 1,
            Some(_) => -1,
        }
    }

    /// An approximation of the value: the sum of the components, smallest first. The
    /// components do not overlap, so everything below the largest sums to less than its
    /// last bit: the estimate is within two ulps of the value.
    pub fn estimate(&self) -> f64 {
        self.0.iter().sum()
    }

    /// Exact negation.
    pub fn neg(&self) -> Self {
        Expansion(self.0.iter().map(|x| -x).collect())
    }

    /// Exact sum (Shewchuk's fast_expansion_sum_zeroelim).
    pub fn add(&self, other: &Expansion) -> Expansion {
        let e = &self.0;
        let f = &other.0;
        if e.is_empty() {
            return other.clone();
        }
        if f.is_empty() {
            return self.clone();
        }
        // Merge the components by magnitude, then accumulate.
        let mut merged = Vec::with_capacity(e.len() + f.len());
        let (mut i, mut j) = (0, 0);
        while i < e.len() && j < f.len() {
            if e[i].abs() < f[j].abs() {
                merged.push(e[i]);
                i += 1;
            } else {
                merged.push(f[j]);
                j += 1;
            }
        }
        merged.extend_from_slice(&e[i..]);
        merged.extend_from_slice(&f[j..]);
        // Linear expansion sum (Shewchuk's linear_expansion_sum with zero elimination):
        // robust for any merged order by magnitude.
        let mut h = Vec::with_capacity(merged.len());
        let mut q = merged[0];
        let mut qq: f64;
        if merged.len() == 1 {
            return Expansion::from_f64(q);
        }
        {
            let g1 = merged[1];
            let (a, b) = two_sum(g1, q);
            // fast_two_sum precondition |g1| >= |q| holds by the merge order.
            q = a;
            qq = b;
        }
        for &g in &merged[2..] {
            let (r, hh) = two_sum(qq, g);
            if hh != 0.0 {
                h.push(hh);
            }
            let (a, b) = two_sum(q, r);
            q = a;
            qq = b;
        }
        if qq != 0.0 {
            h.push(qq);
        }
        if q != 0.0 {
            h.push(q);
        }
        let mut out = Expansion(h);
        out.compress_order();
        out
    }

    /// Exact difference.
    pub fn sub(&self, other: &Expansion) -> Expansion {
        self.add(&other.neg())
    }

    /// Exact product with one double (Shewchuk's scale_expansion_zeroelim).
    pub fn scale(&self, b: f64) -> Expansion {
        let e = &self.0;
        if e.is_empty() || b == 0.0 {
            return Expansion(Vec::new());
        }
        let mut h = Vec::with_capacity(2 * e.len());
        let (mut q, hh) = two_product(e[0], b);
        if hh != 0.0 {
            h.push(hh);
        }
        for &ei in &e[1..] {
            let (p1, p0) = two_product(ei, b);
            let (sum, hh) = two_sum(q, p0);
            if hh != 0.0 {
                h.push(hh);
            }
            let (nq, hh) = two_sum(p1, sum);
            // fast_two_sum in the original; two_sum is exact without its precondition.
            if hh != 0.0 {
                h.push(hh);
            }
            q = nq;
        }
        if q != 0.0 {
            h.push(q);
        }
        let mut out = Expansion(h);
        out.compress_order();
        out
    }

    /// Exact product of two expansions.
    pub fn mul(&self, other: &Expansion) -> Expansion {
        let (small, big) = if self.0.len() <= other.0.len() {
            (self, other)
        } else {
            (other, self)
        };
        let mut acc = Expansion(Vec::new());
        for &c in &small.0 {
            acc = acc.add(&big.scale(c));
        }
        acc
    }

    /// Restores the invariant "non-overlapping, increasing magnitude, no zeros" after
    /// operations whose outputs are exact sums but may not be sorted by magnitude.
    /// Re-summing keeps the value exact.
    fn compress_order(&mut self) {
        let sorted = self.0.windows(2).all(|w| w[0].abs() <= w[1].abs());
        if sorted {
            return;
        }
        // Rebuild by repeated exact addition of single components (rare path).
        let comps = std::mem::take(&mut self.0);
        let mut acc = Expansion(Vec::new());
        for c in comps {
            acc = acc.add_component(c);
        }
        *self = acc;
    }

    /// Exact sum with one double (Shewchuk's grow_expansion_zeroelim); keeps the order.
    fn add_component(&self, b: f64) -> Expansion {
        let mut h = Vec::with_capacity(self.0.len() + 1);
        let mut q = b;
        for &e in &self.0 {
            let (s, hh) = two_sum(q, e);
            if hh != 0.0 {
                h.push(hh);
            }
            q = s;
        }
        if q != 0.0 {
            h.push(q);
        }
        Expansion(h)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn rng(state: &mut u64) -> f64 {
        *state = state.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
        let bits = (*state >> 11) as f64 / (1u64 << 53) as f64;
        bits * 2.0 - 1.0
    }

    #[test]
    fn cancellation_is_exact() {
        // (1e16 + 1) - 1e16 = 1, which plain f64 loses.
        let a = Expansion::from_f64(1e16).add(&Expansion::from_f64(1.0));
        let b = a.sub(&Expansion::from_f64(1e16));
        assert_eq!(b.estimate(), 1.0);
        let z = a.sub(&a);
        assert_eq!(z.sign(), 0);
    }

    #[test]
    fn products_match_integer_arithmetic() {
        // Integers below 2^26 multiply exactly in i128: compare (a*b - c*d) signs.
        let mut s = 7u64;
        for _ in 0..2000 {
            let a = (rng(&mut s) * 6.7e7).round();
            let b = (rng(&mut s) * 6.7e7).round();
            let c = (rng(&mut s) * 6.7e7).round();
            let d = (rng(&mut s) * 6.7e7).round();
            let e = Expansion::product(a, b).sub(&Expansion::product(c, d));
            let exact = (a as i128) * (b as i128) - (c as i128) * (d as i128);
            assert_eq!(e.sign(), exact.signum() as i32);
            assert_eq!(e.estimate(), exact as f64);
        }
    }

    #[test]
    fn expansion_product_is_exact() {
        let mut s = 11u64;
        for _ in 0..500 {
            let x = Expansion::diff(rng(&mut s), rng(&mut s) * 1e-9);
            let y = Expansion::diff(rng(&mut s) * 1e5, rng(&mut s));
            // (x*y) - (x*y) computed another way must be exactly zero.
            let p1 = x.mul(&y);
            let p2 = y.mul(&x);
            assert_eq!(p1.sub(&p2).sign(), 0);
            // Distributivity: x*(y+1) - x*y - x == 0.
            let y1 = y.add(&Expansion::from_f64(1.0));
            let d = x.mul(&y1).sub(&p1).sub(&x);
            assert_eq!(d.sign(), 0);
        }
    }
}
