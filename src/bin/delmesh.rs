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
    let out = out.as_deref().map(|o| OutFile::open(o, points_file.as_deref().as_slice())).transpose()?;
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
                    [--features [ANGLE]] [--no-face-borders] [--polylines FILE] [--edge-size L]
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
  --no-face-borders do not protect the borders between the faces of an --input with face ids
                    (OBJ groups, STL solids, PLY 'patch'); by default every border between
                    two ids is a feature whatever its angle, and the ids are the output's
                    patches, unchanged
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
                    volume differs from the input's), warnings (their count),
                    warning_kinds (each warning's kind), patches (per patch id: id, name,
                    triangles, area), delaunay (still a Delaunay/regular triangulation),
                    fixed_slivers (angles below 10 degrees at protected vertices), stages
                    (per stage: seconds, vertices moved, min dihedral before and after);
                    with --out also extract_s and write_s (seconds extracting the mesh and
                    writing the file)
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
                    ODT and Lloyd: at most N iterations (default 50; 0: none); stop when
                    the largest 5% of an iteration's moves average less than F times
                    the vertices' shortest edges (default 0.02); freeze vertices that
                    moved less than F times it (default 0.01)";

/// The `--out` file, checked before any work (`delmesh::io::output`: never one of the
/// inputs, the folder writable); written through a temporary file renamed into place, or
/// directly to a device (`/dev/null`), with a note.
struct OutFile {
    path: String,
    target: delmesh::io::output::OutputTarget,
}

impl OutFile {
    fn open(path: &str, inputs: &[&str]) -> Result<OutFile, UsageError> {
        Ok(OutFile { path: path.to_string(), target: delmesh::io::output::OutputTarget::check(path, inputs)? })
    }

    /// Streams `write` into the file through a buffer.
    fn write(self, write: impl FnOnce(&mut dyn std::io::Write) -> std::io::Result<()>) -> Result<(), UsageError> {
        if self.target.write(write)?.not_a_file {
            eprintln!("delmesh: note: --out {}: not a regular file (a device or a pipe): written to it directly, no file kept", self.path);
        }
        Ok(())
    }
}

/// The domain of a `mesh` command, built, with its build time and the features to protect.
struct Domain {
    domain: Box<dyn delmesh::domain::Domain>,
    /// The builder's warnings (printed already).
    warnings: usize,
    graph: Option<delmesh::domain::features::FeatureGraph>,
    seconds: f64,
    /// Names of the input's patches and subdomains (OBJ groups, STL solids).
    patch_names: delmesh::model::PatchNames,
    subdomain_names: delmesh::model::PatchNames,
}

fn cmd_mesh(mut f: Flags) -> Result<ExitCode, UsageError> {
    use delmesh::pipeline::Pipeline;
    use delmesh::refine::MeshOptions;
    if f.flag("--help") || f.flag("-h") {
        println!("{MESH_HELP}");
        return Ok(ExitCode::SUCCESS);
    }
    let a = mesh_args(f)?;
    // Opened before any reading or meshing: an output path that cannot be written fails now.
    let in_paths: Vec<&str> = a
        .inputs
        .iter()
        .flat_map(|s| [s.as_str(), parse_input_spec(s).map_or(s.as_str(), |p| p.0)])
        .chain(a.image.as_deref())
        .chain(a.polylines_file.as_deref())
        .collect();
    let out_file = a.out.as_deref().map(|o| OutFile::open(o, &in_paths)).transpose()?;
    let dom = mesh_domain(&a)?;
    // Without --max-memory-mb, a budget of 3/4 of the machine's memory: a run that would
    // exhaust it (criteria that never terminate, sizes far too small) stops there with its
    // partial mesh (exit code 3) instead of aborting in a failed allocation.
    let default_memory = a.max_memory_mb.is_none();
    let max_memory_mb = a.max_memory_mb.or_else(|| delmesh::sys::memory_bytes().map(|b| (0.75 * b / 1048576.0).floor()));
    let options = MeshOptions {
        surface_only: a.surface_only,
        seed: a.seed,
        max_vertices: a.max_vertices,
        time_limit: a.time_limit,
        max_memory_mb,
        features: dom.graph,
        manifold: a.manifold,
        ..Default::default()
    };
    let mut pipeline =
        Pipeline::new(dom.domain, mesh_criteria(&a), options, a.optimize.clone()).map_err(|e| UsageError(e.to_string()))?;
    pipeline.set_time_limit_name("--time-limit");
    pipeline.set_order(a.order);
    // Options for tetrahedra in a surface-only run are ignored: said, not silent.
    let mut ignored: Vec<&str> = Vec::new();
    if a.surface_only {
        for (flag, on) in [("--cell-size", a.cell_size.is_some()), ("--cell-radius-edge-ratio", a.rer.is_some()), ("--cell-min-size", a.cell_min_size.is_some())] {
            if on {
                ignored.push(flag);
            }
        }
        if a.optimize != (delmesh::optimize::OptimizeOptions { seed: a.seed, ..Default::default() }) {
            ignored.push("the optimization flags");
        }
    }
    let ignored = delmesh::refine::verify::surface_only_ignores(&ignored);
    if let Some(w) = &ignored {
        eprintln!("delmesh: warning: {w}");
    }
    if let Err(code) = run_pipeline(&mut pipeline) {
        return Ok(code);
    }
    let mut kinds = vec![WarningKind::Domain; dom.warnings];
    kinds.extend(ignored.iter().map(|_| WarningKind::IgnoredOptions));
    kinds.extend(pipeline.warnings().iter().map(|w| w.kind));
    let report = Report {
        domain_s: dom.seconds,
        warning_kinds: kinds,
        stats: a.stats,
        msh_binary: a.msh_binary,
        patch_names: dom.patch_names,
        subdomain_names: dom.subdomain_names,
    };
    let stop = pipeline.stopped().cloned();
    report.write(&mut pipeline, out_file)?;
    let Some(Stop::Budget(e)) = stop else { return Ok(ExitCode::SUCCESS) };
    // The core names the memory budget as the library's option: here it is a flag.
    let mut m = e.to_string().replace("max_memory_mb", "--max-memory-mb");
    if default_memory && matches!(e, delmesh::refine::MeshError::MemoryLimit { .. }) {
        m.push_str(" (the default budget is 3/4 of this machine's memory)");
    }
    match &a.out {
        Some(path) => eprintln!("delmesh: {m}; the partial mesh was written to {path}"),
        None => eprintln!("delmesh: {m}"),
    }
    Ok(ExitCode::from(3))
}

use delmesh::pipeline::Stop;
use delmesh::warning::WarningKind;

/// Reads the input files of a `mesh` command and builds its domain (printing the builder's
/// warnings), with the features to protect: `--polylines` and those `--features` detects.
fn mesh_domain(a: &MeshArgs) -> Result<Domain, UsageError> {
    use delmesh::input::{build_domain, Caller, DomainSpec, ImageInput, SurfaceInput, SurfaceSource};
    // Files are read before the clock starts: reading input is not part of any phase.
    let read = read_input;
    let mut surfaces_bytes = Vec::new();
    for spec in &a.inputs {
        let (path, labels) = parse_input_spec(spec)?;
        if labels.is_none() && a.inputs.len() > 1 {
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
    let image_bytes = match &a.image {
        Some(p) => Some((p.clone(), read(p)?)),
        None => None,
    };
    if a.features.is_some() && a.inputs.is_empty() {
        return Err(UsageError(
            "--features detects the creases of --input surfaces; for an implicit or image domain \
             give the curves to protect with --polylines FILE"
                .into(),
        ));
    }
    let user_polylines = match &a.polylines_file {
        Some(p) => {
            let text = read_input_text(p).map_err(|UsageError(m)| UsageError(format!("--polylines {m}")))?;
            let budget = a.max_memory_mb.or_else(|| delmesh::sys::memory_bytes().map(|b| 0.75 * b / 1048576.0));
            Some(delmesh::io::readers::polylines::read_polylines_within(&text, budget).map_err(|e| UsageError(format!("{p}: {e}")))?)
        }
        None => None,
    };
    // (Face borders are features too: known once the input is read.)
    let edge_flags = a.edge_size.is_some() || a.edge_distance.is_some() || a.edge_min_size.is_some();
    if edge_flags && a.features.is_none() && user_polylines.is_none() && a.inputs.is_empty() {
        return Err(UsageError("--edge-size, --edge-distance and --edge-min-size apply to --features or --polylines".into()));
    }
    let mut graph: Option<delmesh::domain::features::FeatureGraph> = match &user_polylines {
        Some(p) => Some(
            delmesh::domain::features::FeatureGraph::from_polylines(p)
                .map_err(|e| UsageError(format!("{}: {e}", a.polylines_file.as_deref().unwrap_or(""))))?,
        ),
        None => None,
    };
    let spec = if let Some(name) = &a.implicit {
        DomainSpec::Implicit { name: name.clone() }
    } else if let Some((path, bytes)) = image_bytes {
        let mode = image_mode(a)?;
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
        DomainSpec::Surfaces {
            surfaces,
            accept_defects: a.accept_defects,
            weld: a.weld,
            description: a.inputs.join(" + "),
            features: a.features,
            face_borders: !a.no_face_borders,
            patch_names: Vec::new(),
            subdomain_names: Vec::new(),
        }
    };
    let t_domain = Instant::now();
    let built = build_domain(spec, a.reb, Caller::CommandLine).map_err(|e| UsageError(e.message))?;
    for w in &built.warnings {
        eprintln!("delmesh: warning: {w}");
    }
    if let Some(detected) = built.features {
        match &mut graph {
            Some(g) => g.extend(detected),
            None => graph = Some(detected),
        }
    }
    if edge_flags && graph.is_none() {
        return Err(UsageError(
            "--edge-size, --edge-distance and --edge-min-size apply to --features, --polylines or the borders of an \
             --input with face ids"
                .into(),
        ));
    }
    Ok(Domain {
        domain: built.domain,
        warnings: built.warnings.len(),
        graph,
        seconds: t_domain.elapsed().as_secs_f64(),
        patch_names: built.patch_names,
        subdomain_names: built.subdomain_names,
    })
}

/// `--iso`, `--inside` and `--label-interpolation`: how an image is read.
fn image_mode(a: &MeshArgs) -> Result<delmesh::input::ImageMode, UsageError> {
    use delmesh::input::ImageMode;
    use delmesh::domain::image::{Inside, LabelInterpolation};
    Ok(match a.iso {
        Some(v) => {
            let side = match a.inside.as_deref() {
                None | Some("above") => Inside::Above,
                Some("below") => Inside::Below,
                Some(x) => return Err(UsageError(format!("--inside expects above or below, got '{x}'"))),
            };
            if a.interpolation.is_some() {
                return Err(UsageError("--label-interpolation applies to labeled images (without --iso)".into()));
            }
            ImageMode::Grey { iso: v, inside: side }
        }
        None => {
            if a.inside.is_some() {
                return Err(UsageError("--inside needs --iso".into()));
            }
            ImageMode::Labels(match a.interpolation.as_deref() {
                None | Some("smooth") => LabelInterpolation::Smooth,
                Some("nearest") => LabelInterpolation::Nearest,
                Some(x) => return Err(UsageError(format!("--label-interpolation expects nearest or smooth, got '{x}'"))),
            })
        }
    })
}

/// The criteria of a `mesh` command.
fn mesh_criteria(a: &MeshArgs) -> delmesh::criteria::Criteria {
    use delmesh::criteria::{Criteria, SizingField};
    Criteria {
        facet_angle: a.facet_angle,
        facet_size: a.facet_size.map(SizingField::Constant),
        facet_distance: a.facet_distance.map(SizingField::Constant),
        cell_radius_edge_ratio: a.rer,
        cell_size: a.cell_size.map(SizingField::Constant),
        edge_size: a.edge_size.map(|e| {
            if a.edge_size_polylines.is_empty() {
                SizingField::Constant(e)
            } else {
                // Per polyline: the labels of the field are polyline ids.
                SizingField::PerSubdomain { values: a.edge_size_polylines.clone(), default: e }
            }
        }),
        edge_distance: a.edge_distance.map(SizingField::Constant),
        edge_min_size: a.edge_min_size,
        facet_min_size: a.facet_min_size,
        cell_min_size: a.cell_min_size,
    }
}

/// The command line's observer: warnings on stderr as they come, and a progress bar when
/// stderr is a terminal.
struct CliObserver {
    bar: bool,
    last_bar: Instant,
}

impl delmesh::pipeline::Observer for CliObserver {
    fn warning(&mut self, w: &delmesh::warning::Warning) {
        if self.bar {
            eprint!("\r\x1b[2K");
        }
        eprintln!("delmesh: warning: {w}");
    }

    fn progress(&mut self, p: &delmesh::pipeline::Progress) {
        if !self.bar || self.last_bar.elapsed().as_secs_f64() <= 0.1 {
            return;
        }
        self.last_bar = Instant::now();
        match &p.optimize {
            Some(o) => {
                if let Some(s) = o.stage {
                    eprint!("\r\x1b[2K[{}] stage {}/{}, {} moves", s.name(), o.stage_index + 1, o.stages, o.moves);
                }
            }
            None => {
                let r = &p.refine;
                eprint!(
                    "\r\x1b[2K[{}] {} vertices, {} facets, {} cells, queues {}/{}",
                    r.phase.name(),
                    r.vertices,
                    r.facets,
                    r.cells,
                    r.queue_facets,
                    r.queue_cells
                );
            }
        }
    }
}

/// Runs the pipeline to its end (a budget stop included), with the warnings and the progress
/// bar on stderr; a failure is printed and is exit code 2.
fn run_pipeline(pipeline: &mut delmesh::pipeline::Pipeline) -> Result<(), ExitCode> {
    use delmesh::pipeline::StageKind;
    use std::io::IsTerminal;
    let bar = std::io::stderr().is_terminal();
    pipeline.set_observer(Box::new(CliObserver { bar, last_bar: Instant::now() }));
    let mut budget = 256;
    loop {
        match pipeline.step(budget) {
            Ok(p) if p.done => break,
            Ok(p) => budget = if p.stage == StageKind::Optimize { 64 } else { 256 },
            Err(e) => {
                if bar {
                    eprintln!();
                }
                eprintln!("delmesh: error: {e}");
                return Err(ExitCode::from(2));
            }
        }
    }
    if bar {
        eprint!("\r\x1b[2K");
    }
    Ok(())
}

/// What a finished `mesh` command writes: the `--out` file and the `--stats` line.
struct Report {
    domain_s: f64,
    /// Every warning's kind, in order (the domain builder's, the ignored options', the
    /// pipeline's).
    warning_kinds: Vec<WarningKind>,
    stats: bool,
    msh_binary: bool,
    patch_names: delmesh::model::PatchNames,
    subdomain_names: delmesh::model::PatchNames,
}

impl Report {
    /// Writes the mesh to `out` and prints the statistics (--stats: extract_s and write_s
    /// time the extraction and the writing). The complex is freed once the mesh is
    /// extracted: the statistics then come from the mesh, the same numbers.
    fn write(self, pipeline: &mut delmesh::pipeline::Pipeline, out: Option<OutFile>) -> Result<(), UsageError> {
        use delmesh::io::{medit, msh, off, vtu};
        use delmesh::mesh::Mesh;
        let complex = pipeline.take_complex();
        let mut fc = pipeline.feature_counts();
        let fixed_slivers = if self.stats { complex.as_ref().map_or(0, delmesh::optimize::quality::complex_fixed_slivers) } else { 0 };
        let mut output_s = None;
        let mut summary = None;
        let mut patch_stats = None;
        let mut order2_stats = String::new();
        if let Some(o) = out {
            let t0 = Instant::now();
            // With --order 2 the elevation stage extracted the mesh (its nodes number after
            // the mesh's vertices): that one is written.
            let elevated = pipeline.order2().cloned();
            let mut mesh = match &elevated {
                Some(_) => pipeline.take_mesh(),
                None => complex.as_ref().map(Mesh::from_complex).unwrap_or_default(),
            };
            drop(complex);
            (mesh.patch_names, mesh.subdomain_names) = (self.patch_names.clone(), self.subdomain_names.clone());
            patch_stats = self.stats.then(|| mesh.patch_stats());
            let t1 = Instant::now();
            let path = o.path.clone();
            let binary = self.msh_binary;
            o.write(|w| {
                if let Some(q) = &elevated {
                    if path.ends_with(".mesh") {
                        medit::write_medit_order2(w, &mesh, q)
                    } else if path.ends_with(".vtu") {
                        vtu::write_vtu_order2(w, &mesh, q)
                    } else {
                        msh::write_msh_order2(w, &mesh, q, binary)
                    }
                } else if path.ends_with(".mesh") {
                    medit::write_medit(w, &mesh)
                } else if path.ends_with(".vtu") {
                    vtu::write_vtu(w, &mesh)
                } else if path.ends_with(".off") {
                    off::write_off(w, &mesh)
                } else if path.ends_with(".msh") {
                    msh::write_msh(w, &mesh, binary)
                } else {
                    off::write_stl(w, &mesh)
                }
            })?;
            output_s = Some(((t1 - t0).as_secs_f64(), t1.elapsed().as_secs_f64()));
            if let Some(q) = &elevated {
                order2_stats = format!(
                    ",\"order\":2,\"edge_nodes\":{},\"straight_edges\":{},\"elevate_s\":{:.6}",
                    q.num_edge_nodes(),
                    q.straight_edges,
                    pipeline.elevate_seconds()
                );
            }
            if self.stats {
                summary = Some((mesh.num_vertices(), mesh.num_triangles(), mesh.num_tetrahedra(), mesh.subdomains().len(), mesh.quality()));
                fc.corners = mesh.num_corners();
                fc.feature_edges = mesh.num_feature_edges();
            }
        } else if self.stats {
            patch_stats = complex.as_ref().map(|c| Mesh::patch_stats_of_complex(c, &self.patch_names));
            summary = Some(match &complex {
                Some(c) => Mesh::summary_of_complex(c),
                None => (0, 0, 0, 0, Mesh::default().quality()),
            });
            if let Some(cx) = &complex {
                // As Mesher::mesh_feature_counts, on the optimized complex.
                let tri = cx.triangulation();
                fc.corners = tri.vertices().filter(|v| cx.vertex_dimension(v.0) == delmesh::complex::DIM_CORNER).count();
                fc.feature_edges = cx.feature_edges_sorted().iter().filter(|((a, b), _)| cx.is_edge(*a, *b)).count();
            }
        }
        if let Some(s) = summary {
            let patches = patch_stats.as_deref().unwrap_or_default();
            println!("{}", self.stats_json(pipeline, s, fc, (output_s, &order2_stats), patches, fixed_slivers));
        }
        Ok(())
    }

    /// The `--stats` line.
    fn stats_json(
        &self,
        pipeline: &delmesh::pipeline::Pipeline,
        (nv, ntri, ntet, nsub, q): (usize, usize, usize, usize, delmesh::mesh::Quality),
        fc: delmesh::refine::FeatureCounts,
        (output_s, order2_stats): (Option<(f64, f64)>, &str),
        patch_stats: &[delmesh::mesh::PatchStats],
        fixed_slivers: u64,
    ) -> String {
        let num = |x: f64| if x.is_finite() { format!("{x:.6}") } else { "null".into() };
        let times = pipeline.phase_times();
        let domain_s = self.domain_s;
        let refine_s = times.init + times.surface + times.cell_scan + times.volume;
        let mut t = format!("\"domain\":{},\"init\":{},\"surface\":{}", num(domain_s), num(times.init), num(times.surface));
        if !pipeline.surface_only() {
            t.push_str(&format!(",\"cell_scan\":{},\"volume\":{}", num(times.cell_scan), num(times.volume)));
        }
        let optimize_s = pipeline.optimize_seconds();
        let mut stages = Vec::new();
        for st in pipeline.stage_stats() {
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
        let rss = delmesh::sys::peak_rss_mb().map(|x| format!("{x:.1}")).unwrap_or_else(|| "null".into());
        let out_t = match output_s {
            Some((extract, write)) => format!(",\"extract_s\":{},\"write_s\":{}{order2_stats}", num(extract), num(write)),
            None => String::new(),
        };
        let kinds: Vec<String> = self.warning_kinds.iter().map(|k| format!("\"{}\"", k.code())).collect();
        format!(
            "{{\"vertices\":{},\"boundary_facets\":{},\"cells\":{},\"subdomains\":{},\"time_s\":{{{t}}},\
             \"refine_s\":{},\"optimize_s\":{},\"total_s\":{},\"vertices_per_s\":{:.0},\"peak_rss_mb\":{rss},\
             \"min_dihedral_deg\":{},\"max_dihedral_deg\":{},\"dihedral_lt_5\":{},\"dihedral_lt_10\":{},\
             \"min_facet_angle_deg\":{},\"corners\":{},\"feature_edges\":{},\"polylines\":{},\"complete\":{},\
             \"volume_mismatch\":{},\"warnings\":{},\"warning_kinds\":[{}]{out_t},\"patches\":{},\"delaunay\":{},\"fixed_slivers\":{},\"stages\":[{}]}}",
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
            pipeline.stopped().is_none(),
            self.warning_kinds.contains(&WarningKind::VolumeMismatch),
            self.warning_kinds.len(),
            kinds.join(","),
            delmesh::mesh::patch_stats_json(patch_stats),
            pipeline.is_delaunay(),
            fixed_slivers,
            stages.join(","),
        )
    }
}
