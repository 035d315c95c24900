// Every option the package reads, typed: compiled with `tsc --strict` against the installed
// package by tests/js/pack.test.mjs (with the README's TypeScript examples). Not run.
import {
  mesh,
  createMesher,
  version,
  implicitShapes,
  DelmeshError,
  BudgetExceededError,
  MeshResult,
  ERROR_CODES,
  DomainHandle,
} from 'delmesh';
import type {
  Criteria,
  Domain,
  ErrorCode,
  MeshCallbacks,
  MeshOptions,
  Progress,
  Size,
  Snapshot,
  SurfaceGeometry,
  SurfaceGroup,
  SurfaceOptions,
  SizingFailureDetails,
} from 'delmesh';
import * as low from 'delmesh/wasm';

declare const bytes: Uint8Array;
declare const buffer: ArrayBuffer;
declare const positions32: Float32Array;

const sizes: Size[] = [
  0.05,
  { default: 0.05 },
  { default: 0.05, bySubdomain: { '2': 0.02 } },
  (x: number, y: number, z: number) => 0.02 + 0.01 * Math.hypot(x, y, z),
  { batch: (points: Float64Array, out: Float64Array) => out.fill(points.length > 0 ? 0.05 : 0.1) },
  { batch: (points: Float64Array) => Array.from({ length: points.length / 3 }, () => 0.05) },
];
const criteria: Criteria = {
  facetAngle: 30,
  facetSize: sizes[3],
  facetDistance: sizes[1],
  cellRadiusEdgeRatio: 2,
  cellSize: sizes[4],
};

const domains: Domain[] = [
  { implicit: 'sphere' },
  { function: (x, y, z) => x * x + y * y + z * z - 1, boundingRadius: 2, center: [0, 0, 0], name: 'the unit sphere' },
  { batch: (p, out) => out.fill(p[0]), boundingRadius: 2 },
  { label: (x) => (x < 0 ? 1 : 2), boundingRadius: 2 },
  { labelBatch: (_p, out) => out.fill(1), boundingRadius: 2 },
  { source: 'return x*x + y*y + z*z - 1', boundingRadius: 2, center: [0, 0, 0] },
  { module: './f.js' },
  { module: new URL('./f.js', 'https://example.invalid/'), boundingRadius: 1 },
  {
    oracle: {
      bbox: () => [-1, -1, -1, 1, 1, 1],
      isInDomainBatch: (_p, out) => out.fill(1),
      intersectSegment: (ax, ay, az) => ({ point: [ax, ay, az], sides: [1, 0], patch: 3 }),
      initialPoints: () => [[1, 0, 0]],
      bipolar: false,
    },
  },
  { surface: bytes, format: 'off', name: 'part.off', acceptDefects: true, weld: 1e-6 },
  { surface: buffer },
  { surface: { positions: positions32, indices: new Uint32Array([0, 1, 2]), patches: [7] }, name: 'from three.js' },
  { surface: { positions: [0, 0, 0, 1, 0, 0, 0, 1, 0], indices: [0, 1, 2] } },
  { image: bytes, format: 'inr', name: 'liver.inr.gz', labelInterpolation: 'nearest' },
  { image: bytes, iso: 0.5, inside: 'below' },
];

const options: MeshOptions = {
  domain: domains[0],
  criteria,
  seed: 3,
  surfaceOnly: false,
  maxVertices: 100000,
  timeLimit: 10,
  maxMemoryMb: 2000,
  relativeErrorBound: 1e-3,
};

async function main(): Promise<void> {
  const ac = new AbortController();
  const callbacks: MeshCallbacks = {
    onProgress: (p: Progress) => console.log(p.phase, p.vertices, p.facets, p.cells, p.queueFacets, p.queueCells, p.elapsedS, p.done),
    onWarning: (m: string) => console.warn(m),
    onSnapshot: (s: Snapshot) => console.log(s.phase, s.vertices, s.positions.length, s.tetrahedra, s.tetrahedronLabels, s.triangles, s.triangleSubdomains, s.triangleLabels),
    snapshotEveryMs: 500,
    signal: ac.signal,
    worker: true,
    transfer: true,
    abortGraceMs: 500,
  };
  try {
    const r: MeshResult = await mesh(options, callbacks);
    const blob = new Blob([r.toMedit(), r.toVtu(), r.toOff(), r.toStl()]);
    const f32: Float32Array<ArrayBuffer> = r.positionsF32();
    const surfOptions: SurfaceOptions = { subdomain: 1, groupBy: 'subdomains', normals: true, compact: true };
    const g: SurfaceGeometry = r.surface(surfOptions);
    const groups: SurfaceGroup[] = g.groups;
    const pair: [number, number] | undefined = groups[0].subdomains;
    const n: Float32Array | undefined = g.normals;
    const again = new MeshResult({ ...r, stats: r.stats, warnings: r.warnings });
    console.log(blob.size, f32, g.positions, g.indices, g.vertexIds, g.triangleIds, pair, n, again.surface().groups.length);
    const s = r.stats;
    console.log(s.vertices, s.boundaryFacets, s.cells, s.subdomains, s.timeS.domain, s.refineS, s.totalS, s.verticesPerS,
      s.minDihedralDeg, s.maxDihedralDeg, s.dihedralLt5, s.dihedralLt10, s.minFacetAngleDeg, s.dihedralHistogram, s.wasmMemoryMb, s.complete, s.volumeMismatch,
      r.vertexDimensions, r.tetrahedronLabels, r.triangleLabels, r.triangleSubdomains, r.warnings);
  } catch (e) {
    if (e instanceof BudgetExceededError) {
      const code: 'BUDGET_EXCEEDED' = e.code;
      console.log(code, e.result.stats.complete);
    } else if (e instanceof DelmeshError) {
      const code: ErrorCode = e.code;
      if (code === 'CALLBACK_FAILED' && e.details && 'point' in e.details) {
        const d = e.details as SizingFailureDetails;
        console.log(d.criterion, d.point[0], d.value);
      }
    } else if (e instanceof DOMException && e.name === 'AbortError') {
      console.log('cancelled');
    }
  }
  const m = createMesher({ abortGraceMs: 300 });
  await m.mesh({ domain: { implicit: 'torus' } }, { onProgress: () => {}, worker: true, transfer: false });
  // Sizing as code runs in the worker; a loaded domain is meshed again without rebuilding it.
  const coded: Size[] = [{ source: 'return 0.05 + 0.05 * x * x' }, { module: true }, { module: './sizing.js', export: 'fine' }, { module: new URL('https://example.invalid/s.js') }];
  const handle: DomainHandle = await m.load({ surface: bytes, name: 'part.off' }, { features: { angle: 50 }, relativeErrorBound: 1e-4 });
  const again = await m.mesh({ domain: handle, criteria: { facetSize: coded[0], cellSize: coded[2] } });
  console.log(handle.id, handle.timeS.domain, handle.warnings.length, handle.polylines, handle.disposed, again.stats.timeS.domain);
  // Second-order elements: the edge nodes, 10-node tetrahedra and 6-node triangles.
  const q: MeshResult = await m.mesh({ domain: { implicit: 'sphere' }, order: 2 });
  const order: 1 | 2 = q.order;
  const nodes: Float64Array<ArrayBuffer> = q.edgeNodes;
  const t10: Uint32Array<ArrayBuffer> = q.tetrahedra10;
  const t6: Uint32Array<ArrayBuffer> = q.triangles6;
  const l3: Uint32Array<ArrayBuffer> = q.lines3;
  console.log(order, nodes.length, t10.length, t6.length, l3.length, q.stats.order, q.stats.straightEdges, q.stats.edgeNodes, q.stats.timeS.elevate, q.toMsh());
  handle.dispose();
  m.terminate();
  console.log(await version(), await implicitShapes(), ERROR_CODES.length);

  // The low-level binding (delmesh/wasm) type-checks too, Symbol.dispose included.
  const lm: low.Mesher = new low.Mesher({ domain: { implicit: 'sphere' } });
  lm.free();

  // @ts-expect-error: inside applies to grey-level images (with iso)
  const bad1: Domain = { image: bytes, inside: 'above' };
  // @ts-expect-error: labelInterpolation does not go with iso
  const bad2: Domain = { image: bytes, iso: 1, labelInterpolation: 'nearest' };
  // @ts-expect-error: a sizing function takes numbers and returns a number
  const bad3: Size = (x: string) => x;
  // @ts-expect-error: transfer is a boolean
  const bad4: MeshCallbacks = { transfer: 'yes' };
  // @ts-expect-error: groupBy is 'patch' or 'subdomains'
  const bad5: SurfaceOptions = { groupBy: 'material' };
  // @ts-expect-error: not an error code
  const bad6: ErrorCode = 'OOPS';
  // @ts-expect-error: a sizing source is text
  const bad7: Size = { source: 3 };
  // @ts-expect-error: load takes the domain's options only (criteria go to mesh)
  await m.load({ implicit: 'sphere' }, { criteria: {} });
  console.log(bad1, bad2, bad3, bad4, bad5, bad6, bad7);
}

void main();
