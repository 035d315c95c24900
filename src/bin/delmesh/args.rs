//! The flags of `delmesh delaunay` and `delmesh mesh`: read, parsed and checked without
//! reading or writing any file (what the fuzz target `cli_options` runs on arbitrary
//! arguments, through `check_command_line`); the commands themselves are in `delmesh.rs`.

use delmesh::util::sort::CompactSort;
use super::UsageError;

/// Flags of one subcommand, consumed as they are read; leftovers are errors.
pub(crate) struct Flags {
    pub(crate) args: Vec<String>,
}

impl Flags {
    /// A flag that may be given once: a second occurrence is an error (not "unknown flag",
    /// and not silently the first or the last of the two).
    fn once(&self, name: &str, what: &str) -> Result<(), UsageError> {
        if self.args.iter().any(|a| a == name) {
            return Err(UsageError(format!("{name} is given twice{what}: give it once")));
        }
        Ok(())
    }

    pub(crate) fn flag(&mut self, name: &str) -> bool {
        if let Some(i) = self.args.iter().position(|a| a == name) {
            self.args.remove(i);
            true
        } else {
            false
        }
    }

    /// A flag without a value, given at most once.
    fn switch(&mut self, name: &str) -> Result<bool, UsageError> {
        let on = self.flag(name);
        if on {
            self.once(name, "")?;
        }
        Ok(on)
    }

    fn value(&mut self, name: &str) -> Result<Option<String>, UsageError> {
        let v = self.next_value(name)?;
        if let Some(v) = &v {
            self.once(name, &format!(" (first {name} {v})"))?;
        }
        Ok(v)
    }

    fn next_value(&mut self, name: &str) -> Result<Option<String>, UsageError> {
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

    /// Every value of a repeatable flag, in order.
    fn values(&mut self, name: &str) -> Result<Vec<String>, UsageError> {
        let mut out = Vec::new();
        while let Some(v) = self.next_value(name)? {
            out.push(v);
        }
        Ok(out)
    }

    /// A flag with an optional value: `Some(None)` when given alone, `Some(Some(v))` when the
    /// next argument is a value (does not start with `--`), `None` when absent.
    fn optional_value(&mut self, name: &str) -> Result<Option<Option<String>>, UsageError> {
        let Some(i) = self.args.iter().position(|a| a == name) else { return Ok(None) };
        self.args.remove(i);
        let v = if i < self.args.len() && !self.args[i].starts_with("--") { Some(self.args.remove(i)) } else { None };
        self.once(name, "")?;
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

/// The flags of `delmesh delaunay`, parsed and checked.
pub(crate) struct DelaunayArgs {
    pub(crate) points_file: Option<String>,
    pub(crate) random: Option<usize>,
    pub(crate) seed: u64,
    pub(crate) incremental: bool,
    pub(crate) weighted: bool,
    pub(crate) out: Option<String>,
    pub(crate) stats: bool,
}

/// Parses and checks the flags of `delmesh delaunay` (no file is read or written).
///
/// # Errors
/// A [`UsageError`] naming the flag.
pub(crate) fn delaunay_args(mut f: Flags) -> Result<DelaunayArgs, UsageError> {
    let points_file = f.value("--points")?;
    let random: Option<usize> = f.parsed("--random", "a number of points")?;
    let seed: u64 = f.parsed("--seed", "a non-negative integer")?.unwrap_or(0);
    let incremental = f.switch("--incremental")?;
    let weighted = f.switch("--weights")?;
    let out = f.value("--out")?;
    let stats = f.switch("--stats")?;
    f.finish()?;
    if let Some(o) = &out {
        if !o.ends_with(".mesh") {
            return Err(UsageError(format!("--out {o}: only .mesh output is supported here")));
        }
    }
    Ok(DelaunayArgs { points_file, random, seed, incremental, weighted, out, stats })
}

/// The optimization flags (see `MESH_HELP`).
fn optimize_options(f: &mut Flags, seed: u64) -> Result<delmesh::optimize::OptimizeOptions, UsageError> {
    use delmesh::optimize::{OptimizeOptions, StageOptions};
    let odt = f.switch("--odt")?;
    let lloyd = f.switch("--lloyd")?;
    let no_perturb = f.switch("--no-perturb")?;
    let no_exude = f.switch("--no-exude")?;
    let mut s = StageOptions::default();
    // The parameters given (a parameter no stage reads is an error below, not ignored).
    let mut given: Vec<&str> = Vec::new();
    if let Some(t) = f.parsed::<f64>("--optimize-time-limit", "a number of seconds")? {
        given.push("--optimize-time-limit");
        if !(t.is_finite() && t > 0.0) {
            return Err(UsageError(format!("--optimize-time-limit must be a positive number of seconds, got {t}")));
        }
        s.time_limit = t;
    }
    if let Some(b) = f.parsed::<f64>("--sliver-bound", "an angle in degrees")? {
        given.push("--sliver-bound");
        let max = delmesh::optimize::MAX_SLIVER_BOUND;
        if !(b.is_finite() && b > 0.0 && b <= max) {
            let why = delmesh::optimize::SLIVER_BOUND_REASON;
            return Err(UsageError(format!("--sliver-bound must be an angle in (0, {max}] degrees, got {b}: {why}")));
        }
        s.sliver_bound = b;
    }
    if let Some(n) = f.parsed::<usize>("--max-iterations", "a number of iterations")? {
        given.push("--max-iterations");
        s.max_iterations = n;
    }
    for (flag, slot) in [("--convergence", 0), ("--freeze-bound", 1)] {
        if let Some(x) = f.parsed::<f64>(flag, "a fraction")? {
            given.push(flag);
            if !(x.is_finite() && x >= 0.0) {
                return Err(UsageError(format!("{flag} must be a non-negative fraction, got {x}")));
            }
            if slot == 0 {
                s.convergence = x;
            } else {
                s.freeze_bound = x;
            }
        }
    }
    // A parameter no stage reads would be silently ignored: name the flags it needs.
    let given = |name: &str| given.contains(&name);
    if !(odt || lloyd) {
        if let Some(p) = ["--max-iterations", "--convergence", "--freeze-bound"].into_iter().find(|p| given(p)) {
            return Err(UsageError(format!("{p} applies to the global smoothing stages: add --odt or --lloyd, or remove {p}")));
        }
    }
    if !(odt || lloyd) && no_perturb && no_exude {
        if let Some(p) = ["--sliver-bound", "--optimize-time-limit"].into_iter().find(|p| given(p)) {
            return Err(UsageError(format!(
                "{p} applies to the optimization stages, and --no-perturb --no-exude turn them all off: remove {p}, or \
                 a --no- flag"
            )));
        }
    }
    Ok(OptimizeOptions {
        lloyd: lloyd.then_some(s),
        odt: odt.then_some(s),
        perturb: (!no_perturb).then_some(s),
        exude: (!no_exude).then_some(s),
        seed,
    })
}

/// `FILE` or `FILE:INSIDE,OUTSIDE` (the labels are parsed from the last `:`, so paths may
/// contain colons).
pub(crate) fn parse_input_spec(spec: &str) -> Result<(&str, Option<(i32, i32)>), UsageError> {
    if let Some((path, labels)) = spec.rsplit_once(':') {
        if let Some((a, b)) = labels.split_once(',') {
            if let (Ok(a), Ok(b)) = (a.trim().parse::<i32>(), b.trim().parse::<i32>()) {
                if a == b {
                    return Err(UsageError(format!("--input {spec}: the two sides must be different subdomains")));
                }
                return Ok((path, Some((a, b))));
            }
        }
    }
    Ok((spec, None))
}

fn positive(f: &mut Flags, name: &str) -> Result<Option<f64>, UsageError> {
    match f.parsed::<f64>(name, "a number")? {
        Some(v) if !(v.is_finite() && v > 0.0) => Err(UsageError(format!("{name} must be a positive number, got {v}"))),
        v => Ok(v),
    }
}

/// The flags of `delmesh mesh`, parsed and checked (everything that needs no file).
pub(crate) struct MeshArgs {
    pub(crate) implicit: Option<String>,
    pub(crate) inputs: Vec<String>,
    pub(crate) image: Option<String>,
    pub(crate) accept_defects: bool,
    pub(crate) weld: Option<f64>,
    pub(crate) iso: Option<f64>,
    pub(crate) inside: Option<String>,
    pub(crate) interpolation: Option<String>,
    pub(crate) facet_angle: Option<f64>,
    pub(crate) facet_size: Option<f64>,
    pub(crate) facet_distance: Option<f64>,
    pub(crate) rer: Option<f64>,
    pub(crate) cell_size: Option<f64>,
    pub(crate) surface_only: bool,
    pub(crate) seed: u64,
    pub(crate) max_vertices: Option<usize>,
    pub(crate) time_limit: Option<f64>,
    pub(crate) max_memory_mb: Option<f64>,
    pub(crate) reb: Option<f64>,
    pub(crate) features: Option<f64>,
    /// `--no-face-borders`: the borders between an input's face ids are not protected.
    pub(crate) no_face_borders: bool,
    pub(crate) polylines_file: Option<String>,
    pub(crate) edge_size: Option<f64>,
    /// `--edge-size-polyline ID:L`: (polyline id, size) pairs.
    pub(crate) edge_size_polylines: Vec<(i32, f64)>,
    pub(crate) edge_distance: Option<f64>,
    pub(crate) edge_min_size: Option<f64>,
    pub(crate) facet_min_size: Option<f64>,
    pub(crate) cell_min_size: Option<f64>,
    pub(crate) manifold: delmesh::refine::Manifold,
    pub(crate) out: Option<String>,
    pub(crate) msh_binary: bool,
    /// `--order 2`: second-order elements (1 by default).
    pub(crate) order: u8,
    pub(crate) stats: bool,
    pub(crate) optimize: delmesh::optimize::OptimizeOptions,
}

/// `--edge-size-polyline ID:L` (repeatable): (polyline id, size) pairs sorted by id; they
/// need `--edge-size`.
fn edge_size_polylines(f: &mut Flags, edge_size: Option<f64>) -> Result<Vec<(i32, f64)>, UsageError> {
    let mut edge_size_polylines: Vec<(i32, f64)> = Vec::new();
    for v in f.values("--edge-size-polyline")? {
        let parsed = v.split_once(':').and_then(|(a, b)| Some((a.trim().parse::<i32>().ok()?, b.trim().parse::<f64>().ok()?)));
        match parsed {
            Some((id, l)) if id >= 1 && l.is_finite() && l > 0.0 => {
                if edge_size_polylines.iter().any(|&(j, _)| j == id) {
                    return Err(UsageError(format!("--edge-size-polyline {v}: polyline {id} is given twice")));
                }
                edge_size_polylines.push((id, l));
            }
            _ => {
                return Err(UsageError(format!(
                    "--edge-size-polyline expects ID:L (a polyline id from 1, as the mesh's edge labels number them, and a positive size), got '{v}'"
                )))
            }
        }
    }
    if !edge_size_polylines.is_empty() && edge_size.is_none() {
        return Err(UsageError("--edge-size-polyline needs --edge-size (the size along the other polylines)".into()));
    }
    edge_size_polylines.compact_sort_by_key(|&(id, _)| id);
    Ok(edge_size_polylines)
}

/// Parses and checks the flags of `delmesh mesh` (no file is read or written: the fuzz
/// target `cli_options` runs this on arbitrary arguments).
///
/// # Errors
/// A [`UsageError`] naming the flag.
pub(crate) fn mesh_args(f: Flags) -> Result<MeshArgs, UsageError> {
    let a = parse_mesh_flags(f)?;
    check_bounds(&a)?;
    check_output(&a)?;
    check_domain(&a)?;
    Ok(a)
}

/// Reads every flag of `delmesh mesh` (values parsed, unknown flags refused); the checks
/// across flags are in [`check_bounds`], [`check_output`] and [`check_domain`].
fn parse_mesh_flags(mut f: Flags) -> Result<MeshArgs, UsageError> {
    let implicit = f.value("--implicit")?;
    let inputs = f.values("--input")?;
    let image = f.value("--image")?;
    let accept_defects = f.switch("--accept-defects")?;
    let weld: Option<f64> = f.parsed("--weld", "a length")?;
    let iso: Option<f64> = f.parsed("--iso", "a number")?;
    let inside = f.value("--inside")?;
    let interpolation = f.value("--label-interpolation")?;
    let facet_angle = f.parsed::<f64>("--facet-angle", "an angle in degrees")?;
    let facet_size = positive(&mut f, "--facet-size")?;
    let facet_distance = positive(&mut f, "--facet-distance")?;
    let rer = positive(&mut f, "--cell-radius-edge-ratio")?;
    let cell_size = positive(&mut f, "--cell-size")?;
    let surface_only = f.switch("--surface-only")?;
    let seed: u64 = f.parsed("--seed", "a non-negative integer")?.unwrap_or(0);
    let max_vertices: Option<usize> = f.parsed("--max-vertices", "a number of vertices")?;
    let time_limit = positive(&mut f, "--time-limit")?;
    let max_memory_mb = positive(&mut f, "--max-memory-mb")?;
    let reb = positive(&mut f, "--relative-error-bound")?;
    let features = match f.optional_value("--features")? {
        None => None,
        Some(None) => Some(60.0),
        Some(Some(v)) => match v.parse::<f64>() {
            Ok(a) if a.is_finite() && a > 0.0 && a < 180.0 => Some(a),
            _ => return Err(UsageError(format!("--features expects an angle in (0, 180) degrees, got '{v}'"))),
        },
    };
    let no_face_borders = f.switch("--no-face-borders")?;
    let polylines_file = f.value("--polylines")?;
    let edge_size = positive(&mut f, "--edge-size")?;
    let edge_size_polylines = edge_size_polylines(&mut f, edge_size)?;
    let edge_distance = positive(&mut f, "--edge-distance")?;
    let edge_min_size = positive(&mut f, "--edge-min-size")?;
    let facet_min_size = positive(&mut f, "--facet-min-size")?;
    let cell_min_size = positive(&mut f, "--cell-min-size")?;
    let manifold = match f.optional_value("--manifold")? {
        None => delmesh::refine::Manifold::Off,
        Some(None) => delmesh::refine::Manifold::Manifold,
        Some(Some(v)) if v == "with-boundary" => delmesh::refine::Manifold::WithBoundary,
        Some(Some(v)) => return Err(UsageError(format!("--manifold takes no value or 'with-boundary', got '{v}'"))),
    };
    let out = f.value("--out")?;
    let msh_binary = f.switch("--msh-binary")?;
    let order = f.parsed::<u8>("--order", "1 or 2")?.unwrap_or(1);
    let stats = f.switch("--stats")?;
    let optimize = optimize_options(&mut f, seed)?;
    f.finish()?;
    Ok(MeshArgs {
        implicit,
        inputs,
        image,
        accept_defects,
        weld,
        iso,
        inside,
        interpolation,
        facet_angle,
        facet_size,
        facet_distance,
        rer,
        cell_size,
        surface_only,
        seed,
        max_vertices,
        time_limit,
        max_memory_mb,
        reb,
        features,
        no_face_borders,
        polylines_file,
        edge_size,
        edge_size_polylines,
        edge_distance,
        edge_min_size,
        facet_min_size,
        cell_min_size,
        manifold,
        out,
        msh_binary,
        order,
        stats,
        optimize,
    })
}

/// Checks the ranges of the criteria, the bisection bound and the optimizers' stop.
fn check_bounds(a: &MeshArgs) -> Result<(), UsageError> {
    let &MeshArgs { facet_angle, rer, time_limit, reb, ref optimize, .. } = a;
    if let Err(e) = optimize.check_bounded(time_limit) {
        let stage = e.stage().name();
        return Err(UsageError(format!(
            "--{stage} with --convergence 0 and no --max-iterations, --optimize-time-limit or --time-limit never stops \
             (the moves never fall below 0): give one of them, or a positive --convergence (default 0.02)"
        )));
    }
    if let Some(e) = reb {
        let min = delmesh::domain::labeled::MIN_RELATIVE_ERROR;
        if !(min..1.0).contains(&e) {
            return Err(UsageError(format!(
                "--relative-error-bound {e:e} is out of range: give a value in [{min:e}, 1) (finer than doubles \
                 resolve, bisection could not reach it; the default is 1e-3)"
            )));
        }
    }
    if let Some(r) = rer {
        let min = delmesh::criteria::MIN_RADIUS_EDGE_RATIO;
        if r < min {
            return Err(UsageError(format!(
                "--cell-radius-edge-ratio {r} is impossible: no tetrahedron has a ratio below the regular \
                 tetrahedron's {min:.4} (sqrt(6)/4); give 2 or more (termination is guaranteed from 2)"
            )));
        }
    }
    if let Some(a) = facet_angle {
        if !(a.is_finite() && a > 0.0 && a < 90.0) {
            return Err(UsageError(format!("--facet-angle must be in (0, 90) degrees, got {a}")));
        }
    }
    Ok(())
}

/// Checks `--out`'s extension against `--msh-binary` and `--order`.
fn check_output(a: &MeshArgs) -> Result<(), UsageError> {
    let &MeshArgs { ref out, msh_binary, order, .. } = a;
    if let Some(o) = out {
        let ok = [".mesh", ".vtu", ".off", ".stl", ".msh"].iter().any(|e| o.ends_with(e));
        if !ok {
            return Err(UsageError(format!("--out {o}: the extension must be .mesh, .vtu, .off, .stl or .msh")));
        }
    }
    if msh_binary && !out.as_deref().is_some_and(|o| o.ends_with(".msh")) {
        return Err(UsageError("--msh-binary applies to --out FILE.msh".into()));
    }
    if !(1..=2).contains(&order) {
        return Err(UsageError(format!("--order expects 1 or 2, got {order}")));
    }
    if order == 2 && !out.as_deref().is_some_and(|o| [".mesh", ".vtu", ".msh"].iter().any(|e| o.ends_with(e))) {
        return Err(UsageError("--order 2 applies to --out FILE.msh, FILE.vtu or FILE.mesh".into()));
    }
    Ok(())
}

/// Checks that one kind of domain is given, with only the flags that apply to it.
fn check_domain(a: &MeshArgs) -> Result<(), UsageError> {
    let &MeshArgs {
        ref implicit, ref inputs, ref image, accept_defects, weld, iso, ref inside, ref interpolation, ..
    } = a;
    if let Some(w) = weld {
        if !(w.is_finite() && w >= 0.0) {
            return Err(UsageError(format!("--weld must be a non-negative length, got {w}")));
        }
    }
    let image_only = iso.is_some() || inside.is_some() || interpolation.is_some();
    if image_only && image.is_none() {
        return Err(UsageError("--iso, --inside and --label-interpolation apply to --image".into()));
    }
    if (accept_defects || weld.is_some()) && inputs.is_empty() {
        return Err(UsageError("--accept-defects and --weld apply to --input".into()));
    }
    let given = implicit.is_some() as u8 + (!inputs.is_empty()) as u8 + image.is_some() as u8;
    if given == 0 {
        return Err(UsageError("give a domain: --implicit NAME, --input FILE or --image FILE".into()));
    }
    if given > 1 {
        return Err(UsageError("give only one kind of domain: --implicit, --input or --image".into()));
    }
    for spec in inputs {
        let (_, labels) = parse_input_spec(spec)?;
        if labels.is_none() && inputs.len() > 1 {
            return Err(UsageError(format!(
                "--input {spec}: with several surfaces give each the subdomains on its two sides, \
                 FILE:INSIDE,OUTSIDE (e.g. --input outer.off:1,0 --input inner.off:2,1)"
            )));
        }
    }
    Ok(())
}
