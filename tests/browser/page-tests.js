// Runs in Chromium against the packed package (tests/browser/pack.test.mjs serves it).
// Each check records { name, ok, detail } in window.__results.

import { mesh, createMesher, version, implicitShapes, BudgetExceededError, DelmeshError } from 'delmesh';
import { results, check, assert, rejection } from './checks.js';

const CRITERIA = { facetAngle: 30, facetSize: 0.05, facetDistance: 0.025, cellRadiusEdgeRatio: 2, cellSize: 0.05 };
const COARSE = { facetAngle: 30, facetSize: 0.1, facetDistance: 0.02, cellRadiusEdgeRatio: 2, cellSize: 0.1 };

// Count the workers started, to tell where a run happened.
let workersStarted = 0;
const NativeWorker = window.Worker;
window.Worker = class extends NativeWorker {
  constructor(...args) {
    super(...args);
    workersStarted++;
  }
};


/** Longest gap between main-thread timer ticks while `fn` runs: how responsive the page stayed. */
async function longestGap(fn) {
  let last = performance.now();
  let gap = 0;
  const id = setInterval(() => {
    const t = performance.now();
    gap = Math.max(gap, t - last);
    last = t;
  }, 5);
  try {
    const r = await fn();
    return { r, gap };
  } finally {
    clearInterval(id);
  }
}

function same(a, b) {
  for (const k of ['positions', 'tetrahedra', 'tetrahedronLabels', 'triangles', 'triangleSubdomains', 'triangleLabels', 'vertexDimensions']) {
    if (a[k].length !== b[k].length || a[k].some((x, i) => x !== b[k][i])) return false;
  }
  return true;
}

let inWorker;
await check('version and implicitShapes', async () => {
  const v = await version();
  const s = await implicitShapes();
  assert(/^\d+\.\d+\.\d+/.test(v) && s.includes('sphere'), `${v} ${s}`);
  return v;
});

await check('mesh() runs in a module worker by default, and the page stays responsive', async () => {
  const before = workersStarted;
  let progress = 0;
  const { r, gap } = await longestGap(() => mesh({ domain: { implicit: 'sphere' }, criteria: CRITERIA, seed: 0 }, { onProgress: () => progress++ }));
  assert(workersStarted === before + 1, `${workersStarted - before} workers started`);
  assert(r.stats.vertices > 10000, `${r.stats.vertices} vertices`);
  assert(r.positions instanceof Float64Array && r.tetrahedra instanceof Uint32Array && r.triangleLabels instanceof Int32Array, 'typed arrays');
  assert(progress >= 3, `${progress} progress events`);
  assert(gap < 100, `main thread blocked for ${gap.toFixed(0)} ms`);
  inWorker = r;
  return `${r.stats.vertices} vertices, longest main-thread gap ${gap.toFixed(0)} ms`;
});

await check('worker: false meshes in the page, yielding between steps', async () => {
  const before = workersStarted;
  const { r, gap } = await longestGap(() => mesh({ domain: { implicit: 'sphere' }, criteria: CRITERIA, seed: 0 }, { worker: false }));
  assert(workersStarted === before, 'no worker');
  assert(same(r, inWorker), 'the same arrays as in the worker');
  // Steps aim at 40 ms; a loaded machine may stretch one.
  assert(gap < 400, `main thread blocked for ${gap.toFixed(0)} ms`);
  return `longest gap ${gap.toFixed(0)} ms`;
});

await check('writers: .mesh, .vtu, .off, .stl bytes', async () => {
  const head = (b) => new TextDecoder().decode(b.subarray(0, 30));
  assert(head(inWorker.toMedit()).startsWith('MeshVersionFormatted 2'), 'medit');
  assert(head(inWorker.toVtu()).startsWith('<?xml'), 'vtu');
  assert(head(inWorker.toOff()).startsWith('OFF'), 'off');
  assert(inWorker.toStl().length === 84 + 50 * (inWorker.triangles.length / 3), 'stl');
  assert(inWorker.positionsF32() instanceof Float32Array, 'f32');
});

await check('a function domain runs in the page by default', async () => {
  const before = workersStarted;
  const r = await mesh({ domain: { function: (x, y, z) => x * x + y * y + z * z - 1, boundingRadius: 2 }, criteria: COARSE });
  assert(workersStarted === before, 'no worker');
  return `${r.stats.vertices} vertices`;
});

await check('source and module domains run in a worker', async () => {
  const a = await mesh({ domain: { source: 'return x*x + y*y + z*z - 1', boundingRadius: 2 }, criteria: COARSE });
  const b = await mesh({ domain: { module: './sphere-module.js' }, criteria: COARSE });
  const c = await mesh({ domain: { function: (x, y, z) => x * x + y * y + z * z - 1, boundingRadius: 2 }, criteria: COARSE });
  assert(same(a, c) && same(b, c), 'same meshes');
});

await check('worker: true with a function domain rejects', async () => {
  const e = await rejection(mesh({ domain: { function: () => 1, boundingRadius: 2 } }, { worker: true }));
  assert(/cannot be sent to a worker/.test(e.message), e.message);
});

await check('callback errors name the callback, in the page and in the worker', async () => {
  const e1 = await rejection(mesh({ domain: { function: () => { throw new Error('boom'); }, boundingRadius: 2 } }));
  assert(/`function` callback threw: boom/.test(e1.message), e1.message);
  const e2 = await rejection(mesh({ domain: { source: 'return NaN', boundingRadius: 2 } }));
  assert(/`source` function returned NaN/.test(e2.message), e2.message);
  const e3 = await rejection(mesh({ domain: { implicit: 'sphere' }, criteria: { facetSizee: 1 } }));
  assert(/unknown key criteria.facetSizee/.test(e3.message), e3.message);
  assert(e1 instanceof DelmeshError && e1.code === 'CALLBACK_FAILED', `${e1.name} ${e1.code}`);
  assert(e2 instanceof DelmeshError && e2.code === 'CALLBACK_FAILED', `${e2.name} ${e2.code}`);
  assert(e3 instanceof DelmeshError && e3.code === 'INVALID_OPTION', `${e3.name} ${e3.code}`);
});

await check('a sizing function from JavaScript (in the page) gives the mesh of its batch form', async () => {
  const f = (x, y, z) => 0.06 + 0.04 * Math.abs(x);
  const a = await mesh({ domain: { implicit: 'sphere' }, criteria: { ...COARSE, facetSize: f, cellSize: f } });
  const batch = { batch: (p, out) => { for (let i = 0; i < out.length; i++) out[i] = f(p[3 * i], p[3 * i + 1], p[3 * i + 2]); } };
  const b = await mesh({ domain: { implicit: 'sphere' }, criteria: { ...COARSE, facetSize: batch, cellSize: batch } });
  assert(same(a, b), 'same meshes');
  const e = await rejection(mesh({ domain: { implicit: 'sphere' }, criteria: { ...COARSE, cellSize: () => -1 } }));
  assert(e.code === 'CALLBACK_FAILED' && e.details.criterion === 'cellSize' && e.details.point.length === 3, e.message);
  return `${a.stats.vertices} vertices`;
});

await check('sizing as code ({ source }, a module export) runs in a worker and gives the page function\'s mesh; the page stays responsive', async () => {
  const f = (x) => 0.06 + 0.04 * Math.abs(x);
  const before = workersStarted;
  const source = 'if (typeof document !== "undefined") throw new Error("the source ran in the page"); return 0.06 + 0.04 * Math.abs(x);';
  const { r: a, gap } = await longestGap(() =>
    mesh({ domain: { implicit: 'sphere' }, criteria: { ...COARSE, facetSize: { source }, cellSize: { module: './sizing-module.js' } } }),
  );
  assert(workersStarted === before + 1, `${workersStarted - before} workers started`);
  const b = await mesh({ domain: { implicit: 'sphere' }, criteria: { ...COARSE, facetSize: f, cellSize: f } });
  assert(same(a, b), 'same meshes');
  assert(gap < 100, `main thread blocked for ${gap.toFixed(0)} ms`);
  return `${a.stats.vertices} vertices, longest main-thread gap ${gap.toFixed(0)} ms`;
});

await check('mesher.load keeps a domain in the worker: a second mesh rebuilds nothing; dispose frees it', async () => {
  const m = createMesher();
  try {
    const h = await m.load({ implicit: 'torus' });
    await m.mesh({ domain: h, criteria: COARSE });
    const b = await m.mesh({ domain: h, criteria: { ...COARSE, facetSize: 0.08 } });
    assert(b.stats.timeS.domain === 0, `timeS.domain ${b.stats.timeS.domain}`);
    assert(same(b, await mesh({ domain: { implicit: 'torus' }, criteria: { ...COARSE, facetSize: 0.08 } })), 'the plain call\'s mesh');
    h.dispose();
    const e = await rejection(m.mesh({ domain: h, criteria: COARSE }));
    assert(e.code === 'INVALID_OPTION' && /disposed/.test(e.message), e.message);
    return `${b.stats.vertices} vertices`;
  } finally {
    m.terminate();
  }
});

await check('a surface as arrays, transferred to a worker; surface() geometry', async () => {
  const src = await mesh({ domain: { implicit: 'torus' }, criteria: COARSE, surfaceOnly: true });
  const positions = src.positions.slice();
  const indices = src.triangles.slice();
  const r = await mesh({ domain: { surface: { positions, indices } }, criteria: COARSE }, { transfer: true });
  assert(positions.byteLength === 0 && indices.byteLength === 0, 'transferred');
  assert(r.stats.cells > 1000, `${r.stats.cells} tetrahedra`);
  const g = r.surface({ normals: true });
  assert(g.positions instanceof Float32Array && g.indices.length === r.triangles.length && g.normals.length === g.positions.length, 'geometry');
  return `${r.stats.cells} tetrahedra, ${g.positions.length / 3} surface vertices of ${r.positions.length / 3}`;
});

await check('budgets: BudgetExceededError with the partial mesh', async () => {
  const e = await rejection(mesh({ domain: { implicit: 'sphere' }, criteria: CRITERIA, maxVertices: 1000 }));
  assert(e instanceof BudgetExceededError && e.result.stats.vertices >= 1000, String(e));
  assert(e.result.positions.length === 3 * e.result.stats.vertices, 'partial positions');
});

await check('abort in a worker rejects with an AbortError', async () => {
  const ac = new AbortController();
  const e = await rejection(mesh({ domain: { implicit: 'sphere' }, criteria: { ...CRITERIA, facetSize: 0.03, cellSize: 0.03 } }, { signal: ac.signal, onProgress: () => ac.abort() }));
  assert(e instanceof DOMException && e.name === 'AbortError', String(e));
});

await check('abort in the page rejects with an AbortError', async () => {
  const ac = new AbortController();
  const e = await rejection(mesh({ domain: { implicit: 'sphere' }, criteria: { ...CRITERIA, facetSize: 0.03, cellSize: 0.03 } }, { worker: false, signal: ac.signal, onProgress: () => ac.abort() }));
  assert(e.name === 'AbortError', String(e));
});

await check('createMesher: an abort rejects at once; a hanging source is terminated after the grace period; the mesher recovers', async () => {
  const before = workersStarted;
  const m = createMesher({ abortGraceMs: 200 });
  try {
    const ac = new AbortController();
    setTimeout(() => ac.abort(), 200);
    const t0 = performance.now();
    const e = await rejection(m.mesh({ domain: { source: 'for (;;) {}', boundingRadius: 2 } }, { signal: ac.signal }));
    const dt = performance.now() - t0;
    assert(e.name === 'AbortError', e.message);
    assert(dt < 600, `rejected ${dt.toFixed(0)} ms after the call, the abort was at 200 ms`);
    const r = await m.mesh({ domain: { implicit: 'torus' }, criteria: COARSE });
    assert(workersStarted === before + 2, `the mesher's worker and its replacement: ${workersStarted - before} workers`);
    return `${r.stats.vertices} vertices after the restart`;
  } finally {
    m.terminate();
  }
});

await check('createMesher: a worker that panicked is replaced', async () => {
  const m = createMesher();
  try {
    const e = await rejection(m.mesh({ domain: { module: './panic-module.js', boundingRadius: 2 } }));
    assert(/internal error, the WebAssembly module trapped/.test(e.message) && /a test panic/.test(e.message), e.message);
    const r = await m.mesh({ domain: { implicit: 'sphere' }, criteria: COARSE });
    return `${r.stats.vertices} vertices after the restart`;
  } finally {
    m.terminate();
  }
});

window.__results = results;
document.getElementById('log').textContent = results.map((r) => `${r.ok ? 'ok' : 'FAIL'} ${r.name}: ${r.detail}`).join('\n');
