//! The `delmesh` command-line tool: a thin layer that parses flags, calls the library and
//! reports. Bad input gives a one-line error on stderr and exit code 2.

use delmesh::delaunay::Triangulation;
use delmesh::geometry::DVec3;
use delmesh::rng::Rng;
use std::process::ExitCode;
use std::time::Instant;

const USAGE: &str = "\
usage: delmesh <command> [flags]

commands:
  delaunay (--points FILE.xyz | --random N [--seed S]) [--incremental] [--weights]
           [--out FILE.mesh] [--stats]
      Delaunay (regular, with --weights) triangulation of a point set.
  version  Print the version.

Run 'delmesh <command> --help' for the flags of a command.";

const DELAUNAY_HELP: &str = "\
usage: delmesh delaunay (--points FILE.xyz | --random N [--seed S]) [--incremental]
                        [--weights] [--out FILE.mesh] [--stats]

  --points FILE   one point per line: 'x y z', or 'x y z w' with --weights
                  (w = weight, the squared radius of the point's ball)
  --random N      N points uniform in the unit cube (seed 0 unless --seed); with --weights,
                  random weights up to (0.1 / N^(1/3))^2 so that some points are hidden
  --seed S        seed of --random and of the insertion order
  --incremental   insert the points one by one in random order (default: bulk insertion
                  with a spatial sort)
  --weights       weighted points: a regular triangulation
  --out FILE      write the tetrahedra as Medit .mesh (vertices in input order)
  --stats         print one JSON line: points, vertices, cells, hidden, duplicates,
                  seconds, points_per_s, peak_rss_mb";

/// A command-line usage error: printed on one line, exit code 2.
struct UsageError(String);

impl<T: std::fmt::Display> From<T> for UsageError {
    fn from(e: T) -> Self {
        UsageError(e.to_string())
    }
}

/// Flags of one subcommand, consumed as they are read; leftovers are errors.
struct Flags {
    args: Vec<String>,
}

impl Flags {
    fn flag(&mut self, name: &str) -> bool {
        if let Some(i) = self.args.iter().position(|a| a == name) {
            self.args.remove(i);
            true
        } else {
            false
        }
    }

    fn value(&mut self, name: &str) -> Result<Option<String>, UsageError> {
        let Some(i) = self.args.iter().position(|a| a == name) else {
            return Ok(None);
        };
        if i + 1 >= self.args.len() {
            return Err(UsageError(format!("{name} needs a value")));
        }
        let v = self.args.remove(i + 1);
        self.args.remove(i);
        Ok(Some(v))
    }

    fn parsed<T: std::str::FromStr>(&mut self, name: &str, what: &str) -> Result<Option<T>, UsageError> {
        match self.value(name)? {
            None => Ok(None),
            Some(v) => v
                .parse()
                .map(Some)
                .map_err(|_| UsageError(format!("{name} expects {what}, got '{v}'"))),
        }
    }

    fn finish(self) -> Result<(), UsageError> {
        match self.args.first() {
            None => Ok(()),
            Some(a) if a.starts_with('-') => Err(UsageError(format!("unknown flag {a}"))),
            Some(a) => Err(UsageError(format!("unexpected argument '{a}'"))),
        }
    }
}

fn main() -> ExitCode {
    let mut args: Vec<String> = std::env::args().skip(1).collect();
    if args.is_empty() || args[0] == "--help" || args[0] == "-h" || args[0] == "help" {
        println!("{USAGE}");
        return if args.is_empty() { ExitCode::from(2) } else { ExitCode::SUCCESS };
    }
    let cmd = args.remove(0);
    let flags = Flags { args };
    let result = match cmd.as_str() {
        "delaunay" => cmd_delaunay(flags),
        "version" | "--version" => {
            println!("delmesh {}", delmesh::version());
            Ok(ExitCode::SUCCESS)
        }
        other => Err(UsageError(format!(
            "unknown command '{other}' (commands: delaunay, version)"
        ))),
    };
    match result {
        Ok(code) => code,
        Err(UsageError(msg)) => {
            eprintln!("delmesh: error: {msg}");
            ExitCode::from(2)
        }
    }
}

fn cmd_delaunay(mut f: Flags) -> Result<ExitCode, UsageError> {
    if f.flag("--help") || f.flag("-h") {
        println!("{DELAUNAY_HELP}");
        return Ok(ExitCode::SUCCESS);
    }
    let points_file = f.value("--points")?;
    let random: Option<usize> = f.parsed("--random", "a number of points")?;
    let seed: u64 = f.parsed("--seed", "a non-negative integer")?.unwrap_or(0);
    let incremental = f.flag("--incremental");
    let weighted = f.flag("--weights");
    let out = f.value("--out")?;
    let stats = f.flag("--stats");
    f.finish()?;
    if let Some(o) = &out {
        if !o.ends_with(".mesh") {
            return Err(UsageError(format!("--out {o}: only .mesh output is supported here")));
        }
    }
    let (points, weights) = match (points_file, random) {
        (Some(_), Some(_)) => return Err(UsageError("give either --points or --random, not both".into())),
        (None, None) => return Err(UsageError("give --points FILE.xyz or --random N".into())),
        (Some(path), None) => {
            let text = std::fs::read_to_string(&path).map_err(|e| UsageError(format!("{path}: {e}")))?;
            delmesh::io::xyz::read_xyz(&text, weighted).map_err(|e| UsageError(format!("{path}: {e}")))?
        }
        (None, Some(n)) => {
            if n == 0 {
                return Err(UsageError("--random needs at least 1 point".into()));
            }
            random_points(n, seed, weighted)
        }
    };
    let n = points.len();
    let t0 = Instant::now();
    let w = if weighted { Some(weights.as_slice()) } else { None };
    let tri = if incremental {
        let mut order: Vec<u32> = (0..n as u32).collect();
        Rng::new(seed ^ 0x5EED_0F_0DE5).shuffle(&mut order);
        Triangulation::build_in_order(&points, w, &order)
    } else {
        Triangulation::bulk(&points, w, seed)
    }
    .map_err(|e| UsageError(e.to_string()))?;
    let seconds = t0.elapsed().as_secs_f64();
    if !tri.is_3d() {
        return Err(UsageError(
            "all points are coplanar (or fewer than 4): a 3D triangulation needs 4 points that \
             are not coplanar"
                .into(),
        ));
    }
    if let Some(path) = &out {
        let text = delmesh::io::medit::triangulation_to_medit(&tri);
        std::fs::write(path, text).map_err(|e| UsageError(format!("{path}: {e}")))?;
    }
    if stats {
        let rss = delmesh::sys::peak_rss_mb()
            .map(|x| format!("{x:.1}"))
            .unwrap_or_else(|| "null".into());
        println!(
            "{{\"points\":{n},\"vertices\":{},\"cells\":{},\"hidden\":{},\"duplicates\":{},\
             \"seconds\":{seconds:.6},\"points_per_s\":{:.0},\"peak_rss_mb\":{rss}}}",
            tri.num_vertices(),
            tri.num_finite_cells(),
            tri.num_hidden(),
            tri.num_duplicates(),
            n as f64 / seconds.max(1e-12),
        );
    }
    Ok(ExitCode::SUCCESS)
}

/// `n` points uniform in the unit cube; weighted: weights up to (0.1 / n^(1/3))^2.
fn random_points(n: usize, seed: u64, weighted: bool) -> (Vec<DVec3>, Vec<f64>) {
    let mut r = Rng::new(seed);
    let pts: Vec<DVec3> = (0..n).map(|_| DVec3::new(r.next_f64(), r.next_f64(), r.next_f64())).collect();
    let wmax = (0.1 / (n as f64).cbrt()).powi(2);
    let wts = if weighted {
        (0..n).map(|_| r.next_f64() * wmax).collect()
    } else {
        vec![0.0; n]
    };
    (pts, wts)
}
