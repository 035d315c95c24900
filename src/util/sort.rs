//! Compact stable sorting: a small insertion sort for short slices and a bottom-up merge sort
//! for long ones, behind one extension trait ([`CompactSort`]).
//!
//! Why not `slice::sort*`: the standard library's sorts (driftsort, ipnsort) are fast but
//! large: each instantiation (one per element type and comparator, i.e. one per call site)
//! inlines sorting networks and several fallbacks, about 7 KB of WebAssembly each. Fifty call
//! sites made 170 KB of the module (12% of its code, 52 KB gzipped). The sorts here cost a
//! few hundred bytes per call site.
//!
//! Both sorts are stable, so the result is the one order a comparator defines (ties keep
//! their input order), whatever the algorithm: replacing a stable `sort_by` by
//! `compact_sort_by` gives the same output. An unstable `sort_unstable*` whose ties are
//! indistinguishable (whole-value `Ord` on integers and tuples of them) gives the same output
//! too. Hot sorts of very long arrays (the Hilbert order of a bulk build) keep the standard
//! library's sort.

use std::cmp::Ordering;

/// Slices up to this length are sorted by insertion (no allocation).
const SHORT: usize = 20;

/// Stable sorts with small code; see the module documentation.
pub trait CompactSort<T> {
    /// Sorts by `Ord`, stable.
    fn compact_sort(&mut self)
    where
        T: Ord;
    /// Sorts by a comparator, stable.
    fn compact_sort_by<F: FnMut(&T, &T) -> Ordering>(&mut self, cmp: F);
    /// Sorts by a key, stable.
    fn compact_sort_by_key<K: Ord, F: FnMut(&T) -> K>(&mut self, key: F);
}

impl<T: Copy> CompactSort<T> for [T] {
    #[inline]
    fn compact_sort(&mut self)
    where
        T: Ord,
    {
        merge_sort(self, &mut |a: &T, b: &T| a < b);
    }

    #[inline]
    fn compact_sort_by<F: FnMut(&T, &T) -> Ordering>(&mut self, mut cmp: F) {
        merge_sort(self, &mut |a: &T, b: &T| cmp(a, b) == Ordering::Less);
    }

    #[inline]
    fn compact_sort_by_key<K: Ord, F: FnMut(&T) -> K>(&mut self, mut key: F) {
        merge_sort(self, &mut |a: &T, b: &T| key(a) < key(b));
    }
}

/// Stable insertion sort of a short slice: `less(a, b)` is "a strictly before b".
fn insertion_sort<T: Copy>(v: &mut [T], less: &mut impl FnMut(&T, &T) -> bool) {
    for i in 1..v.len() {
        let x = v[i];
        let mut j = i;
        while j > 0 && less(&x, &v[j - 1]) {
            v[j] = v[j - 1];
            j -= 1;
        }
        v[j] = x;
    }
}

/// Stable bottom-up merge sort: runs of `SHORT` sorted by insertion, then merged pairwise
/// through one buffer of the slice's length (ping-pong between the slice and the buffer).
fn merge_sort<T: Copy>(v: &mut [T], less: &mut impl FnMut(&T, &T) -> bool) {
    let n = v.len();
    if n <= SHORT {
        insertion_sort(v, less);
        return;
    }
    for run in v.chunks_mut(SHORT) {
        insertion_sort(run, less);
    }
    let mut buf: Vec<T> = v.to_vec();
    let mut width = SHORT;
    // `from_v`: the sorted runs of `width` are in `v` (else in `buf`).
    let mut from_v = true;
    while width < n {
        if from_v {
            merge_pass(v, &mut buf, width, less);
        } else {
            merge_pass(&buf, v, width, less);
        }
        from_v = !from_v;
        width *= 2;
    }
    if !from_v {
        v.copy_from_slice(&buf);
    }
}

/// Merges each pair of adjacent runs of `width` from `src` into `dst` (stable: on equal
/// elements the left run's comes first).
fn merge_pass<T: Copy>(src: &[T], dst: &mut [T], width: usize, less: &mut impl FnMut(&T, &T) -> bool) {
    let n = src.len();
    let mut start = 0;
    while start < n {
        let mid = (start + width).min(n);
        let end = (start + 2 * width).min(n);
        let (mut i, mut j, mut k) = (start, mid, start);
        while i < mid && j < end {
            if less(&src[j], &src[i]) {
                dst[k] = src[j];
                j += 1;
            } else {
                dst[k] = src[i];
                i += 1;
            }
            k += 1;
        }
        dst[k..k + (mid - i)].copy_from_slice(&src[i..mid]);
        k += mid - i;
        dst[k..k + (end - j)].copy_from_slice(&src[j..end]);
        start = end;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rng::Rng;

    #[test]
    fn matches_std_stable_sort_on_every_length_and_with_ties() {
        let mut rng = Rng::new(7);
        for n in (0..70).chain([127, 128, 129, 1000, 4097]) {
            // Keys with many ties; the second field tells apart elements of equal key.
            let v: Vec<(u32, u32)> = (0..n).map(|i| ((rng.next_u64() % 7) as u32, i as u32)).collect();
            let mut a = v.clone();
            let mut b = v.clone();
            a.compact_sort_by_key(|e| e.0);
            b.sort_by_key(|e| e.0);
            assert_eq!(a, b, "by key, n = {n}");
            let mut a = v.clone();
            let mut b = v.clone();
            a.compact_sort_by(|x, y| y.0.cmp(&x.0));
            b.sort_by(|x, y| y.0.cmp(&x.0));
            assert_eq!(a, b, "by comparator, n = {n}");
            let mut a = v.clone();
            let mut b = v;
            a.compact_sort();
            b.sort();
            assert_eq!(a, b, "by Ord, n = {n}");
        }
    }

    #[test]
    fn floats_by_total_order() {
        let mut v = vec![3.0, -1.0, f64::INFINITY, 0.5, -0.0, 0.0, 2.0, -7.5];
        v.extend((0..50).map(|i| (i as f64 * 0.37).sin()));
        let mut w = v.clone();
        v.compact_sort_by(f64::total_cmp);
        w.sort_by(f64::total_cmp);
        assert_eq!(v.iter().map(|x| x.to_bits()).collect::<Vec<_>>(), w.iter().map(|x| x.to_bits()).collect::<Vec<_>>());
    }
}
