//! The `delmesh` command-line tool: a thin layer that parses flags, calls the library and
//! reports. Bad input gives a one-line error on stderr and exit code 2. The flags are parsed
//! and checked in `delmesh/args.rs`.

use delmesh::delaunay::Triangulation;
use std::process::ExitCode;
use std::time::Instant;

#[path = "delmesh/args.rs"]
mod args;

use args::{delaunay_args, mesh_args, parse_input_spec, DelaunayArgs, Flags, MeshArgs};

const USAGE: &str = "\
usage: delmesh <command> [flags]

commands:
  mesh     (--implicit NAME | --input FILE | --image FILE) [criteria] [--surface-only]
           [--seed N] [--max-vertices N] [--time-limit S] [--out FILE] [--stats]
      Tetrahedral (or surface) mesh of a domain by restricted Delaunay refinement.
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
pub(crate) struct UsageError(pub(crate) String);

impl<T: std::fmt::Display> From<T> for UsageError {
    fn from(e: T) -> Self {
        UsageError(e.to_string())
    }
}

/// The most read from an input that is not a regular file (a device, a pipe): `/dev/zero`
/// must not be read forever.
const MAX_STREAM_BYTES: u64 = 1 << 30;

/// The bytes of an input file, refused before reading when they cannot fit: a regular file
/// larger than half the machine's memory, or more than [`MAX_STREAM_BYTES`] from a device or
/// a pipe. Errors start with the path (`PATH: ...`).
fn read_input(path: &str) -> Result<Vec<u8>, UsageError> {
    use std::io::Read;
    let io = |e: std::io::Error| UsageError(format!("{path}: {e}"));
    let meta = std::fs::metadata(path).map_err(io)?;
    if meta.is_dir() {
        return Err(UsageError(format!("{path}: is a folder: give a file")));
    }
    if meta.is_file() {
        if let Some(mem) = delmesh::sys::memory_bytes() {
            if meta.len() as f64 > 0.5 * mem {
                return Err(UsageError(format!(
                    "{path}: the file has {} bytes, more than half of this machine's memory ({:.0} MB): it cannot be read \
                     and meshed here",
                    meta.len(),
                    mem / 1048576.0
                )));
            }
        }
        return std::fs::read(path).map_err(io);
    }
    let mut buf = Vec::new();
    std::fs::File::open(path).map_err(io)?.take(MAX_STREAM_BYTES + 1).read_to_end(&mut buf).map_err(io)?;
    if buf.len() as u64 > MAX_STREAM_BYTES {
        return Err(UsageError(format!(
            "{path}: not a regular file (a device or a pipe), and more than {} MB came from it without an end: write \
             the data to a file and give that",
            MAX_STREAM_BYTES >> 20
        )));
    }
    Ok(buf)
}

/// As [`read_input`], as UTF-8 text.
fn read_input_text(path: &str) -> Result<String, UsageError> {
    String::from_utf8(read_input(path)?).map_err(|e| UsageError(format!("{path}: not UTF-8 text ({e})")))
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
        "mesh" => cmd_mesh(flags),
        "version" | "--version" => {
            println!("delmesh {}", delmesh::version());
            Ok(ExitCode::SUCCESS)
        }
        other => Err(UsageError(format!(
            "unknown command '{other}' (commands: mesh, delaunay, version)"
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

/// Parses a whole command line (without the program name) and checks it without running
/// anything: what the fuzz target `cli_options` (fuzz/) runs on arbitrary arguments.
///
/// # Errors
/// The [`UsageError`] that running it would print.
#[allow(dead_code)]
pub(crate) fn check_command_line(mut args: Vec<String>) -> Result<(), UsageError> {
    if args.is_empty() {
        return Err(UsageError("no command".into()));
    }
    let cmd = args.remove(0);
    let mut f = Flags { args };
    if f.flag("--help") || f.flag("-h") {
        return Ok(());
    }
    match cmd.as_str() {
        "mesh" => mesh_args(f).map(drop),
        "delaunay" => delaunay_args(f).map(drop),
        "version" | "--version" | "help" | "--help" | "-h" => Ok(()),
        other => Err(UsageError(format!("unknown command '{other}' (commands: mesh, delaunay, version)"))),
    }
}

fn cmd_delaunay(mut f: Flags) -> Result<ExitCode, UsageError> {
    if f.flag("--help") || f.flag("-h") {
        println!("{DELAUNAY_HELP}");
        return Ok(ExitCode::SUCCESS);
    }
    let DelaunayArgs { points_file, random, seed, incremental, weighted, out, stats } = delaunay_args(f)?;
    let out = out.as_deref().map(OutFile::open).transpose()?;
    let (points, weights) = match (points_file, random) {
        (Some(_), Some(_)) => return Err(UsageError("give either --points or --random, not both".into())),
        (None, None) => return Err(UsageError("give --points FILE.xyz or --random N".into())),
        (Some(path), None) => {
            let text = read_input_text(&path)?;
            delmesh::io::xyz::read_xyz(&text, weighted).map_err(|e| UsageError(format!("{path}: {e}")))?
        }
        (None, Some(n)) => {
            if n == 0 {
                return Err(UsageError("--random needs at least 1 point".into()));
            }
            // About 300 bytes per point (coordinates, weights, cells, the build's buffers):
            // refused before allocating when far beyond the machine's memory, instead of an
            // allocation failure (abort) later.
            if let Some(mem) = delmesh::sys::memory_bytes() {
                let need = n as f64 * 300.0;
                if need > mem {
                    return Err(UsageError(format!(
                        "--random {n}: a triangulation of {n} points needs about {:.0} GB of memory and this machine \
                         has {:.0} GB: give at most about {} points",
                        need / 1e9,
                        mem / 1e9,
                        (mem / 300.0 / 1e6).floor() * 1e6
                    )));
                }
            }
            delmesh::delaunay::random_points(n, seed, weighted)
        }
    };
    let n = points.len();
    let t0 = Instant::now();
    let w = if weighted { Some(weights.as_slice()) } else { None };
    let tri = if incremental {
        Triangulation::build_in_order(&points, w, &delmesh::delaunay::random_order(n, seed))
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
    if let Some(o) = out {
        o.write(|w| delmesh::io::medit::write_triangulation_medit(w, &tri))?;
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

const MESH_HELP: &str = "\
usage: delmesh mesh (--implicit NAME | --input FILE[:IN,OUT]... [--accept-defects] [--weld TOL]
                    | --image FILE [--iso V [--inside above|below]] [--label-interpolation M])
                    [--facet-angle DEG] [--facet-size L] [--facet-distance L]
                    [--cell-radius-edge-ratio R] [--cell-size L] [--surface-only]
                    [--features [ANGLE]] [--polylines FILE] [--edge-size L]
                    [--edge-distance L] [--edge-min-size L] [--facet-min-size L]
                    [--cell-min-size L] [--manifold [with-boundary]]
                    [--seed N] [--max-vertices N] [--time-limit S] [--max-memory-mb M]
                    [--relative-error-bound E] [--out FILE.(mesh|vtu|off|stl|msh)]
                    [--msh-binary] [--order 2] [--stats]
                    [--odt] [--lloyd] [--no-perturb] [--no-exude] [--optimize-time-limit S]
                    [--sliver-bound DEG] [--max-iterations N] [--convergence F]
                    [--freeze-bound F]

  --implicit NAME   a built-in shape: sphere, ellipsoid, torus, tanglecube, chair, klein,
                    heart, nested_spheres
  --input FILE[:INSIDE,OUTSIDE]
                    a closed triangle surface (OFF, STL, OBJ, PLY); repeat for a polyhedral
                    complex, giving each surface the subdomains on its two sides
  --accept-defects  mesh an input surface despite defects (holes, non-manifold edges,
                    degenerate triangles, self-intersections), which are otherwise errors
  --weld TOL        merge input vertices closer than TOL (nearly closed CAD exports)
  --image FILE      a 3D image (INR, INR.GZ, NRRD): labeled (one subdomain per label, 0 is
                    outside), or grey-level with --iso
  --iso V [--inside above|below]
                    grey-level image: mesh where the interpolated value is above (default) or
                    below V
  --label-interpolation nearest|smooth
                    labeled image: label between voxel centers (default smooth, as CGAL)
  criteria          CGAL's facet and cell criteria; a criterion not given is not used; with
                    no size criterion at all, sizes scaled to the domain are used (reported)
  --surface-only    stop after the surface: the output is a triangle mesh
  --features [ANGLE]
                    protect sharp features of --input surfaces: creases whose dihedral angle
                    deviates from flat by more than ANGLE degrees (default 60), boundaries,
                    edges where surfaces meet, and corners; they come out as chains of mesh
                    edges and vertices
  --polylines FILE  protect these curves too (any domain): one polyline per line,
                    'N x1 y1 z1 ... xN yN zN' (CGAL's format); their ends are corners
  --edge-size L     spacing of the protecting balls along features (default: the facet size)
  --edge-size-polyline ID:L
                    (repeatable) spacing L along polyline ID instead (ids from 1 as the
                    mesh's edge labels number them: Medit Edges references, VTU polyline)
  --edge-distance L let feature edges skip polyline bends while within L of the polyline
                    (default: every bend is a vertex)
  --edge-min-size L, --facet-min-size L, --cell-min-size L
                    elements at or below these sizes are never refined (near small angles)
  --manifold [with-boundary]
                    refine until the boundary is a 2-manifold (with-boundary: open
                    boundaries allowed)
  --seed N          seed of the initial probing (default 0); the same seed gives the same mesh
  --max-vertices N  stop at N vertices (exit code 3, the partial mesh is written to --out)
  --time-limit S    stop after S seconds of refinement (exit code 3, as above); the
                    optimization stages get what is left of S (they stop where they are,
                    the mesh complete, with a warning)
  --max-memory-mb M stop before the mesher's arrays would exceed M MB (MiB) with the partial
                    mesh's extraction (exit code 3, as above; the input domain not counted;
                    default 3/4 of the machine's memory)
  --relative-error-bound E
                    bisection precision relative to the bounding radius (default 1e-3)
  --out FILE        write the mesh: .mesh (Medit), .vtu (VTK), .msh (Gmsh 4.1: physical
                    groups = subdomains and patches), .off or .stl (surface); the folder
                    must exist (checked before meshing)
  --msh-binary      write the .msh file in gmsh's binary variant (default ASCII)
  --order 2         second-order elements in --out (.msh, .vtu, .mesh): 10-node tetrahedra
                    and 6-node triangles whose edge nodes lie on the surface (on the feature
                    polylines for feature edges); --stats adds order, edge_nodes,
                    straight_edges and elevate_s
  --stats           print one JSON line: vertices, boundary_facets, cells, subdomains, time_s
                    (per phase and optimization stage), refine_s, optimize_s, total_s,
                    vertices_per_s, peak_rss_mb, min_dihedral_deg, max_dihedral_deg,
                    dihedral_lt_5, dihedral_lt_10, min_facet_angle_deg, corners,
                    feature_edges, polylines, complete, volume_mismatch (the mesh's
                    volume differs from the input's), warnings, stages (per stage:
                    seconds, vertices moved, min dihedral before and after); with --out also
                    extract_s and write_s (seconds extracting the mesh and writing the file)
optimization (after refinement, as CGAL's make_mesh_3: sliver perturbation, then exudation):
  --odt, --lloyd    also smooth globally first (Lloyd, then ODT)
  --no-perturb      skip the sliver perturbation
  --no-exude        skip the sliver exudation
  --optimize-time-limit S
                    seconds each stage may run (default: no limit)
  --sliver-bound DEG
                    stop once every dihedral angle is at least DEG (default: as high as
                    the moves go, up to 24)
  --max-iterations N, --convergence F, --freeze-bound F
                    ODT and Lloyd: at most N iterations (default: no limit); stop when
                    the largest 5% of an iteration's moves average less than F times
                    the vertices' shortest edges (default 0.02); freeze vertices that
                    moved less than F times it (default 0.01)";

/// The `--out` file, opened (created if missing, not truncated) before any work, so that a
/// path that cannot be written fails at once; a file this run created is removed again
/// unless [`OutFile::write`] wrote it.
struct OutFile {
    path: String,
    file: Option<std::fs::File>,
    created: bool,
}

impl OutFile {
    fn open(path: &str) -> Result<OutFile, UsageError> {
        let p = std::path::Path::new(path);
        let dir = match p.parent() {
            Some(d) if !d.as_os_str().is_empty() => d,
            _ => std::path::Path::new("."),
        };
        if !dir.is_dir() {
            return Err(UsageError(format!(
                "--out {path}: the folder {} does not exist: create it first, or write elsewhere",
                dir.display()
            )));
        }
        if p.is_dir() {
            return Err(UsageError(format!("--out {path}: is a folder: give a file name")));
        }
        let created = !p.exists();
        let file = std::fs::OpenOptions::new()
            .write(true)
            .create(true)
            .truncate(false)
            .open(p)
            .map_err(|e| UsageError(format!("--out {path}: cannot write there ({e}): choose another path")))?;
        Ok(OutFile { path: path.to_string(), file: Some(file), created })
    }

    /// Truncates the file and streams `write` into it through a buffer.
    fn write(mut self, write: impl FnOnce(&mut dyn std::io::Write) -> std::io::Result<()>) -> Result<(), UsageError> {
        let file = self.file.take().expect("OutFile written once");
        let err = |e: std::io::Error| UsageError(format!("{}: {e}", self.path));
        file.set_len(0).map_err(err)?;
        let mut w = std::io::BufWriter::with_capacity(1 << 16, file);
        write(&mut w).map_err(err)?;
        w.into_inner().map_err(|e| err(e.into_error()))?;
        self.created = false;
        Ok(())
    }
}

impl Drop for OutFile {
    fn drop(&mut self) {
        if self.created {
            drop(self.file.take());
            let _ = std::fs::remove_file(&self.path);
        }
    }
}

fn cmd_mesh(mut f: Flags) -> Result<ExitCode, UsageError> {
    use delmesh::criteria::{Criteria, SizingField};
    use delmesh::domain::build::{build_domain, Caller, DomainSpec, ImageInput, ImageMode, SurfaceInput, SurfaceSource};
    use delmesh::refine::{MeshOptions, Mesher, Phase};
    use std::io::IsTerminal;
    if f.flag("--help") || f.flag("-h") {
        println!("{MESH_HELP}");
        return Ok(ExitCode::SUCCESS);
    }
    let MeshArgs {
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
    } = mesh_args(f)?;
    // Opened before any reading or meshing: an output path that cannot be written fails now.
    let out_file = out.as_deref().map(OutFile::open).transpose()?;
    // Files are read before the clock starts: reading input is not part of any phase.
    let read = read_input;
    let mut surfaces_bytes = Vec::new();
    for spec in &inputs {
        let (path, labels) = parse_input_spec(spec)?;
        if labels.is_none() && inputs.len() > 1 {
            return Err(UsageError(format!(
                "--input {spec}: with several surfaces give each the subdomains on its two sides, \
                 FILE:INSIDE,OUTSIDE (e.g. --input outer.off:1,0 --input inner.off:2,1)"
            )));
        }
        let bytes = match read(path) {
            Err(UsageError(m)) if labels.is_none() && path.contains(':') && !std::path::Path::new(path).exists() => {
                return Err(UsageError(format!(
                    "{m}; to give the subdomains on the surface's sides write FILE:INSIDE,OUTSIDE with two integers \
                     (e.g. --input outer.off:1,0)"
                )))
            }
            r => r?,
        };
        surfaces_bytes.push((path.to_string(), labels.unwrap_or((1, 0)), bytes));
    }
    let image_bytes = match &image {
        Some(p) => Some((p.clone(), read(p)?)),
        None => None,
    };
    if features.is_some() && inputs.is_empty() {
        return Err(UsageError(
            "--features detects the creases of --input surfaces; for an implicit or image domain \
             give the curves to protect with --polylines FILE"
                .into(),
        ));
    }
    let user_polylines = match &polylines_file {
        Some(p) => {
            let text = read_input_text(p).map_err(|UsageError(m)| UsageError(format!("--polylines {m}")))?;
            Some(delmesh::io::readers::read_polylines(&text).map_err(|e| UsageError(format!("{p}: {e}")))?)
        }
        None => None,
    };
    if (edge_size.is_some() || edge_distance.is_some() || edge_min_size.is_some()) && features.is_none() && user_polylines.is_none() {
        return Err(UsageError("--edge-size, --edge-distance and --edge-min-size apply to --features or --polylines".into()));
    }
    let mut graph: Option<delmesh::domain::features::FeatureGraph> = match &user_polylines {
        Some(p) => Some(
            delmesh::domain::features::FeatureGraph::from_polylines(p)
                .map_err(|e| UsageError(format!("{}: {e}", polylines_file.as_deref().unwrap_or(""))))?,
        ),
        None => None,
    };
    let spec = if let Some(name) = &implicit {
        DomainSpec::Implicit { name: name.clone() }
    } else if let Some((path, bytes)) = image_bytes {
        use delmesh::domain::image::{Inside, LabelInterpolation};
        let mode = match iso {
            Some(v) => {
                let side = match inside.as_deref() {
                    None | Some("above") => Inside::Above,
                    Some("below") => Inside::Below,
                    Some(x) => return Err(UsageError(format!("--inside expects above or below, got '{x}'"))),
                };
                if interpolation.is_some() {
                    return Err(UsageError("--label-interpolation applies to labeled images (without --iso)".into()));
                }
                ImageMode::Grey { iso: v, inside: side }
            }
            None => {
                if inside.is_some() {
                    return Err(UsageError("--inside needs --iso".into()));
                }
                ImageMode::Labels(match interpolation.as_deref() {
                    None | Some("smooth") => LabelInterpolation::Smooth,
                    Some("nearest") => LabelInterpolation::Nearest,
                    Some(x) => return Err(UsageError(format!("--label-interpolation expects nearest or smooth, got '{x}'"))),
                })
            }
        };
        let format = delmesh::io::readers::ImageFormat::from_file_name(&path);
        DomainSpec::Image(ImageInput { bytes, format, description: format!("image {path}"), name: path, mode })
    } else {
        let surfaces = surfaces_bytes
            .into_iter()
            .map(|(path, (ins, outs), bytes)| SurfaceInput {
                source: SurfaceSource::Bytes { bytes, format: delmesh::io::readers::SurfaceFormat::from_file_name(&path) },
                name: path,
                inside: ins,
                outside: outs,
            })
            .collect();
        DomainSpec::Surfaces { surfaces, accept_defects, weld, description: inputs.join(" + "), features }
    };
    let t_domain = Instant::now();
    let built = build_domain(spec, reb, Caller::CommandLine).map_err(|e| UsageError(e.message))?;
    for w in &built.warnings {
        eprintln!("delmesh: warning: {w}");
    }
    let built_warnings = built.warnings.len();
    let domain = built.domain;
    if let Some(detected) = built.features {
        match &mut graph {
            Some(g) => g.extend(detected),
            None => graph = Some(detected),
        }
    }
    let domain_s = t_domain.elapsed().as_secs_f64();
    let criteria = Criteria {
        facet_angle,
        facet_size: facet_size.map(SizingField::Constant),
        facet_distance: facet_distance.map(SizingField::Constant),
        cell_radius_edge_ratio: rer,
        cell_size: cell_size.map(SizingField::Constant),
        edge_size: edge_size.map(|e| {
            if edge_size_polylines.is_empty() {
                SizingField::Constant(e)
            } else {
                // Per polyline: the labels of the field are polyline ids.
                SizingField::PerSubdomain { values: edge_size_polylines.clone(), default: e }
            }
        }),
        edge_distance: edge_distance.map(SizingField::Constant),
        edge_min_size,
        facet_min_size,
        cell_min_size,
    };
    // Without --max-memory-mb, a budget of 3/4 of the machine's memory: a run that would
    // exhaust it (criteria that never terminate, sizes far too small) stops there with its
    // partial mesh (exit code 3) instead of aborting in a failed allocation.
    let default_memory = max_memory_mb.is_none();
    let max_memory_mb = max_memory_mb.or_else(|| delmesh::sys::memory_bytes().map(|b| (0.75 * b / 1048576.0).floor()));
    // --order 2 (elevation after extraction) needs the feature graph and the domain.
    let order2_features = if order == 2 { graph.clone() } else { None };
    let options = MeshOptions {
        surface_only,
        seed,
        max_vertices,
        time_limit,
        max_memory_mb,
        features: graph,
        manifold,
        ..Default::default()
    };
    let mut mesher = Mesher::new(domain, criteria, options).map_err(|e| UsageError(e.to_string()))?;
    // Options for tetrahedra in a surface-only run are ignored: said, not silent.
    let mut ignored: Vec<&str> = Vec::new();
    if surface_only {
        for (flag, on) in [("--cell-size", cell_size.is_some()), ("--cell-radius-edge-ratio", rer.is_some()), ("--cell-min-size", cell_min_size.is_some())] {
            if on {
                ignored.push(flag);
            }
        }
        if optimize != (delmesh::optimize::OptimizeOptions { seed, ..Default::default() }) {
            ignored.push("the optimization flags");
        }
    }
    let ignored = delmesh::refine::verify::surface_only_ignores(&ignored);
    if let Some(w) = &ignored {
        eprintln!("delmesh: warning: {w}");
    }
    for w in mesher.warnings() {
        eprintln!("delmesh: warning: {w}");
    }
    // Warnings found while meshing (protecting balls, manifold repair) are printed as they come.
    let mut warned = mesher.warnings().len();
    let bar = std::io::stderr().is_terminal();
    let mut last_bar = Instant::now();
    let mut budget_error = None;
    loop {
        let r = mesher.step(256);
        for w in &mesher.warnings()[warned..] {
            if bar {
                eprint!("\r\x1b[2K");
            }
            eprintln!("delmesh: warning: {w}");
        }
        warned = mesher.warnings().len();
        match r {
            Ok(p) => {
                if bar && last_bar.elapsed().as_secs_f64() > 0.1 {
                    last_bar = Instant::now();
                    eprint!(
                        "\r\x1b[2K[{}] {} vertices, {} facets, {} cells, queues {}/{}",
                        p.phase.name(),
                        p.vertices,
                        p.facets,
                        p.cells,
                        p.queue_facets,
                        p.queue_cells
                    );
                }
                if p.phase == Phase::Done {
                    break;
                }
            }
            Err(e) if e.is_budget() => {
                budget_error = Some(e);
                break;
            }
            Err(e) => {
                if bar {
                    eprintln!();
                }
                eprintln!("delmesh: error: {e}");
                return Ok(ExitCode::from(2));
            }
        }
    }
    if bar {
        eprint!("\r\x1b[2K");
    }
    let times = mesher.phase_times();
    let volume_mismatch = mesher.warnings().iter().any(|w| w.starts_with(delmesh::refine::verify::VOLUME_WARNING));
    let mut warnings_total = built_warnings + ignored.is_some() as usize + mesher.warnings().len();
    let criteria = mesher.criteria().clone();
    let mut fc = mesher.feature_counts();
    let (mut complex, domain) = mesher.into_parts();
    // Optimization of a complete volume mesh (a budget stop keeps the partial mesh as it
    // is; a surface mesh has no tetrahedra to optimize).
    let mut optimizer = None;
    if let (Some(cx), None, false) = (complex.as_mut(), &budget_error, surface_only) {
        let mut o = delmesh::optimize::Optimizer::new(&optimize, Some(&criteria)).map_err(|e| UsageError(e.to_string()))?;
        // --time-limit bounds the whole run: the stages get what refinement left of it.
        if let Some(t) = time_limit {
            o.set_deadline(t - (times.init + times.surface + times.cell_scan + times.volume));
        }
        loop {
            match o.step(cx, domain.as_ref(), 64) {
                Ok(p) => {
                    if bar && last_bar.elapsed().as_secs_f64() > 0.1 {
                        last_bar = Instant::now();
                        if let Some(s) = p.stage {
                            eprint!("\r\x1b[2K[{}] stage {}/{}, {} moves", s.name(), p.stage_index + 1, p.stages, p.moves);
                        }
                    }
                    if p.done {
                        break;
                    }
                }
                Err(e) => {
                    if bar {
                        eprintln!();
                    }
                    eprintln!("delmesh: error: {e}");
                    return Ok(ExitCode::from(2));
                }
            }
        }
        if let (true, Some(t)) = (o.stopped_at_deadline(), time_limit) {
            if bar {
                eprint!("\r\x1b[2K");
            }
            eprintln!("delmesh: warning: {}", delmesh::optimize::deadline_warning("--time-limit", t));
            warnings_total += 1;
        }
        optimizer = Some(o);
    }
    let order2_domain = (order == 2).then_some(domain);
    if bar {
        eprint!("\r\x1b[2K");
    }
    // Extracting the mesh and writing it (--stats: extract_s and write_s). The complex is
    // freed once the mesh is extracted: the statistics then come from the mesh, the same
    // numbers.
    let mut output_s = None;
    let mut summary = None;
    let mut order2_stats = String::new();
    if let Some(o) = out_file {
        use delmesh::io::{medit, msh, off, vtu};
        let t0 = Instant::now();
        let mesh = complex.as_ref().map(delmesh::mesh::Mesh::from_complex).unwrap_or_default();
        drop(complex);
        let t1 = Instant::now();
        // --order 2: the second-order nodes and elements (delmesh::elevate).
        let elevated = match &order2_domain {
            Some(d) => {
                let q = delmesh::elevate::elevate(&mesh, d.as_ref(), order2_features.as_ref()).map_err(|e| UsageError(e.message))?;
                if let Some(w) = q.warning() {
                    eprintln!("delmesh: warning: {w}");
                    warnings_total += 1;
                }
                Some(q)
            }
            None => None,
        };
        let (elevate_s, t1) = (t1.elapsed().as_secs_f64(), Instant::now());
        let path = o.path.clone();
        o.write(|w| {
            if let Some(q) = &elevated {
                if path.ends_with(".mesh") {
                    medit::write_medit_order2(w, &mesh, q)
                } else if path.ends_with(".vtu") {
                    vtu::write_vtu_order2(w, &mesh, q)
                } else {
                    msh::write_msh_order2(w, &mesh, q, msh_binary)
                }
            } else if path.ends_with(".mesh") {
                medit::write_medit(w, &mesh)
            } else if path.ends_with(".vtu") {
                vtu::write_vtu(w, &mesh)
            } else if path.ends_with(".off") {
                off::write_off(w, &mesh)
            } else if path.ends_with(".msh") {
                msh::write_msh(w, &mesh, msh_binary)
            } else {
                off::write_stl(w, &mesh)
            }
        })?;
        output_s = Some(((t1 - t0).as_secs_f64() - elevate_s, t1.elapsed().as_secs_f64()));
        if let Some(q) = &elevated {
            order2_stats = format!(",\"order\":2,\"edge_nodes\":{},\"straight_edges\":{},\"elevate_s\":{elevate_s:.6}", q.num_edge_nodes(), q.straight_edges);
        }
        if stats {
            summary = Some((mesh.num_vertices(), mesh.num_triangles(), mesh.num_tetrahedra(), mesh.subdomains().len(), mesh.quality()));
            fc.corners = mesh.num_corners();
            fc.feature_edges = mesh.num_feature_edges();
        }
    } else if stats {
        summary = Some(match &complex {
            Some(c) => delmesh::mesh::Mesh::summary_of_complex(c),
            None => (0, 0, 0, 0, delmesh::mesh::Mesh::default().quality()),
        });
        if let Some(cx) = &complex {
            // As Mesher::mesh_feature_counts, on the optimized complex.
            let tri = cx.triangulation();
            fc.corners = tri.vertices().filter(|v| cx.vertex_dimension(v.0) == delmesh::complex::DIM_CORNER).count();
            fc.feature_edges = cx.feature_edges_sorted().iter().filter(|((a, b), _)| cx.is_edge(*a, *b)).count();
        }
    }
    if let Some((nv, ntri, ntet, nsub, q)) = summary {
        let num = |x: f64| if x.is_finite() { format!("{x:.6}") } else { "null".into() };
        let refine_s = times.init + times.surface + times.cell_scan + times.volume;
        let mut t = format!("\"domain\":{},\"init\":{},\"surface\":{}", num(domain_s), num(times.init), num(times.surface));
        if !surface_only {
            t.push_str(&format!(",\"cell_scan\":{},\"volume\":{}", num(times.cell_scan), num(times.volume)));
        }
        let mut optimize_s = 0.0;
        let mut stages = Vec::new();
        if let Some(o) = &optimizer {
            optimize_s = o.elapsed();
            for st in o.stats() {
                t.push_str(&format!(",\"{}\":{}", st.stage.name(), num(st.seconds)));
                stages.push(format!(
                    "{{\"stage\":\"{}\",\"seconds\":{},\"vertices_moved\":{},\"moves\":{},\"iterations\":{},\
                     \"min_dihedral_before\":{},\"min_dihedral_after\":{},\"dihedral_lt_10_before\":{},\
                     \"dihedral_lt_10_after\":{},\"stop\":\"{}\"}}",
                    st.stage.name(),
                    num(st.seconds),
                    st.vertices_moved,
                    st.moves,
                    st.iterations,
                    num(st.min_dihedral_before),
                    num(st.min_dihedral_after),
                    st.dihedral_lt_10_before,
                    st.dihedral_lt_10_after,
                    st.stop.map_or("running", |r| r.name()),
                ));
            }
        }
        let rss = delmesh::sys::peak_rss_mb().map(|x| format!("{x:.1}")).unwrap_or_else(|| "null".into());
        let out_t = match output_s {
            Some((extract, write)) => format!(",\"extract_s\":{},\"write_s\":{}{order2_stats}", num(extract), num(write)),
            None => String::new(),
        };
        println!(
            "{{\"vertices\":{},\"boundary_facets\":{},\"cells\":{},\"subdomains\":{},\"time_s\":{{{t}}},\
             \"refine_s\":{},\"optimize_s\":{},\"total_s\":{},\"vertices_per_s\":{:.0},\"peak_rss_mb\":{rss},\
             \"min_dihedral_deg\":{},\"max_dihedral_deg\":{},\"dihedral_lt_5\":{},\"dihedral_lt_10\":{},\
             \"min_facet_angle_deg\":{},\"corners\":{},\"feature_edges\":{},\"polylines\":{},\"complete\":{},\
             \"volume_mismatch\":{},\"warnings\":{}{out_t},\"stages\":[{}]}}",
            nv,
            ntri,
            ntet,
            nsub,
            num(refine_s),
            num(optimize_s),
            num(refine_s + domain_s + optimize_s),
            nv as f64 / refine_s.max(1e-12),
            num(q.min_dihedral_deg),
            num(q.max_dihedral_deg),
            q.dihedral_lt_5,
            q.dihedral_lt_10,
            num(q.min_facet_angle_deg),
            fc.corners,
            fc.feature_edges,
            fc.polylines,
            budget_error.is_none(),
            volume_mismatch,
            warnings_total,
            stages.join(","),
        );
    }
    let e_kind = budget_error.as_ref().map(|e| matches!(e, delmesh::refine::MeshError::MemoryLimit { .. }));
    if let Some(e) = budget_error {
        // The core names the memory budget as the library's option: here it is a flag.
        let mut e = e.to_string().replace("max_memory_mb", "--max-memory-mb");
        if default_memory && matches!(e_kind, Some(true)) {
            e.push_str(" (the default budget is 3/4 of this machine's memory)");
        }
        match &out {
            Some(path) => eprintln!("delmesh: {e}; the partial mesh was written to {path}"),
            None => eprintln!("delmesh: {e}"),
        }
        return Ok(ExitCode::from(3));
    }
    Ok(ExitCode::SUCCESS)
}
