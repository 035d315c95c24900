//! Protecting balls for sharp features (CGALmesh section 2.5, after Cheng, Dey and Ramos,
//! "Delaunay refinement for piecewise smooth complexes", 2007/2010).
//!
//! Every corner and a sampling of every curve of the [`FeatureGraph`] get a ball; the balls
//! enter the regular triangulation as weighted points (weight = squared radius) before
//! refinement, and every Steiner point added later has weight 0 and lies outside every ball.
//! The balls of one curve form a *chain* (its end corners included). The placement keeps
//! these conditions, with margins, which make the segment between two consecutive centers an
//! edge of the regular triangulation for the whole run:
//!
//! * consecutive balls of a chain overlap (so the chain covers its curve), and neither
//!   contains the other's center;
//! * any two other balls are disjoint: non-consecutive balls of one chain, balls of different
//!   chains (the first balls of two curves at a shared corner included; each overlaps the
//!   corner's ball only), and an isolated corner's ball with every other.
//!
//! Any two intersecting balls are thus consecutive on a chain, so no three balls meet, and a
//! point of the lens of two consecutive balls has negative power to both, equal on their
//! radical plane, and positive power to every other vertex: the lens's radical disk lies in
//! the dual of the edge.
//!
//! Placement: every point of a curve where the polyline bends is a center (so the chain of
//! mesh edges lies on the polyline exactly), unless `edge_distance` allows the chord to skip
//! it. Between those, centers follow a spacing: `edge_size`, at most [`LFS_SHARE`] of the
//! distance to the other features (other curves beyond the balls of the corners they share,
//! far parts of the same curve, other corners: so near a small angle between two curves the
//! spacing falls geometrically towards their corner), and capped where the conditions failed
//! in an earlier round (a cap relaxes by [`GRADING`] per unit of arc length). A curve ball's
//! radius is just over half its longer gap to a neighbouring curve ball ([`CURVE_SHARE`]);
//! next to a corner it is what the corner's ball leaves uncovered, so that curve balls near a
//! small angle can be much smaller than the corner's. Rounds repeat until every condition
//! holds. `edge_min_size` (or 1e-5 of the domain's diagonal) bounds the caps: a condition that
//! still fails there is reported as a warning.

use crate::criteria::SizingField;
use crate::domain::features::{Curve, FeatureGraph};
use crate::geometry::DVec3;
use crate::util::{FixedHasher, FixedMap};
use crate::geometry::{fmax, fmin};
use super::MeshError;

type FixedSet<K> = std::collections::HashSet<K, std::hash::BuildHasherDefault<FixedHasher>>;

/// Radius of a curve ball as a fraction of its shorter adjacent gap (between 1/2, for the
/// overlap, and cos 30 degrees, for balls two apart around a bend of up to 60 degrees).
pub const RADIUS_RATIO: f64 = 0.7;
/// How fast a size cap relaxes along the curve (per unit of arc length).
pub const GRADING: f64 = 0.25;
/// A polyline vertex turning by less than this (radians) is no bend.
const BEND_EPS: f64 = 1e-9;
/// Rounds of cap refinement before giving up.
const MAX_ROUNDS: usize = 60;

/// What a ball protects.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Feature {
    /// A corner (index into the graph's corners).
    Corner(u32),
    /// A point of a curve: curve index and arc length.
    Curve(u32, f64),
}

/// A protecting ball.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Ball {
    /// Center (on the feature).
    pub center: DVec3,
    /// Radius.
    pub radius: f64,
    /// What it protects.
    pub feature: Feature,
}

/// The balls and, per curve, the chain of ball indices along it (from its start corner, or
/// around a closed loop with the first ball repeated at the end).
#[derive(Clone, Debug, Default)]
pub struct Protection {
    /// All balls: corners first (ball `k` is corner `k`), then curve samples.
    pub balls: Vec<Ball>,
    /// Per curve, its balls in order.
    pub chains: Vec<Vec<u32>>,
    /// Warnings for the user (polylines merged or chained).
    pub warnings: Vec<String>,
    /// Conditions that could not be met: where features are closer than the minimum size.
    /// Said only when a feature edge or corner is then missing from the mesh (the mesher
    /// checks at the end: `verify::missing_features`); the mesh usually keeps them all.
    pub near_miss: Option<String>,
    /// Rounds of refinement used.
    pub rounds: usize,
}

impl Protection {
    /// The consecutive pairs of every chain, with the curve index.
    pub fn edges(&self) -> impl Iterator<Item = (u32, u32, u32)> + '_ {
        self.chains
            .iter()
            .enumerate()
            .flat_map(|(k, ch)| ch.windows(2).map(move |w| (w[0], w[1], k as u32)))
    }
}

/// A size cap on a curve: at most `h` at arc length `s`, relaxing by [`GRADING`] per unit.
#[derive(Clone, Copy, Debug)]
struct Cap {
    s: f64,
    h: f64,
}

/// Bytes a protecting ball costs until refinement starts (see [`crate::model::BYTES_PER_BALL`]).
pub use crate::model::BYTES_PER_BALL;

/// Places the protecting balls of `graph` with no budget (see [`protect_bounded`]).
pub fn protect(graph: &FeatureGraph, edge_size: &SizingField, edge_distance: Option<&SizingField>, min_size: f64) -> Protection {
    // Without a memory budget, only the call deadline (which the caller set) stops it.
    protect_bounded(graph, edge_size, edge_distance, min_size, None).unwrap_or_default()
}

/// The budgets' checks of the protection, in one place: the time limit through the call
/// deadline the mesher installs around initialization ([`crate::domain::Deadline`]:
/// its error is the mesher's time-limit stop), and the memory budget (`max_memory_mb`)
/// against `balls` protecting balls of [`BYTES_PER_BALL`] each.
fn check_budgets(balls: f64, max_memory_mb: Option<f64>) -> Result<(), MeshError> {
    crate::domain::Deadline::check_time_limit("the protection of sharp features").map_err(MeshError::Domain)?;
    if let Some(m) = max_memory_mb {
        if balls * BYTES_PER_BALL > m * super::memory::MB {
            return Err(MeshError::MemoryLimit { limit_mb: m });
        }
    }
    Ok(())
}

/// Points in one piece of [`triangulate_bounded`].
const TRIANGULATE_CHUNK: usize = 1 << 12;

/// The initial triangulation of the surface points and the protecting balls: one bulk
/// construction, or, beyond [`TRIANGULATE_CHUNK`] points (hundreds of thousands of balls
/// along features sampled finely), a bulk construction of the first chunk and the others
/// inserted after it, with the budgets checked between chunks (`check_budgets`: a weighted
/// triangulation of balls along lines costs tens of microseconds per point). The
/// triangulation is the same either way (it is unique); vertex `i` is `points[i]`.
///
/// # Errors
/// The triangulation's errors; the call deadline's [`MeshError::Domain`].
pub fn triangulate_bounded(points: &[DVec3], weights: Option<&[f64]>, seed: u64) -> Result<crate::delaunay::Triangulation, MeshError> {
    if points.len() <= TRIANGULATE_CHUNK {
        return Ok(crate::delaunay::Triangulation::bulk(points, weights, seed)?);
    }
    let w = |a: usize, b: usize| weights.map(|w| &w[a..b]);
    let mut tri = crate::delaunay::Triangulation::bulk(&points[..TRIANGULATE_CHUNK], w(0, TRIANGULATE_CHUNK), seed)?;
    let mut at = TRIANGULATE_CHUNK;
    while at < points.len() {
        check_budgets(0.0, None)?;
        let end = (at + TRIANGULATE_CHUNK).min(points.len());
        tri.insert_many(&points[at..end], w(at, end), seed)?;
        at = end;
    }
    Ok(tri)
}

/// The number of balls a curve needs at least: its length over the largest spacing along it
/// (the edge size, at least `min_size`), sampled at 16 points, and its required centers.
fn estimated_balls(graph: &FeatureGraph, edge_size: &SizingField, required: &[Vec<f64>], min_size: f64) -> f64 {
    let mut n = graph.corners.len() as f64;
    for (k, c) in graph.curves.iter().enumerate() {
        let len = c.length();
        let h = (0..=16).map(|i| edge_size_at(edge_size, c.point_at(len * i as f64 / 16.0), Some(k))).fold(0.0, fmax);
        let h = fmax(fmin(h, len), min_size);
        n += fmax(len / h, required[k].len() as f64);
    }
    n
}

/// Places the protecting balls of `graph`. `edge_size` gives the target spacing along curves
/// (at the sample point); `edge_distance`, when given, lets a chord skip polyline bends as
/// long as the polyline stays within it; `min_size` bounds the refinement: polyline bends
/// closer than it along the curve are not all centers (the curve is resampled at about
/// `min_size`).
///
/// The notes of the graph (polylines merged or chained) come first in the warnings.
///
/// # Errors
/// Checked before the balls are placed, between curves and after every round
/// (`check_budgets`): [`MeshError::MemoryLimit`] when the balls would take more than
/// `max_memory_mb`; the call deadline's [`MeshError::Domain`] (the mesher turns it into its
/// time-limit stop).
pub fn protect_bounded(
    graph: &FeatureGraph,
    edge_size: &SizingField,
    edge_distance: Option<&SizingField>,
    min_size: f64,
    max_memory_mb: Option<f64>,
) -> Result<Protection, MeshError> {
    let mut p = protect_rounds(graph, edge_size, edge_distance, min_size, max_memory_mb)?;
    if !graph.notes.is_empty() {
        p.warnings.splice(0..0, graph.notes.iter().cloned());
    }
    Ok(p)
}

fn protect_rounds(
    graph: &FeatureGraph,
    edge_size: &SizingField,
    edge_distance: Option<&SizingField>,
    min_size: f64,
    max_memory_mb: Option<f64>,
) -> Result<Protection, MeshError> {
    let nc = graph.corners.len();
    let required: Vec<Vec<f64>> = graph.curves.iter().map(|c| required_params(c, edge_distance, min_size)).collect();
    check_budgets(estimated_balls(graph, edge_size, &required, min_size), max_memory_mb)?;
    let mut caps: Vec<Vec<Cap>> = vec![Vec::new(); graph.curves.len()];
    let mut corner_cap: Vec<f64> = vec![f64::INFINITY; nc];
    let corner_r = corner_radii(graph, edge_size, &required, min_size);
    let lfs = Lfs::new(graph, edge_size.min_constant().map(|e| e / LFS_SHARE));
    let mut cache: Vec<Option<CurvePlan>> = vec![None; graph.curves.len()];
    let mut out = Protection::default();
    for round in 0..MAX_ROUNDS {
        let rc: Vec<f64> = corner_r.iter().zip(&corner_cap).map(|(a, b)| a.min(*b).max(min_size)).collect();
        out = build(graph, edge_size, &required, &caps, &rc, &lfs, min_size, &mut cache, max_memory_mb)?;
        out.rounds = round + 1;
        let bad = violations(&out);
        if std::env::var("PROTECT_DEBUG").is_ok() {
            eprintln!("round {round}: {} balls, {} bad: {:?}", out.balls.len(), bad.len(), &bad[..bad.len().min(6)]);
            for &(i, _) in &bad[..bad.len().min(3)] {
                eprintln!("  ball {i}: {:?}", out.balls[i as usize]);
                for ch in &out.chains {
                    if let Some(pos) = ch.iter().position(|&x| x == i) {
                        for &x in &ch[pos.saturating_sub(2)..(pos + 3).min(ch.len())] {
                            let b = out.balls[x as usize];
                            eprintln!("     chain {x}: {:?} r {}", b.feature, b.radius);
                        }
                    }
                }
            }
        }
        if bad.is_empty() {
            return Ok(out);
        }
        let mut progressed = false;
        // The spacing around each ball now: its longest gap along a chain.
        let mut spacing = vec![0.0f64; out.balls.len()];
        for ch in &out.chains {
            for w in ch.windows(2) {
                let d = (out.balls[w[0] as usize].center - out.balls[w[1] as usize].center).length();
                spacing[w[0] as usize] = fmax(spacing[w[0] as usize], d);
                spacing[w[1] as usize] = fmax(spacing[w[1] as usize], d);
            }
        }
        for (i, want) in bad {
            let target = fmax(want, min_size);
            match out.balls[i as usize].feature {
                Feature::Corner(c) => {
                    let cur = rc[c as usize];
                    let target = fmax(RADIUS_RATIO * want, min_size);
                    if target < cur * 0.99 && cur > min_size {
                        corner_cap[c as usize] = target;
                        progressed = true;
                    }
                }
                Feature::Curve(k, s) => {
                    let cur = spacing[i as usize];
                    if target < cur * 0.99 && cur > min_size {
                        caps[k as usize].push(Cap { s, h: target });
                        progressed = true;
                    }
                }
            }
        }
        if !progressed {
            break;
        }
    }
    let bad = violations(&out);
    if !bad.is_empty() {
        let (i, _) = bad[0];
        let p = out.balls[i as usize].center;
        out.near_miss = Some(format!(
            "the sharp features are closer than the minimum edge size ({}) near ({:.6}, {:.6}, {:.6}) \
             ({} protecting balls overlap where they should not)",
            crate::criteria::length(min_size),
            p.x,
            p.y,
            p.z,
            bad.len()
        ));
    }
    Ok(out)
}

/// The edge size at `p` on curve `curve` (a sizing function's value that is not positive and
/// finite, which the mesher rejects where it checks it, counts as no bound here). Per-label
/// edge sizes are per polyline: the label is the curve's polyline id (`curve + 1`, as in the
/// mesh's `edge_labels`); `None` (a corner) takes the default.
fn edge_size_at(f: &SizingField, p: DVec3, curve: Option<usize>) -> f64 {
    let v = f.at(p, curve.map_or(0, |k| k as i32 + 1));
    if v.is_finite() && v > 0.0 {
        v
    } else {
        f64::INFINITY
    }
}

/// The cap at arc length `s` from a curve's caps.
fn cap_at(caps: &[Cap], s: f64) -> f64 {
    caps.iter().map(|c| c.h + GRADING * (s - c.s).abs()).fold(f64::INFINITY, fmin)
}

/// Arc lengths of a curve that must be centers: its ends and its bends (all bends without
/// `edge_distance`; with it, only those a chord cannot skip).
fn required_params(c: &Curve, edge_distance: Option<&SizingField>, min_size: f64) -> Vec<f64> {
    let n = c.points.len();
    let arc = c.arc_lengths();
    // Bends at least 2 min_size along the curve from the previous kept bend and from the
    // end: a polyline sampled far below the minimum size (a thousand points on a millimetre)
    // is resampled at about min_size, as balls of the minimum radius around every point
    // would swallow each other's centers.
    let len = c.length();
    let mut bends: Vec<usize> = Vec::new();
    let mut last = 0.0;
    for (k, &a) in arc.iter().enumerate().take(n - 1).skip(1) {
        if c.turning_angle(k) > BEND_EPS && a - last >= 2.0 * min_size && len - a >= 2.0 * min_size {
            bends.push(k);
            last = a;
        }
    }
    let mut keep: Vec<usize> = vec![0];
    match edge_distance {
        None => keep.extend(bends.iter().copied()),
        Some(dist) => {
            // Greedy: from the last kept point, skip as far as the chord stays within the bound
            // of every polyline point it skips.
            let mut i = 0;
            let cand: Vec<usize> = bends.iter().copied().chain(std::iter::once(n - 1)).collect();
            let mut ci = 0;
            while ci < cand.len() {
                let mut best = ci;
                let mut j = ci;
                while j < cand.len() {
                    let (a, b) = (c.points[i], c.points[cand[j]]);
                    let ok = (i + 1..cand[j]).all(|m| {
                        let p = c.points[m];
                        crate::domain::features::point_segment_distance(p, a, b) <= dist.at(p, 0)
                    });
                    if !ok {
                        break;
                    }
                    best = j;
                    j += 1;
                }
                if cand[best] != n - 1 {
                    keep.push(cand[best]);
                }
                i = cand[best];
                ci = best + 1;
            }
        }
    }
    keep.push(n - 1);
    keep.dedup();
    keep.into_iter().map(|k| arc[k]).collect()
}

/// Share of the local feature size a spacing may take (balls on two features `d` apart get
/// radii `RADIUS_RATIO * LFS_SHARE * d` each: they stay apart).
const LFS_SHARE: f64 = 0.6;

/// Distances from curve points to the other features, for the spacing near small angles and
/// nearby creases: segments of all curves on a grid.
struct Lfs<'a> {
    graph: &'a FeatureGraph,
    /// (curve, segment index) per grid cell.
    grid: FixedMap<(i64, i64, i64), Vec<(u32, u32)>>,
    cell: f64,
}

impl<'a> Lfs<'a> {
    /// The grid's cells are `search` wide (the largest distance queries need), or the mean
    /// segment length when it is not known.
    fn new(graph: &'a FeatureGraph, search: Option<f64>) -> Self {
        let mut total = 0.0;
        let mut n = 0usize;
        for c in &graph.curves {
            total += c.length();
            n += c.points.len() - 1;
        }
        let mean = if n > 0 { (total / n as f64).max(1e-300) } else { 1.0 };
        let cell = search.filter(|x| x.is_finite() && *x > 0.0).map_or(mean, |x| x.max(mean * 1e-3));
        let mut grid: FixedMap<(i64, i64, i64), Vec<(u32, u32)>> = Default::default();
        let key = |x: f64| (x / cell).floor() as i64;
        for (k, c) in graph.curves.iter().enumerate() {
            for m in 0..c.points.len() - 1 {
                let (a, b) = (c.points[m], c.points[m + 1]);
                let (lo, hi) = (a.min(b), a.max(b));
                for x in key(lo.x)..=key(hi.x) {
                    for y in key(lo.y)..=key(hi.y) {
                        for z in key(lo.z)..=key(hi.z) {
                            grid.entry((x, y, z)).or_default().push((k as u32, m as u32));
                        }
                    }
                }
            }
        }
        Lfs { graph, grid, cell }
    }

    /// Distance (up to `limit`) from the point at arc length `s` of curve `k` to the features
    /// it must stay apart from: other curves (outside the balls of corners they share with
    /// curve `k`, radii `rc`), far parts of curve `k` itself (arc distance more than twice
    /// the Euclidean one), and corners other than curve `k`'s ends. (A segment in several grid
    /// cells is measured once per cell: the minimum is the same.)
    fn distance(&self, k: usize, s: f64, rc: &[f64], limit: f64) -> f64 {
        let c = &self.graph.curves[k];
        let p = c.point_at(s);
        let mut best = limit;
        for (j, &q) in self.graph.corners.iter().enumerate() {
            let j = j as u32;
            if Some(j) != c.start && Some(j) != c.end {
                best = crate::geometry::fmin(best, (q - p).length());
            }
        }
        let r = ((limit / self.cell).ceil() as i64).min(32);
        let key = |x: f64| (x / self.cell).floor() as i64;
        let (x0, y0, z0) = (key(p.x), key(p.y), key(p.z));
        // Distance from p to the cell at offset (dx, dy, dz) along one axis.
        let gap = |i: i64, i0: i64, x: f64| -> f64 {
            if i > i0 {
                (i as f64) * self.cell - x
            } else if i < i0 {
                x - ((i + 1) as f64) * self.cell
            } else {
                0.0
            }
        };
        for x in x0 - r..=x0 + r {
            let gx = gap(x, x0, p.x);
            for y in y0 - r..=y0 + r {
                let gy = gap(y, y0, p.y);
                for z in z0 - r..=z0 + r {
                    let gz = gap(z, z0, p.z);
                    if gx * gx + gy * gy + gz * gz >= best * best {
                        continue;
                    }
                    let Some(list) = self.grid.get(&(x, y, z)) else { continue };
                    for &(kk, m) in list {
                        let o = &self.graph.curves[kk as usize];
                        let (m0, m1) = (m as usize, m as usize + 1);
                        let (a, b) = (o.points[m0], o.points[m1]);
                        let d = crate::domain::features::point_segment_distance(p, a, b);
                        if d >= best {
                            continue;
                        }
                        let arc = o.arc_lengths();
                        let (mut s0, mut s1) = (arc[m0], arc[m1]);
                        if kk as usize != k {
                            // Shared corners: only the part beyond the corner's ball counts.
                            let mut clipped = false;
                            for (end, at_start) in [(o.start, true), (o.end, false)] {
                                let Some(e) = end else { continue };
                                if Some(e) != c.start && Some(e) != c.end {
                                    continue;
                                }
                                let rr = rc[e as usize];
                                if at_start && s0 < rr {
                                    s0 = rr;
                                    clipped = true;
                                } else if !at_start && s1 > o.length() - rr {
                                    s1 = o.length() - rr;
                                    clipped = true;
                                }
                            }
                            if s0 >= s1 {
                                continue;
                            }
                            let d = if clipped {
                                crate::domain::features::point_segment_distance(p, o.point_at(s0), o.point_at(s1))
                            } else {
                                d
                            };
                            best = crate::geometry::fmin(best, d);
                        } else {
                            let arc_d = if s >= s0 && s <= s1 {
                                0.0
                            } else if c.closed {
                                let l = c.length();
                                (s0 - s).rem_euclid(l).min((s - s1).rem_euclid(l))
                            } else if s < s0 {
                                s0 - s
                            } else {
                                s - s1
                            };
                            if arc_d > 2.0 * d {
                                best = d;
                            }
                        }
                    }
                }
            }
        }
        best
    }
}

/// Corner ball radii before refinement: a share of the edge size, of the distance to the
/// features not ending at the corner, and of the arc length to the first bend (or end) of
/// every curve ending there (the first curve ball must fit between the corner's ball and it).
fn corner_radii(graph: &FeatureGraph, edge_size: &SizingField, required: &[Vec<f64>], min_size: f64) -> Vec<f64> {
    let mut r: Vec<f64> = graph.corners.iter().map(|&c| RADIUS_RATIO * edge_size_at(edge_size, c, None)).collect();
    for (k, c) in graph.curves.iter().enumerate() {
        // A curve's own edge size bounds the balls of its end corners too.
        for end in [c.start, c.end].into_iter().flatten() {
            let e = RADIUS_RATIO * edge_size_at(edge_size, graph.corners[end as usize], Some(k));
            r[end as usize] = r[end as usize].min(e);
        }
        let req = &required[k];
        let first = req.get(1).copied().unwrap_or(c.length());
        let last = c.length() - req.get(req.len().wrapping_sub(2)).copied().unwrap_or(0.0);
        if let Some(a) = c.start {
            r[a as usize] = r[a as usize].min(0.7 * first);
        }
        if let Some(b) = c.end {
            r[b as usize] = r[b as usize].min(0.7 * last);
        }
    }
    // Features not ending at the corner.
    for (j, &q) in graph.corners.iter().enumerate() {
        let j = j as u32;
        let mut d = f64::INFINITY;
        for (i, &o) in graph.corners.iter().enumerate() {
            if i as u32 != j {
                d = d.min((o - q).length());
            }
        }
        for c in &graph.curves {
            if c.start == Some(j) || c.end == Some(j) {
                continue;
            }
            d = d.min(c.distance_to_part(q, 0.0, c.length()));
        }
        r[j as usize] = r[j as usize].min(0.45 * d);
    }
    r.iter().map(|x| x.max(min_size)).collect()
}

/// Radius of a curve ball as a share of its longer adjacent gap to another curve ball (just
/// over half: consecutive balls overlap by a tenth of a radius, balls two apart stay clear
/// around bends of up to 110 degrees).
const CURVE_SHARE: f64 = 0.55;
/// Margins, as a share of the smaller radius of the pair: the lens of consecutive balls is at
/// least this deep, a center lies at least this far outside the other ball, and other balls
/// are at least this far apart.
const MARGIN: f64 = 0.1;

/// A curve's sample positions and what they were computed from (its caps and the radii of
/// its end corners): a round reuses them when neither changed.
#[derive(Clone, Debug)]
struct CurvePlan {
    caps: usize,
    rc: (f64, f64),
    params: Vec<f64>,
}

/// One round: centers along every curve under the caps, then radii. `rc`: corner radii.
#[allow(clippy::too_many_arguments)]
fn build(
    graph: &FeatureGraph,
    edge_size: &SizingField,
    required: &[Vec<f64>],
    caps: &[Vec<Cap>],
    rc: &[f64],
    lfs: &Lfs,
    min_size: f64,
    cache: &mut [Option<CurvePlan>],
    max_memory_mb: Option<f64>,
) -> Result<Protection, MeshError> {
    let mut out = Protection::default();
    // The spacing along curve k at arc length s, with corner radii `rc`.
    let spacing = |k: usize, s: f64, rc: &[f64]| -> f64 {
        let c = &graph.curves[k];
        let e = edge_size_at(edge_size, c.point_at(s), Some(k));
        let mut v = fmin(e, cap_at(&caps[k], s));
        let d = lfs.distance(k, s, rc, e / LFS_SHARE);
        v = fmin(v, LFS_SHARE * d);
        fmax(v, min_size)
    };
    // The first curve ball next to a corner sits just outside the corner's ball, at
    // `r_c + rho / 2` for its radius `rho` (so its center is clear of the corner's ball and
    // their lens is half a radius deep). A bend closer than that plus half a gap becomes the
    // first ball instead, and the corner's ball shrinks to make room for it.
    let mut rc: Vec<f64> = rc.to_vec();
    for _pass in 0..2 {
        for (k, c) in graph.curves.iter().enumerate() {
            let req = &required[k];
            let len = c.length();
            for (end, d_b) in [
                (c.start, req.get(1).copied().unwrap_or(len)),
                (c.end, len - req.get(req.len().wrapping_sub(2)).copied().unwrap_or(0.0)),
            ] {
                let Some(a) = end else { continue };
                if d_b >= len {
                    continue;
                }
                let s_of = |x: f64| if end == c.start { x } else { len - x };
                let h = spacing(k, s_of(d_b.min(rc[a as usize])), &rc);
                let rho = CURVE_SHARE * h;
                if d_b < rc[a as usize] + 0.5 * rho + 0.5 * h {
                    let want = (d_b - 0.5 * rho).max(0.5 * d_b);
                    rc[a as usize] = rc[a as usize].min(want).max(min_size);
                }
            }
        }
    }
    let rc = &rc[..];
    for (k, &p) in graph.corners.iter().enumerate() {
        out.balls.push(Ball { center: p, radius: rc[k], feature: Feature::Corner(k as u32) });
    }
    for (k, c) in graph.curves.iter().enumerate() {
        check_budgets(out.balls.len() as f64, max_memory_mb)?;
        let key_rc = (c.start.map(|a| rc[a as usize]).unwrap_or(0.0), c.end.map(|b| rc[b as usize]).unwrap_or(0.0));
        let params = match &cache[k] {
            Some(p) if p.caps == caps[k].len() && p.rc == key_rc => p.params.clone(),
            _ => {
                let params = plan_curve(k, c, &required[k], rc, &spacing)?;
                cache[k] = Some(CurvePlan { caps: caps[k].len(), rc: key_rc, params: params.clone() });
                params
            }
        };
        let mut chain = Vec::with_capacity(params.len());
        let last = params.len() - 1;
        for (q, &s) in params.iter().enumerate() {
            let id = if q == 0 && c.start.is_some() {
                c.start.unwrap()
            } else if q == last && c.end.is_some() {
                c.end.unwrap()
            } else if q == last && c.closed {
                chain[0]
            } else {
                out.balls.push(Ball { center: c.point_at(s), radius: 0.0, feature: Feature::Curve(k as u32, s) });
                (out.balls.len() - 1) as u32
            };
            chain.push(id);
        }
        out.chains.push(chain);
    }
    radii(graph, &mut out, min_size);
    check_budgets(out.balls.len() as f64, max_memory_mb)?;
    Ok(out)
}

/// The sample positions (arc lengths) of curve `k`, corners included, for the spacing
/// `spacing(k, s, rc)`.
fn plan_curve(k: usize, c: &Curve, req: &[f64], rc: &[f64], spacing: &dyn Fn(usize, f64, &[f64]) -> f64) -> Result<Vec<f64>, MeshError> {
    {
        let len = c.length();
        let h = |s: f64| -> f64 { spacing(k, s, rc) };
        // The sampled interval [lo, hi]: from the first curve ball after the start corner to
        // the last before the end corner (or the whole loop).
        let first_after = |r_c: f64, d_b: f64, toward: &dyn Fn(f64) -> f64| -> f64 {
            let mut rho = CURVE_SHARE * h(toward(r_c));
            let mut s1 = r_c + 0.5 * rho;
            rho = rho.min(CURVE_SHARE * h(toward(s1)));
            s1 = r_c + 0.5 * rho;
            if d_b < s1 + 0.5 * rho / CURVE_SHARE {
                d_b
            } else {
                s1
            }
        };
        let mut lo = 0.0;
        let mut hi = len;
        if let Some(a) = c.start {
            lo = first_after(rc[a as usize], req.get(1).copied().unwrap_or(len), &|x| x);
        }
        if let Some(b) = c.end {
            let d_b = len - req.get(req.len().wrapping_sub(2)).copied().unwrap_or(0.0);
            hi = len - first_after(rc[b as usize], d_b, &|x| len - x);
        }
        let mut params: Vec<f64> = Vec::new();
        if c.start.is_some() {
            params.push(0.0);
        }
        if hi > lo {
            let mut pts: Vec<f64> = vec![lo];
            pts.extend(req.iter().copied().filter(|&x| x > lo && x < hi));
            pts.push(hi);
            for w in pts.windows(2) {
                let (a, b) = (w[0], w[1]);
                params.push(a);
                // The number of gaps is the integral of 1/h; positions at its quantiles. The
                // integral is taken on a grid of at least 8 steps per gap (a second pass when
                // the first is too coarse) so that narrow caps are resolved.
                let integrate = |m: usize| -> Vec<f64> {
                    let mut cum = vec![0.0; m + 1];
                    for i in 0..m {
                        let s0 = a + (b - a) * i as f64 / m as f64;
                        let s1 = a + (b - a) * (i + 1) as f64 / m as f64;
                        cum[i + 1] = cum[i] + (s1 - s0) / h(0.5 * (s0 + s1));
                    }
                    cum
                };
                // Simpson's estimate first: a window shorter than about one spacing is one gap.
                let est = (b - a) * (1.0 / h(a) + 4.0 / h(0.5 * (a + b)) + 1.0 / h(b)) / 6.0;
                if est <= 0.75 {
                    continue;
                }
                let mut cum = integrate(((est * 8.0).ceil() as usize).clamp(8, 1 << 16));
                let total = cum[cum.len() - 1];
                if total * 8.0 > 2.0 * (cum.len() - 1) as f64 {
                    cum = integrate(((total * 8.0).ceil() as usize).min(1 << 16));
                }
                let m_steps = cum.len() - 1;
                let total = cum[m_steps];
                let mut n = total.ceil().max(1.0) as usize;
                if c.closed && pts.len() == 2 {
                    n = n.max(3);
                }
                for q in 1..n {
                    if q % 1024 == 0 {
                        check_budgets(0.0, None)?;
                    }
                    let target = total * q as f64 / n as f64;
                    let m = cum.partition_point(|&x| x < target).clamp(1, m_steps);
                    let (c0, c1) = (cum[m - 1], cum[m]);
                    let t = if c1 > c0 { (target - c0) / (c1 - c0) } else { 0.0 };
                    params.push(a + (b - a) * (m as f64 - 1.0 + t) / m_steps as f64);
                }
            }
            params.push(hi);
        } else if c.start.is_some() && c.end.is_some() {
            // The corners' balls leave no room for two: one ball between them (the check then
            // shrinks the corners' balls if needed).
            params.push(if (hi - lo).abs() <= 1e-12 * len { lo } else { 0.5 * len });
        }
        if c.end.is_some() {
            params.push(len);
        }
        params.dedup();
        Ok(params)
    }
}

/// Radii of the curve balls (from their neighbours) and of isolated corners.
fn radii(graph: &FeatureGraph, out: &mut Protection, min_size: f64) {
    // Curve ball radii: the smallest that overlaps every neighbour with the margin — just
    // over half the gap to a curve ball, what the corner's ball leaves uncovered towards a
    // corner.
    let nc = graph.corners.len();
    let mut need = vec![0.0f64; out.balls.len()];
    for ch in &out.chains {
        for w in ch.windows(2) {
            let (a, b) = (w[0] as usize, w[1] as usize);
            let d = (out.balls[a].center - out.balls[b].center).length();
            for (x, y) in [(a, b), (b, a)] {
                if x < nc {
                    continue;
                }
                let n = if y < nc {
                    // r_x + r_c >= d + MARGIN r_x.
                    (d - out.balls[y].radius) / (1.0 - MARGIN)
                } else {
                    CURVE_SHARE * d
                };
                need[x] = fmax(need[x], n);
            }
        }
    }
    // A ball next to a much shorter gap would hold its neighbour's center: cap it at 0.9 of
    // its shortest gap (consecutive balls still overlap while adjacent gaps differ by less
    // than a factor of about 2; beyond, the check caps the spacing).
    let mut shortest = vec![f64::INFINITY; out.balls.len()];
    let mut by_corner = vec![false; out.balls.len()];
    for ch in &out.chains {
        for w in ch.windows(2) {
            let (a, b) = (w[0] as usize, w[1] as usize);
            let d = (out.balls[a].center - out.balls[b].center).length();
            shortest[a] = fmin(shortest[a], d);
            shortest[b] = fmin(shortest[b], d);
            by_corner[a] |= b < nc;
            by_corner[b] |= a < nc;
        }
    }
    // (A ball next to a corner keeps what the corner's ball leaves uncovered.)
    for i in nc..out.balls.len() {
        if by_corner[i] {
            shortest[i] = f64::INFINITY;
        }
    }
    for i in nc..out.balls.len() {
        out.balls[i].radius = fmax(fmin(need[i], 0.9 * shortest[i]), min_size * CURVE_SHARE);
    }
    // Isolated corners: clear of every other ball.
    let mut used = vec![false; nc];
    for ch in &out.chains {
        for &b in ch {
            if (b as usize) < nc {
                used[b as usize] = true;
            }
        }
    }
    for k in 0..nc {
        if used[k] {
            continue;
        }
        let p = out.balls[k].center;
        let near = out
            .balls
            .iter()
            .enumerate()
            .filter(|&(j, _)| j != k)
            .map(|(_, b)| (b.center - p).length() - b.radius)
            .fold(f64::INFINITY, f64::min);
        out.balls[k].radius = out.balls[k].radius.min(0.8 * near).max(min_size * CURVE_SHARE);
    }
}

/// The balls that break a condition, each with the spacing wanted around it.
fn violations(p: &Protection) -> Vec<(u32, f64)> {
    let n = p.balls.len();
    let mut consecutive: FixedSet<(u32, u32)> = FixedSet::default();
    let mut bad: Vec<f64> = vec![f64::INFINITY; n];
    // Each ball's shortest gap along a chain.
    let mut shortest = vec![f64::INFINITY; n];
    for ch in &p.chains {
        for w in ch.windows(2) {
            let d = (p.balls[w[0] as usize].center - p.balls[w[1] as usize].center).length();
            shortest[w[0] as usize] = fmin(shortest[w[0] as usize], d);
            shortest[w[1] as usize] = fmin(shortest[w[1] as usize], d);
        }
    }
    for ch in &p.chains {
        for w in ch.windows(2) {
            let (a, b) = (w[0].min(w[1]), w[0].max(w[1]));
            consecutive.insert((a, b));
            let (ba, bb) = (&p.balls[a as usize], &p.balls[b as usize]);
            let d = (ba.center - bb.center).length();
            let small = fmin(ba.radius, bb.radius);
            let m = MARGIN * small;
            if ba.radius + bb.radius < d + 0.5 * m || fmax(ba.radius, bb.radius) > d - 0.5 * m {
                // Gaps of too different lengths side by side: around both balls, a spacing
                // close to the shorter gap (the longer one gets split).
                let want = 1.2 * fmin(shortest[a as usize], shortest[b as usize]);
                bad[a as usize] = fmin(bad[a as usize], want);
                bad[b as usize] = fmin(bad[b as usize], want);
            }
        }
    }
    let rmax = p.balls.iter().map(|b| b.radius).fold(0.0, fmax);
    if rmax <= 0.0 {
        return Vec::new();
    }
    let cell = 2.0 * rmax;
    let key = |q: DVec3| ((q.x / cell).floor() as i64, (q.y / cell).floor() as i64, (q.z / cell).floor() as i64);
    let mut grid: FixedMap<(i64, i64, i64), Vec<u32>> = FixedMap::default();
    for (i, b) in p.balls.iter().enumerate() {
        grid.entry(key(b.center)).or_default().push(i as u32);
    }
    for (i, b) in p.balls.iter().enumerate() {
        let (x, y, z) = key(b.center);
        for dx in -1..=1 {
            for dy in -1..=1 {
                for dz in -1..=1 {
                    let Some(list) = grid.get(&(x + dx, y + dy, z + dz)) else { continue };
                    for &j in list {
                        if j as usize <= i {
                            continue;
                        }
                        let c = &p.balls[j as usize];
                        let d = (b.center - c.center).length();
                        let m = 0.5 * MARGIN * fmin(b.radius, c.radius);
                        if b.radius + c.radius > d - m && !consecutive.contains(&(i as u32, j)) {
                            // Smaller balls, from a spacing of half their distance.
                            bad[i] = fmin(bad[i], 0.5 * d);
                            bad[j as usize] = fmin(bad[j as usize], 0.5 * d);
                        }
                    }
                }
            }
        }
    }
    bad.iter().enumerate().filter(|(_, g)| g.is_finite()).map(|(i, &g)| (i as u32, g)).collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::Polyline;

    fn check(p: &Protection) {
        assert!(violations(p).is_empty(), "violations left: {:?}", violations(p));
        // The chain covers the curve: consecutive balls overlap.
        for (a, b, _) in p.edges() {
            let (ba, bb) = (&p.balls[a as usize], &p.balls[b as usize]);
            assert!(ba.radius + bb.radius > (ba.center - bb.center).length());
        }
    }

    #[test]
    fn a_straight_segment_is_sampled_at_the_edge_size() {
        let g = FeatureGraph::from_polylines(&[Polyline { points: vec![DVec3::ZERO, DVec3::X] }]).unwrap();
        let p = protect(&g, &SizingField::Constant(0.1), None, 1e-6);
        check(&p);
        assert_eq!(p.chains.len(), 1);
        // Gaps of at most the edge size, and not many more centers than ten gaps need.
        let ch = &p.chains[0];
        for w in ch.windows(2) {
            let d = (p.balls[w[0] as usize].center - p.balls[w[1] as usize].center).length();
            assert!(d <= 0.1 + 1e-12, "gap {d}");
        }
        assert!(ch.len() <= 13, "{} centers", ch.len());
        assert!(p.warnings.is_empty());
    }

    #[test]
    fn bends_are_centers_and_small_angles_shrink_the_balls() {
        // Two segments meeting at 5 degrees at the origin (a corner), each of length 1.
        let t = 5f64.to_radians();
        let a = Polyline { points: vec![DVec3::ZERO, DVec3::X] };
        let b = Polyline { points: vec![DVec3::ZERO, DVec3::new(t.cos(), t.sin(), 0.0)] };
        let g = FeatureGraph::from_polylines(&[a, b]).unwrap();
        let p = protect(&g, &SizingField::Constant(0.1), None, 1e-6);
        check(&p);
        assert!(p.warnings.is_empty(), "{:?}", p.warnings);
        // Near the corner the balls are much smaller than the edge size.
        let near = p.balls.iter().filter(|b| b.center.length() < 0.2).map(|b| b.radius).fold(f64::INFINITY, f64::min);
        assert!(near < 0.01, "smallest ball near the 5-degree corner: {near}");
        // A bent polyline keeps its bend as a center.
        let bent = Polyline { points: vec![DVec3::ZERO, DVec3::new(0.5, 0.0, 0.0), DVec3::new(1.0, 0.1, 0.0)] };
        let g = FeatureGraph::from_polylines(&[bent]).unwrap();
        let p = protect(&g, &SizingField::Constant(0.3), None, 1e-6);
        check(&p);
        assert!(p.balls.iter().any(|b| b.center == DVec3::new(0.5, 0.0, 0.0)));
        // With an edge distance the small bend can be skipped.
        let p = protect(&g, &SizingField::Constant(0.3), Some(&SizingField::Constant(0.1)), 1e-6);
        check(&p);
        assert!(!p.balls.iter().any(|b| b.center == DVec3::new(0.5, 0.0, 0.0)));
    }

    #[test]
    fn a_closed_loop_and_an_isolated_corner() {
        let circle = Polyline {
            points: (0..=40)
                .map(|k| {
                    let t = (k % 40) as f64 / 40.0 * std::f64::consts::TAU;
                    DVec3::new(t.cos(), t.sin(), 0.0)
                })
                .collect(),
        };
        let mut g = FeatureGraph::from_polylines(&[circle]).unwrap();
        g.corners.push(DVec3::new(0.0, 0.0, 0.05));
        let p = protect(&g, &SizingField::Constant(0.5), None, 1e-6);
        check(&p);
        let ch = &p.chains[0];
        assert_eq!(ch.first(), ch.last(), "a loop's chain closes on its first ball");
        // Every bend of the 40-gon is a center: 40 distinct balls.
        assert_eq!(ch.len(), 41);
        // The isolated corner's ball stays clear of the loop's.
        let c = p.balls[0];
        assert!(matches!(c.feature, Feature::Corner(0)));
        assert!(c.radius > 0.0);
    }

    #[test]
    fn parallel_creases_closer_than_the_size_get_small_balls() {
        let a = Polyline { points: vec![DVec3::ZERO, DVec3::X] };
        let b = Polyline { points: vec![DVec3::new(0.0, 0.02, 0.0), DVec3::new(1.0, 0.02, 0.0)] };
        let g = FeatureGraph::from_polylines(&[a, b]).unwrap();
        let p = protect(&g, &SizingField::Constant(0.2), None, 1e-6);
        check(&p);
        assert!(p.balls.iter().all(|b| b.radius < 0.011));
    }
}
