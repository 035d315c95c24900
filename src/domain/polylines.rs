//! Cleaning user polylines before they become curves of a
//! [`FeatureGraph`](super::features::FeatureGraph): repeated segments are merged, pieces are
//! chained, overlaps are refused.
//!
//! User polylines come from many tools: a CAD program's edge list gives every edge as its
//! own two-point polyline, in any order and direction; a script may give a curve twice, or a
//! curve and its reverse. Protecting balls placed twice on one curve never satisfy their
//! conditions, and a curve cut into thousands of two-point pieces gets a corner (and a corner
//! ball) at every piece's end. So, before the graph is built:
//!
//! * every segment (pair of consecutive points) is kept once: a segment given again, in
//!   either direction, is merged with the first and reported (a warning names both
//!   polylines);
//! * the segments are chained into maximal curves: a chain goes on through every point where
//!   exactly two segments meet, and stops at points where one or more than two meet (ends,
//!   junctions: they become corners); a cycle of such points is a closed loop. Chains are
//!   ordered by their first segment in input order and follow its direction, so polylines
//!   that were already maximal chains come out as given;
//! * two segments that lie on one line and overlap beyond a shared point (one folds back
//!   over the other, or a polyline runs along part of another) are refused with a message
//!   that names them: merging them would need their points on each other.
//!
//! Crossings away from the points are found later (`check_crossings` in
//! [`super::features`]).

use crate::util::sort::CompactSort;
use super::features::FeatureError;
use crate::geometry::DVec3;
use crate::model::Polyline;
use std::collections::BTreeMap;

/// The cleaned polylines and what was merged.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Cleaned {
    /// The chains (closed loops repeat their first point at the end).
    pub polylines: Vec<Polyline>,
    /// For each chain, the input polylines (1-based) it takes segments from, in order.
    pub sources: Vec<Vec<u32>>,
    /// What was merged, for the user (empty when the input was clean).
    pub notes: Vec<String>,
}

/// An exact key of a point (0.0 and -0.0 are one).
fn key(p: DVec3) -> [u64; 3] {
    let k = |x: f64| if x == 0.0 { 0 } else { x.to_bits() };
    [k(p.x), k(p.y), k(p.z)]
}

/// Do segments `[p, a]` and `[p, b]` from a shared point `p` overlap (same direction, along
/// one line)? The angle between them is below 1e-9 radians.
fn folds(p: DVec3, a: DVec3, b: DVec3) -> bool {
    let (u, v) = (a - p, b - p);
    let (lu, lv) = (u.length(), v.length());
    if lu == 0.0 || lv == 0.0 {
        return false;
    }
    let c = u.cross(v).length() / (lu * lv);
    u.dot(v) > 0.0 && c < 1e-9
}

/// A unique segment: its two point ids, and its origin (polyline index, segment number from 1).
type Seg = (u32, u32, u32, u32);

/// A repeated segment: (polyline, segment) of the repeat, (polyline, segment) of the first
/// one, and whether it is reversed.
type Repeat = (u32, u32, u32, u32, bool);

/// Merges repeated segments, chains the pieces and refuses overlaps. The points must be
/// finite and consecutive points distinct (checked by the caller).
///
/// # Errors
/// A [`FeatureError`] naming the two polylines (1-based) and segments that overlap along one
/// line.
pub fn clean(polylines: &[Polyline]) -> Result<Cleaned, FeatureError> {
    let (pos, segs, repeated) = unique_segments(polylines);
    let g = Graph::new(polylines, pos, segs);
    g.check_overlaps()?;
    // Chains: from every unvisited segment in input order, extended backwards and forwards
    // through points where exactly two segments meet.
    let mut used = vec![false; g.segs.len()];
    let mut out = Cleaned::default();
    let (mut joined, mut chains_joined) = (0usize, 0usize);
    for s0 in 0..g.segs.len() {
        if used[s0] {
            continue;
        }
        let (points, bsrc) = g.chain(s0, &mut used);
        let mut sources: Vec<u32> = Vec::new();
        for x in bsrc {
            if sources.last() != Some(&(x + 1)) {
                sources.push(x + 1);
            }
        }
        let mut distinct = sources.clone();
        distinct.compact_sort();
        distinct.dedup();
        if distinct.len() > 1 {
            joined += distinct.len();
            chains_joined += 1;
        }
        out.polylines.push(Polyline {
            points: points.iter().map(|&q| g.pos[q as usize]).collect(),
        });
        out.sources.push(sources);
    }
    if !repeated.is_empty() {
        out.notes.push(repeated_note(&repeated));
    }
    if joined > 0 {
        out.notes.push(format!(
            "{joined} polylines meeting end to end were chained into {} curves (a curve goes on where exactly two \
             pieces meet; the output's polyline ids number the curves)",
            chains_joined
        ));
    }
    Ok(out)
}

/// The points by exact position (in order of first appearance), the unique segments in input
/// order, and the segments given again.
fn unique_segments(polylines: &[Polyline]) -> (Vec<DVec3>, Vec<Seg>, Vec<Repeat>) {
    // Point ids by exact position, in order of first appearance.
    let mut ids: BTreeMap<[u64; 3], u32> = BTreeMap::new();
    let mut pos: Vec<DVec3> = Vec::new();
    let mut id = |p: DVec3| -> u32 {
        *ids.entry(key(p)).or_insert_with(|| {
            pos.push(p);
            (pos.len() - 1) as u32
        })
    };
    // Unique segments (a, b) with their origin (polyline, segment), in input order.
    let mut segs: Vec<Seg> = Vec::new();
    let mut seen: BTreeMap<(u32, u32), usize> = BTreeMap::new();
    let mut repeated: Vec<Repeat> = Vec::new();
    for (i, pl) in polylines.iter().enumerate() {
        let mut prev = id(pl.points[0]);
        for k in 1..pl.points.len() {
            let cur = id(pl.points[k]);
            let und = (prev.min(cur), prev.max(cur));
            match seen.get(&und) {
                Some(&s) => {
                    let (a, _, pi, pk) = segs[s];
                    repeated.push((i as u32, k as u32, pi, pk, a != prev));
                }
                None => {
                    seen.insert(und, segs.len());
                    segs.push((prev, cur, i as u32, k as u32));
                }
            }
            prev = cur;
        }
    }
    (pos, segs, repeated)
}

/// The note for the user about the repeated segments (`repeated` not empty).
fn repeated_note(repeated: &[Repeat]) -> String {
    let (i, k, pi, pk, rev) = repeated[0];
    let first = if i == pi {
        format!(
            "segment {k} of polyline {} repeats its segment {pk}{}",
            i + 1,
            if rev { " reversed" } else { "" }
        )
    } else {
        format!(
            "segment {k} of polyline {} repeats segment {pk} of polyline {}{}",
            i + 1,
            pi + 1,
            if rev { " reversed" } else { "" }
        )
    };
    let mut dup: Vec<u32> = repeated.iter().map(|r| r.0 + 1).collect();
    dup.compact_sort();
    dup.dedup();
    format!(
        "{} polyline segment(s) were given more than once and were merged ({first}; polylines with repeated \
         segments: {}): give each curve once",
        repeated.len(),
        list(&dup)
    )
}

/// The unique segments with the incidence lists (segment indices) of their points.
struct Graph<'a> {
    polylines: &'a [Polyline],
    pos: Vec<DVec3>,
    segs: Vec<Seg>,
    /// The number of segments at each point.
    deg: Vec<u32>,
    /// Point `p`'s segments are `inc[start[p]..start[p + 1]]`.
    start: Vec<u32>,
    inc: Vec<u32>,
    /// `CORNER_TURN_DEG` in radians.
    limit: f64,
}

impl<'a> Graph<'a> {
    fn new(polylines: &'a [Polyline], pos: Vec<DVec3>, segs: Vec<Seg>) -> Self {
        let np = pos.len();
        // Incidence lists (segment indices) per point.
        let mut deg = vec![0u32; np + 1];
        for &(a, b, _, _) in &segs {
            deg[a as usize] += 1;
            deg[b as usize] += 1;
        }
        let mut start = vec![0u32; np + 1];
        for p in 0..np {
            start[p + 1] = start[p] + deg[p];
        }
        let mut inc = vec![0u32; segs.len() * 2];
        let mut fill = start.clone();
        for (s, &(a, b, _, _)) in segs.iter().enumerate() {
            for p in [a, b] {
                inc[fill[p as usize] as usize] = s as u32;
                fill[p as usize] += 1;
            }
        }
        let limit = super::features::CORNER_TURN_DEG.to_radians();
        Graph { polylines, pos, segs, deg, start, inc, limit }
    }

    fn incident(&self, p: u32) -> &[u32] {
        &self.inc[self.start[p as usize] as usize..self.start[p as usize + 1] as usize]
    }

    /// The other end of segment `s` than `p`.
    fn other(&self, s: usize, p: u32) -> u32 {
        if self.segs[s].0 == p {
            self.segs[s].1
        } else {
            self.segs[s].0
        }
    }

    /// The segment after `s` at `p` when the chain goes on there: exactly two segments meet
    /// and the curve turns by at most CORNER_TURN_DEG (as `Curve::turning_angle` measures it:
    /// a sharper turn would become a corner again).
    fn next(&self, s: usize, p: u32) -> Option<usize> {
        let (polylines, pos, segs) = (self.polylines, &self.pos, &self.segs);
        if self.deg[p as usize] != 2 {
            return None;
        }
        let l = self.incident(p);
        let n = if l[0] as usize == s { l[1] } else { l[0] } as usize;
        // Within one input polyline the curve always goes on (its sharp turns become corners
        // later, as before); between pieces only where it turns by at most the limit.
        let (si, sk, ni, nk) = (segs[s].2, segs[s].3, segs[n].2, segs[n].3);
        let last = polylines[si as usize].points.len() as u32 - 1;
        let loop_close = polylines[si as usize].points.first()
            == polylines[si as usize].points.last()
            && sk.min(nk) == 1
            && sk.max(nk) == last;
        if si == ni && (sk.abs_diff(nk) == 1 || loop_close) {
            return Some(n);
        }
        let u = (pos[p as usize] - pos[self.other(s, p) as usize]).normalize_or_zero();
        let v = (pos[self.other(n, p) as usize] - pos[p as usize]).normalize_or_zero();
        (u.dot(v).clamp(-1.0, 1.0).acos() <= self.limit).then_some(n)
    }

    /// Overlaps: two segments from one point along one line in the same direction.
    fn check_overlaps(&self) -> Result<(), FeatureError> {
        let (pos, segs) = (&self.pos, &self.segs);
        for p in 0..pos.len() as u32 {
            let list = self.incident(p);
            for (x, &s) in list.iter().enumerate() {
                for &t in &list[x + 1..] {
                    let (a, b) = (self.other(s as usize, p), self.other(t as usize, p));
                    if folds(pos[p as usize], pos[a as usize], pos[b as usize]) {
                        let (ss, tt) = (&segs[s as usize], &segs[t as usize]);
                        let what = if ss.2 == tt.2 {
                            format!(
                                "polyline {} folds back over itself (segments {} and {})",
                                ss.2 + 1,
                                ss.3,
                                tt.3
                            )
                        } else {
                            format!(
                                "polylines {} and {} overlap (segment {} of {} and segment {} of {})",
                                ss.2 + 1,
                                tt.2 + 1,
                                ss.3,
                                ss.2 + 1,
                                tt.3,
                                tt.2 + 1
                            )
                        };
                        let q = pos[p as usize];
                        return Err(FeatureError {
                            message: format!(
                                "{what} along one line from ({}, {}, {}): give each piece of a curve once (split \
                                 the polylines at the points where they meet)",
                                q.x, q.y, q.z
                            ),
                        });
                    }
                }
            }
        }
        Ok(())
    }

    /// The chain through unvisited segment `s0` (marked used with the others it takes): its
    /// point ids, and for each of its segments the input polyline (0-based) it comes from.
    fn chain(&self, s0: usize, used: &mut [bool]) -> (Vec<u32>, Vec<u32>) {
        let segs = &self.segs;
        used[s0] = true;
        let (a0, b0, _, _) = segs[s0];
        let mut fwd: Vec<u32> = vec![a0, b0];
        let mut src: Vec<u32> = vec![segs[s0].2];
        let mut closed = false;
        // Forwards from b0.
        let mut p = b0;
        let mut s = s0;
        while let Some(n) = self.next(s, p) {
            if used[n] {
                closed = n == s0 || closed;
                break;
            }
            used[n] = true;
            p = self.other(n, p);
            fwd.push(p);
            src.push(segs[n].2);
            s = n;
        }
        if p == a0 && fwd.len() > 2 {
            closed = true;
        }
        let mut back: Vec<u32> = Vec::new();
        let mut bsrc: Vec<u32> = Vec::new();
        if !closed {
            let mut p = a0;
            let mut s = s0;
            while let Some(n) = self.next(s, p) {
                if used[n] {
                    break;
                }
                used[n] = true;
                p = self.other(n, p);
                back.push(p);
                bsrc.push(segs[n].2);
                s = n;
            }
        }
        back.reverse();
        bsrc.reverse();
        back.extend(fwd);
        bsrc.extend(src);
        (back, bsrc)
    }
}

/// "1, 2, 3" (at most 10, then "...").
fn list(ids: &[u32]) -> String {
    let mut s: Vec<String> = ids.iter().take(10).map(|x| x.to_string()).collect();
    if ids.len() > 10 {
        s.push(format!("... ({} in all)", ids.len()));
    }
    s.join(", ")
}

#[cfg(test)]
mod tests {
    use super::*;

    fn pl(p: &[[f64; 3]]) -> Polyline {
        Polyline {
            points: p.iter().map(|&a| DVec3::from_array(a)).collect(),
        }
    }

    #[test]
    fn clean_polylines_come_out_as_given() {
        let a = pl(&[[0., 0., 0.], [1., 0., 0.], [1., 1., 0.]]);
        let b = pl(&[[0., 0., 1.], [1., 0., 1.], [1., 1., 1.], [0., 0., 1.]]);
        let c = clean(&[a.clone(), b.clone()]).unwrap();
        assert_eq!(c.polylines, vec![a, b]);
        assert!(c.notes.is_empty());
    }

    #[test]
    fn repeated_and_reversed_segments_merge_and_pieces_chain() {
        let a = pl(&[[0., 0., 0.], [1., 0., 0.], [1., 1., 0.]]);
        let r = pl(&[[1., 1., 0.], [1., 0., 0.], [0., 0., 0.]]);
        let c = clean(&[a.clone(), a.clone(), r]).unwrap();
        assert_eq!(c.polylines, vec![a.clone()]);
        assert!(
            c.notes[0].contains("merged") && c.notes[0].contains("polyline 2"),
            "{:?}",
            c.notes
        );
        // A smooth curve as shuffled, reversed two-point pieces: one chain. Pieces meeting at
        // a sharp turn stay apart (the point is a corner).
        let s = pl(&[[0., 0., 0.], [1., 0., 0.], [2., 0.2, 0.], [3., 0.5, 0.]]);
        let pieces = vec![
            pl(&[[2., 0.2, 0.], [1., 0., 0.]]),
            pl(&[[2., 0.2, 0.], [3., 0.5, 0.]]),
            pl(&[[0., 0., 0.], [1., 0., 0.]]),
        ];
        let c = clean(&pieces).unwrap();
        assert_eq!(c.polylines.len(), 1);
        let mut pts = c.polylines[0].points.clone();
        if pts[0] != DVec3::ZERO {
            pts.reverse();
        }
        assert_eq!(pts, s.points);
        assert!(
            c.notes[0].contains("3 polylines meeting end to end were chained into 1 curves"),
            "{:?}",
            c.notes
        );
        let c = clean(&[
            pl(&[[1., 1., 0.], [1., 0., 0.]]),
            pl(&[[0., 0., 0.], [1., 0., 0.]]),
        ])
        .unwrap();
        assert_eq!(c.polylines.len(), 2);
    }

    #[test]
    fn overlaps_are_refused_with_their_names() {
        let a = pl(&[[0., 0., 0.], [1., 0., 0.]]);
        let b = pl(&[[0., 0., 0.], [0.5, 0., 0.], [0.5, 1., 0.]]);
        let e = clean(&[a, b]).unwrap_err();
        let m = &e.message;
        assert!(m.contains("polylines 1 and 2 overlap"), "{m}");
    }
}
