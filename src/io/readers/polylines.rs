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
    let mut out = Vec::new();
    for (k, line) in text.lines().enumerate() {
        let lno = k + 1;
        let line = line.trim();
        if line.is_empty() || line.starts_with('#') {
            continue;
        }
        let mut it = line.split_ascii_whitespace();
        let first = it.next().unwrap_or("");
        let n: usize = first.parse().map_err(|_| {
            ReadError::at_line("polylines", lno, format!("expected the number of points first, got '{first}'"))
        })?;
        if n < 2 {
            return Err(ReadError::at_line("polylines", lno, format!("a polyline needs at least 2 points, got {n}")));
        }
        let nums: Vec<&str> = it.collect();
        if nums.len() != 3 * n {
            return Err(ReadError::at_line(
                "polylines",
                lno,
                format!("{n} points need {} coordinates after the count, found {}", 3 * n, nums.len()),
            ));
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
