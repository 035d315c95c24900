//! Polyline files (CGAL's format): one polyline per line, `N x1 y1 z1 ... xN yN zN`. Blank
//! lines and lines starting with `#` are skipped.

use crate::geometry::DVec3;
use crate::io::ReadError;
use crate::model::Polyline;

/// Reads the polylines of a text file.
///
/// # Errors
/// A [`ReadError`] naming the line: a count that is not a whole number of at least 2, fewer or
/// more numbers than `3 N`, a number that does not parse or is not finite, or no polyline at
/// all.
pub fn read_polylines(text: &str) -> Result<Vec<Polyline>, ReadError> {
    read_polylines_within(text, None)
}

/// Bytes a polyline point costs once read and protected: its coordinates (24) and, as every
/// point may become a protecting ball's center, a ball's share
/// ([`crate::model::BYTES_PER_BALL`]).
pub const BYTES_PER_POINT: f64 = 24.0 + crate::model::BYTES_PER_BALL;

/// As [`read_polylines`], refusing a file whose points would take more than `max_memory_mb`
/// (MiB, [`BYTES_PER_POINT`] each), counted before each polyline is allocated.
///
/// # Errors
/// As [`read_polylines`], and a [`ReadError`] naming the line where the points pass the budget.
pub fn read_polylines_within(text: &str, max_memory_mb: Option<f64>) -> Result<Vec<Polyline>, ReadError> {
    let mut out = Vec::new();
    let mut points_so_far = 0usize;
    for (k, line) in text.lines().enumerate() {
        let lno = k + 1;
        let line = line.trim();
        if line.is_empty() || line.starts_with('#') {
            continue;
        }
        let mut it = line.split_ascii_whitespace();
        let first = it.next().unwrap_or("");
        let n: usize = first.parse().map_err(|e: std::num::ParseIntError| {
            let why = match e.kind() {
                std::num::IntErrorKind::PosOverflow => format!("the point count '{first}' is too large"),
                _ => format!("expected the number of points first, got '{first}'"),
            };
            ReadError::at_line("polylines", lno, why)
        })?;
        if n < 2 {
            return Err(ReadError::at_line("polylines", lno, format!("a polyline needs at least 2 points, got {n}")));
        }
        // The count is checked against the numbers on the line before anything is allocated
        // (3 N may not even fit in a machine word).
        let nums: Vec<&str> = it.collect();
        if n.checked_mul(3) != Some(nums.len()) {
            let need = n.checked_mul(3).map_or_else(|| format!("3 x {n}"), |x| x.to_string());
            return Err(ReadError::at_line(
                "polylines",
                lno,
                format!("{n} points need {need} coordinates after the count, found {}", nums.len()),
            ));
        }
        points_so_far = points_so_far.saturating_add(n);
        if let Some(m) = max_memory_mb {
            let need = points_so_far as f64 * BYTES_PER_POINT;
            if need > m * 1048576.0 {
                return Err(ReadError::at_line(
                    "polylines",
                    lno,
                    format!(
                        "the polylines have {points_so_far} points up to here, which need about {:.0} MB, more than \
                         the memory budget of {m:.0} MB: give fewer points (resample the curves) or raise the budget",
                        need / 1048576.0
                    ),
                ));
            }
        }
        let mut pts = Vec::with_capacity(n);
        for c in nums.chunks(3) {
            let mut xyz = [0.0; 3];
            for (j, t) in c.iter().enumerate() {
                let v: f64 = t
                    .parse()
                    .map_err(|_| ReadError::at_line("polylines", lno, format!("'{t}' is not a number")))?;
                if !v.is_finite() {
                    return Err(ReadError::at_line("polylines", lno, format!("coordinate '{t}' is not finite")));
                }
                xyz[j] = v;
            }
            pts.push(DVec3::from_array(xyz));
        }
        out.push(Polyline { points: pts });
    }
    if out.is_empty() {
        return Err(ReadError::at_line("polylines", 0, "no polyline in the file (one per line: N x1 y1 z1 ... xN yN zN)"));
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reads_cgal_polylines_and_names_bad_lines() {
        let p = read_polylines("# two\n2 0 0 0 1 0 0\n\n3 0 0 1  1 0 1  1 1 1\n").unwrap();
        assert_eq!(p.len(), 2);
        assert_eq!(p[1].points[2], DVec3::new(1.0, 1.0, 1.0));
        let e = read_polylines("2 0 0 0 1 0\n").unwrap_err();
        assert_eq!(e.line, 1);
        assert!(e.message.contains("6 coordinates"));
        assert_eq!(read_polylines("2 0 0 0 1 0 x\n").unwrap_err().line, 1);
        assert!(read_polylines("1 0 0 0\n").unwrap_err().message.contains("at least 2"));
        assert!(read_polylines("\n# nothing\n").is_err());
        assert!(read_polylines("2 0 0 0 1 0 inf\n").unwrap_err().message.contains("finite"));
    }
}
