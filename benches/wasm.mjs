// The wasm side of the benchmarks: takes the native CLI's arguments (`mesh --implicit NAME
// --facet-size ... --stats`, or `delaunay --random N [--incremental] [--weights] --stats`),
// runs the same work with the WebAssembly build in this Node process (the low-level binding,
// no worker, one large step at a time, so the time is the core's), and prints the same
// one-line JSON as `delmesh ... --stats` (peak_rss_mb: the process's peak RSS).
//
// Extra: `mesh --js-batch sphere` meshes the unit sphere through a JavaScript `batch` oracle
// (the same function as the built-in sphere) to measure the cost of calling back into JS.
import { readFile } from 'node:fs/promises';
import init, { Mesher, triangulateRandom } from '../pkg/delmesh.js';

await init({ module_or_path: await readFile(new URL('../pkg/delmesh_bg.wasm', import.meta.url)) });

// The JavaScript oracle of `--js-batch sphere`: the unit sphere, as the built-in one.
const sphereBatch = (p, out) => {
  for (let i = 0; i < out.length; i++) {
    const x = p[3 * i], y = p[3 * i + 1], z = p[3 * i + 2];
    out[i] = x * x + y * y + z * z - 1;
  }
};

// Warm-up: V8 first runs wasm with its baseline compiler and tiers hot functions up to its
// optimizing compiler in the background. A mesh and a triangulation first measure the
// steady state (the state of a page that meshes more than once). The warm-up mesh is the
// torus at size 0.06 (~12k vertices, ~0.1 s; not a benchmark case): after a smaller one
// (size 0.15, ~0.01 s) the first large mesh of a process was still 8% slower than a second
// one (median of 6 processes, sphere_s0.025), after this one 2%. The JavaScript oracle is
// warmed up the same way: its optimized code comes from a background thread, which on a busy
// 2-core machine can arrive late (runs were bimodal, 0.29 or 0.43 s, without it).
// `--no-warmup` skips it.
if (!process.argv.includes('--no-warmup')) {
  const coarse = { facetAngle: 30, facetSize: 0.06, facetDistance: 0.02, cellRadiusEdgeRatio: 2, cellSize: 0.06 };
  const domains = [{ implicit: 'torus' }];
  if (process.argv.includes('--js-batch')) domains.push({ batch: sphereBatch, boundingRadius: 2 });
  for (const domain of domains) {
    const w = new Mesher({ domain, criteria: coarse });
    let q;
    do { q = w.step(1 << 20); } while (!q.done);
    w.free();
  }
  triangulateRandom(20000, false, false, 1);
}

const args = process.argv.slice(2).filter((a) => a !== '--no-warmup');
const cmd = args.shift();
const val = (name) => {
  const i = args.indexOf(name);
  return i >= 0 ? args[i + 1] : undefined;
};
const num = (name) => (val(name) === undefined ? undefined : Number(val(name)));
const peakMb = () => process.resourceUsage().maxRSS / 1024;

if (cmd === 'delaunay') {
  const n = num('--random');
  if (!n) throw new Error('wasm.mjs delaunay needs --random N');
  const r = triangulateRandom(n, args.includes('--incremental'), args.includes('--weights'), num('--seed') ?? 0);
  console.log(JSON.stringify({
    points: r.points, vertices: r.vertices, cells: r.cells, hidden: r.hidden, duplicates: r.duplicates,
    seconds: r.seconds, points_per_s: Math.round(r.pointsPerS), peak_rss_mb: +peakMb().toFixed(1),
    wasm_memory_mb: r.wasmMemoryMb,
  }));
} else if (cmd === 'mesh') {
  const criteria = {};
  for (const [flag, key] of [['--facet-angle', 'facetAngle'], ['--facet-size', 'facetSize'],
    ['--facet-distance', 'facetDistance'], ['--cell-radius-edge-ratio', 'cellRadiusEdgeRatio'],
    ['--cell-size', 'cellSize'], ['--edge-size', 'edgeSize']]) {
    if (val(flag) !== undefined) criteria[key] = num(flag);
  }
  let domain;
  if (val('--js-batch') === 'sphere') {
    domain = { batch: sphereBatch, boundingRadius: 2 };
  } else if (val('--input') !== undefined) {
    const path = val('--input');
    domain = { surface: await readFile(path), name: path };
  } else if (val('--image') !== undefined) {
    const path = val('--image');
    domain = { image: await readFile(path), name: path };
    if (val('--iso') !== undefined) domain.iso = num('--iso');
  } else {
    domain = { implicit: val('--implicit') };
  }
  const options = { domain, criteria, seed: num('--seed') ?? 0, surfaceOnly: args.includes('--surface-only') };
  if (val('--max-memory-mb') !== undefined) options.maxMemoryMb = num('--max-memory-mb');
  const fi = args.indexOf('--features');
  if (fi >= 0) {
    const a = Number(args[fi + 1]);
    options.features = Number.isFinite(a) && !String(args[fi + 1]).startsWith('--') ? { angle: a } : true;
  }
  // The optimization stages, as the CLI's flags (default: perturb and exude).
  options.optimize = {
    lloyd: args.includes('--lloyd'),
    odt: args.includes('--odt'),
    perturb: !args.includes('--no-perturb'),
    exude: !args.includes('--no-exude'),
  };
  const m = new Mesher(options);
  let p;
  do { p = m.step(1 << 20); } while (!p.done);
  const s = m.stats();
  const t = s.timeS;
  const time_s = { domain: t.domain, init: t.init, surface: t.surface };
  if (t.cellScan !== undefined) { time_s.cell_scan = t.cellScan; time_s.volume = t.volume; }
  console.log(JSON.stringify({
    vertices: s.vertices, boundary_facets: s.boundaryFacets, cells: s.cells, subdomains: s.subdomains,
    time_s, refine_s: s.refineS, optimize_s: s.optimizeS, total_s: s.totalS, vertices_per_s: Math.round(s.verticesPerS),
    peak_rss_mb: +peakMb().toFixed(1), wasm_memory_mb: s.wasmMemoryMb,
    min_dihedral_deg: s.minDihedralDeg, max_dihedral_deg: s.maxDihedralDeg, dihedral_lt_5: s.dihedralLt5,
    dihedral_lt_10: s.dihedralLt10, min_facet_angle_deg: s.minFacetAngleDeg, corners: s.corners,
    feature_edges: s.featureEdges, polylines: s.polylines, complete: s.complete,
    ...(p.budgetExceeded ? { budget_exceeded: p.budgetExceeded } : {}),
  }));
  m.free();
} else {
  throw new Error(`wasm.mjs: unknown command ${cmd} (mesh or delaunay)`);
}
