//! Point files: one point per line, `x y z` or, weighted, `x y z w`.
//!
//! Blank lines and lines starting with `#` are skipped. Separators are spaces, tabs or commas.

use super::ReadError;
use crate::geometry::DVec3;

/// Points (and weights, all zero unless `weighted`) read from `.xyz` text.
///
/// # Errors
/// A [`ReadError`] with the line number when a line does not hold exactly 3 (or 4 with
/// `weighted`) numbers, or a number is not finite.
pub fn read_xyz(text: &str, weighted: bool) -> Result<(Vec<DVec3>, Vec<f64>), ReadError> {
    let want = if weighted { 4 } else { 3 };
    let mut pts = Vec::new();
    let mut wts = Vec::new();
    for (i, line) in text.lines().enumerate() {
        let line = line.trim();
        if line.is_empty() || line.starts_with('#') {
            continue;
        }
        let mut vals = [0.0f64; 4];
        let mut n = 0;
        for tok in line.split(|c: char| c.is_whitespace() || c == ',').filter(|t| !t.is_empty()) {
            if n == want {
                return Err(ReadError::at_line(
                    "xyz",
                    i + 1,
                    format!(
                        "expected {want} numbers ({}), found more",
                        if weighted { "x y z w" } else { "x y z; use --weights for x y z w" }
                    ),
                ));
            }
            let v: f64 = tok.parse().map_err(|_| {
                ReadError::at_line("xyz", i + 1, format!("'{tok}' is not a number"))
            })?;
            if !v.is_finite() {
                return Err(ReadError::at_line("xyz", i + 1, format!("'{tok}' is not finite")));
            }
            vals[n] = v;
            n += 1;
        }
        if n < want {
            return Err(ReadError::at_line(
                "xyz",
                i + 1,
                format!("expected {want} numbers, found {n}"),
            ));
        }
        pts.push(DVec3::new(vals[0], vals[1], vals[2]));
        wts.push(if weighted { vals[3] } else { 0.0 });
    }
    Ok((pts, wts))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reads_points_and_reports_bad_lines() {
        let (p, w) = read_xyz("# comment\n0 0 0\n\n1, 2, 3\n", false).unwrap();
        assert_eq!(p, vec![DVec3::ZERO, DVec3::new(1.0, 2.0, 3.0)]);
        assert_eq!(w, vec![0.0, 0.0]);
        let (_, w) = read_xyz("0 0 0 0.5\n", true).unwrap();
        assert_eq!(w, vec![0.5]);
        let e = read_xyz("0 0 0\n1 2\n", false).unwrap_err();
        assert_eq!(e.line, 2);
        let e = read_xyz("0 0 0 1\n", false).unwrap_err();
        assert!(e.message.contains("--weights"), "{e}");
        let e = read_xyz("0 x 0\n", false).unwrap_err();
        assert_eq!(e.line, 1);
        assert!(read_xyz("nan 0 0\n", false).is_err());
    }
}
