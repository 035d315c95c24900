//! Exact integer arithmetic for the predicates' last resort: every finite double is an
//! integer multiple of 2^-1074, so scaled by 2^1074 it is an integer (at most 2098 bits),
//! and a polynomial predicate evaluated on those integers has the sign of the real one.
//! Used only where expansion arithmetic could underflow: inputs whose magnitudes span more
//! than ~2^150 (a coordinate of 1e-300 beside one of 1); slow, and never on the hot path.

use std::cmp::Ordering;

/// A signed integer: magnitude in 64-bit limbs, least significant first, no high zero limb.
#[derive(Clone, Debug, PartialEq, Eq)]
pub(crate) struct Big {
    neg: bool,
    mag: Vec<u64>,
}

fn trim(v: &mut Vec<u64>) {
    while v.last() == Some(&0) {
        v.pop();
    }
}

fn cmp_mag(a: &[u64], b: &[u64]) -> Ordering {
    if a.len() != b.len() {
        return a.len().cmp(&b.len());
    }
    for i in (0..a.len()).rev() {
        if a[i] != b[i] {
            return a[i].cmp(&b[i]);
        }
    }
    Ordering::Equal
}

fn add_mag(a: &[u64], b: &[u64]) -> Vec<u64> {
    let (a, b) = if a.len() >= b.len() { (a, b) } else { (b, a) };
    let mut out = Vec::with_capacity(a.len() + 1);
    let mut carry = 0u64;
    for i in 0..a.len() {
        let (s1, c1) = a[i].overflowing_add(*b.get(i).unwrap_or(&0));
        let (s2, c2) = s1.overflowing_add(carry);
        out.push(s2);
        carry = (c1 as u64) + (c2 as u64);
    }
    if carry != 0 {
        out.push(carry);
    }
    out
}

/// `a - b` for `|a| >= |b|`.
fn sub_mag(a: &[u64], b: &[u64]) -> Vec<u64> {
    let mut out = Vec::with_capacity(a.len());
    let mut borrow = 0u64;
    for i in 0..a.len() {
        let (d1, b1) = a[i].overflowing_sub(*b.get(i).unwrap_or(&0));
        let (d2, b2) = d1.overflowing_sub(borrow);
        out.push(d2);
        borrow = (b1 as u64) + (b2 as u64);
    }
    trim(&mut out);
    out
}

impl Big {
    /// `x * 2^1074 * 2^shift` exactly (`x` finite).
    pub(crate) fn from_f64_scaled(x: f64, shift: u32) -> Big {
        debug_assert!(x.is_finite());
        let bits = x.to_bits();
        let e = ((bits >> 52) & 0x7ff) as u32;
        let frac = bits & ((1u64 << 52) - 1);
        let (mant, sh) = if e == 0 { (frac, 0) } else { (frac | (1 << 52), e - 1) };
        let sh = sh + shift;
        let (limbs, bit) = ((sh / 64) as usize, sh % 64);
        let mut mag = vec![0u64; limbs];
        let wide = (mant as u128) << bit;
        mag.push(wide as u64);
        mag.push((wide >> 64) as u64);
        trim(&mut mag);
        Big { neg: x < 0.0 && !mag.is_empty(), mag }
    }

    /// `x * 2^1074` exactly.
    pub(crate) fn from_f64(x: f64) -> Big {
        Big::from_f64_scaled(x, 0)
    }

    /// -1, 0 or 1.
    pub(crate) fn sign(&self) -> i32 {
        if self.mag.is_empty() {
            0
        } else if self.neg {
            -1
        } else {
            1
        }
    }

    pub(crate) fn add(&self, o: &Big) -> Big {
        if self.neg == o.neg {
            return Big { neg: self.neg, mag: add_mag(&self.mag, &o.mag) };
        }
        match cmp_mag(&self.mag, &o.mag) {
            Ordering::Equal => Big { neg: false, mag: Vec::new() },
            Ordering::Greater => Big { neg: self.neg, mag: sub_mag(&self.mag, &o.mag) },
            Ordering::Less => Big { neg: o.neg, mag: sub_mag(&o.mag, &self.mag) },
        }
    }

    pub(crate) fn neg(&self) -> Big {
        Big { neg: !self.neg && !self.mag.is_empty(), mag: self.mag.clone() }
    }

    pub(crate) fn sub(&self, o: &Big) -> Big {
        self.add(&o.neg())
    }

    pub(crate) fn mul(&self, o: &Big) -> Big {
        if self.mag.is_empty() || o.mag.is_empty() {
            return Big { neg: false, mag: Vec::new() };
        }
        let mut out = vec![0u64; self.mag.len() + o.mag.len()];
        for (i, &a) in self.mag.iter().enumerate() {
            let mut carry = 0u128;
            for (j, &b) in o.mag.iter().enumerate() {
                let t = out[i + j] as u128 + (a as u128) * (b as u128) + carry;
                out[i + j] = t as u64;
                carry = t >> 64;
            }
            let mut k = i + o.mag.len();
            while carry != 0 {
                let t = out[k] as u128 + carry;
                out[k] = t as u64;
                carry = t >> 64;
                k += 1;
            }
        }
        trim(&mut out);
        Big { neg: self.neg != o.neg, mag: out }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn big(x: i128) -> Big {
        // Integers as doubles are exact up to 2^53: build from two halves.
        let hi = (x >> 40) as f64 * (1u64 << 40) as f64;
        let lo = (x - ((x >> 40) << 40)) as f64;
        Big::from_f64(hi).add(&Big::from_f64(lo))
    }

    #[test]
    fn arithmetic_matches_i128() {
        let mut s = 12345u64;
        let mut r = || {
            s ^= s << 13;
            s ^= s >> 7;
            s ^= s << 17;
            (s as i64 >> 20) as i128
        };
        for _ in 0..2000 {
            let (a, b, c) = (r(), r(), r());
            let want = a * b - c * (a + b);
            let got = big(a).mul(&big(b)).sub(&big(c).mul(&big(a).add(&big(b))));
            assert_eq!(got.sign(), want.signum() as i32);
            // Both sides scaled by 2^(2 * 1074): products of two scaled values.
            let want_big = big(want / (1 << 40)).mul(&big(1 << 40)).add(&big(want % (1 << 40)).mul(&big(1)));
            assert_eq!(got, want_big);
        }
    }

    #[test]
    fn doubles_of_every_magnitude_are_exact() {
        // 2^-1074 * 2^1074 = 1; 1e-300 + 1 - 1 = 1e-300 exactly; opposite values cancel.
        assert_eq!(Big::from_f64(f64::from_bits(1)), Big { neg: false, mag: vec![1] });
        let tiny = Big::from_f64(1e-300);
        let one = Big::from_f64(1.0);
        assert_eq!(tiny.add(&one).sub(&one), tiny);
        assert_eq!(Big::from_f64(f64::MAX).add(&Big::from_f64(-f64::MAX)).sign(), 0);
        assert_eq!(Big::from_f64(-0.0).sign(), 0);
        assert_eq!(Big::from_f64(-2.5).mul(&Big::from_f64(4.0)).sign(), -1);
    }
}
