// The worker path (worker_threads in Node): same results as in-thread, arrays transferred,
// createMesher reuse, and recovery from hangs, crashes and traps.

import test from 'node:test';
import assert from 'node:assert/strict';
import { spawnSync } from 'node:child_process';
import { relative } from 'node:path';
import { fileURLToPath } from 'node:url';
import { mesh, createMesher, MeshResult } from '../../js/index.js';
import { transferListOf } from '../../js/protocol.js';
import { COARSE, REFERENCE, ROOT, checkResult, moduleUrl, rejection, sameArrays, tempDir, writeModule } from './helpers.mjs';

const dir = tempDir();

test('worker and in-thread give identical arrays, stats keys and warnings', async () => {
  const o = { domain: { implicit: 'sphere' }, criteria: REFERENCE, seed: 0 };
  const a = await mesh(o, { worker: true });
  const b = await mesh(o, { worker: false });
  assert.ok(a instanceof MeshResult);
  checkResult(assert, a);
  sameArrays(assert, a, b);
  assert.deepEqual(Object.keys(a.stats).sort(), Object.keys(b.stats).sort());
  assert.deepEqual(a.warnings, b.warnings);
  assert.ok(Buffer.from(a.toMedit()).equals(Buffer.from(b.toMedit())));
});

test('source and module domains run in the worker and match in-thread', async () => {
  const src = { source: 'return x*x/1.5 + y*y + z*z - 1', boundingRadius: 2 };
  sameArrays(assert, await mesh({ domain: src, criteria: COARSE }, { worker: true }), await mesh({ domain: src, criteria: COARSE }));
  const url = writeModule(dir, 'ellipsoid.mjs', 'export const boundingRadius = 2;\nexport function batch(p, out) {\n  for (let i = 0; i < out.length; i++) out[i] = p[3*i]**2/1.5 + p[3*i+1]**2 + p[3*i+2]**2 - 1;\n}\n');
  const viaModule = await mesh({ domain: { module: url }, criteria: COARSE }, { worker: true });
  sameArrays(assert, viaModule, await mesh({ domain: src, criteria: COARSE }));
  // A relative path is resolved against the working directory before it reaches the worker.
  const rel = './' + relative(process.cwd(), fileURLToPath(url));
  sameArrays(assert, await mesh({ domain: { module: rel }, criteria: COARSE }, { worker: true }), viaModule);
  // A label module gives several subdomains.
  const labels = writeModule(dir, 'labels.mjs', 'export function label(x, y, z) { const r = Math.hypot(x, y, z); return r < 0.5 ? 2 : r < 1 ? 1 : 0; }');
  const r = await mesh({ domain: { module: labels, boundingRadius: 1.5 }, criteria: COARSE }, { worker: true });
  assert.deepEqual([...new Set(r.tetrahedronLabels)].sort(), [1, 2]);
});

test('the transfer list holds every array buffer, and posting detaches them', async () => {
  const r = await mesh({ domain: { implicit: 'sphere' }, criteria: COARSE });
  const data = { ...r };
  const list = transferListOf(data);
  // positions, vertexDimensions, tetrahedra, tetrahedronLabels, triangles,
  // triangleSubdomains, triangleLabels, featureEdges, edgeLabels, and the second-order
  // edgeNodes, tetrahedra10, triangles6, lines3 (empty at order 1).
  assert.equal(list.length, 13);
  const { port1, port2 } = new MessageChannel();
  const received = new Promise((ok) => port2.once('message', ok));
  port1.postMessage({ data }, list);
  const got = await received;
  port1.close();
  port2.close();
  for (const k of ['positions', 'tetrahedra', 'triangles', 'triangleLabels']) {
    assert.equal(data[k].byteLength, 0, `${k} detached after the transfer`);
    assert.ok(got.data[k].length > 0);
  }
});

test('createMesher: one worker for many calls, in call order, concurrent calls queue', async () => {
  const m = createMesher();
  try {
    const order = [];
    const shapes = ['sphere', 'torus', 'heart', 'nested_spheres'];
    const results = await Promise.all(shapes.map((s) => m.mesh({ domain: { implicit: s }, criteria: COARSE }).then((r) => (order.push(s), r))));
    assert.deepEqual(order, shapes);
    for (const r of results) checkResult(assert, r);
    sameArrays(assert, results[0], await mesh({ domain: { implicit: 'sphere' }, criteria: COARSE }));
  } finally {
    m.terminate();
  }
});

test('createMesher: an abort rejects at once even when a callback hangs; the worker is terminated after the grace period, and the next call works', async () => {
  const m = createMesher({ abortGraceMs: 400 });
  try {
    const ac = new AbortController();
    let progressed = false;
    const t0 = performance.now();
    setTimeout(() => ac.abort(), 300);
    const e = await rejection(m.mesh({ domain: { source: 'for (;;) {}', boundingRadius: 2 } }, { signal: ac.signal, onProgress: () => (progressed = true) }));
    const dt = performance.now() - t0;
    assert.equal(e.name, 'AbortError');
    assert.ok(dt >= 290 && dt < 700, `rejected ${dt.toFixed(0)} ms after the call, the abort was at 300 ms`);
    assert.equal(progressed, false);
    // The next call waits for the hung worker to be terminated (400 ms after the abort).
    checkResult(assert, await m.mesh({ domain: { implicit: 'sphere' }, criteria: COARSE }));
    const dt2 = performance.now() - t0;
    assert.ok(dt2 >= 690, `the next call finished ${dt2.toFixed(0)} ms after the first started: it waited for the termination`);
  } finally {
    m.terminate();
  }
});

test('createMesher: an abort that the worker honours rejects promptly and keeps the worker', async () => {
  const m = createMesher({ abortGraceMs: 5000 });
  try {
    const ac = new AbortController();
    const t0 = performance.now();
    const e = await rejection(m.mesh({ domain: { implicit: 'sphere' }, criteria: { ...REFERENCE, facetSize: 0.03, cellSize: 0.03 } }, { signal: ac.signal, onProgress: () => ac.abort() }));
    assert.equal(e.name, 'AbortError');
    assert.doesNotMatch(e.message, /terminated/);
    assert.ok(performance.now() - t0 < 2000);
    checkResult(assert, await m.mesh({ domain: { implicit: 'torus' }, criteria: COARSE }));
  } finally {
    m.terminate();
  }
});

test('createMesher: a worker that crashes is replaced', async () => {
  const m = createMesher();
  try {
    // An exception outside any callback kills a worker_threads worker.
    const crash = moduleUrl('setTimeout(() => { throw new Error("crash outside a callback"); }, 20);\nexport const f = (x, y, z) => x*x + y*y + z*z - 1;');
    const e = await rejection(m.mesh({ domain: { module: crash, boundingRadius: 2 }, criteria: { ...REFERENCE, facetSize: 0.03, cellSize: 0.03 } }));
    assert.match(e.message, /the delmesh worker stopped unexpectedly/);
    assert.match(e.message, /crash outside a callback/);
    checkResult(assert, await m.mesh({ domain: { implicit: 'sphere' }, criteria: COARSE }));
    // process.exit in a worker ends only the worker.
    const exit = moduleUrl('export const f = (x, y, z) => { process.exit(7); };');
    const e2 = await rejection(m.mesh({ domain: { module: exit, boundingRadius: 2 } }));
    assert.match(e2.message, /exited with code 7/);
    checkResult(assert, await m.mesh({ domain: { implicit: 'sphere' }, criteria: COARSE }));
  } finally {
    m.terminate();
  }
});

test('createMesher: a worker whose wasm trapped (a panic) is replaced; the message comes from the panic hook', async () => {
  // A module domain runs inside the worker: it can replace the binding's step with one that
  // panics for real (the binding's test export), so the panic hook hands over the message.
  const glue = new URL('../../pkg/delmesh.js', import.meta.url).href;
  const url = writeModule(
    dir,
    'panic.mjs',
    `import { Mesher, __panicForTests } from ${JSON.stringify(glue)};\n` +
      'Mesher.prototype.step = function () {\n' +
      '  __panicForTests("index out of bounds (a test)");\n' +
      '};\n' +
      'export const f = (x, y, z) => x*x + y*y + z*z - 1;\n',
  );
  const m = createMesher();
  const stderr = console.error;
  try {
    const e = await rejection(m.mesh({ domain: { module: url, boundingRadius: 2 } }));
    assert.match(e.message, /internal error, the WebAssembly module trapped/);
    assert.match(e.message, /index out of bounds \(a test\)/);
    assert.match(e.message, /a new worker is started/);
    // The replacement has the original binding.
    checkResult(assert, await m.mesh({ domain: { implicit: 'sphere' }, criteria: COARSE }));
  } finally {
    console.error = stderr;
    m.terminate();
  }
});

test('terminate() rejects the running and the waiting calls; later calls reject', async () => {
  const m = createMesher();
  const fine = { domain: { implicit: 'sphere' }, criteria: { ...REFERENCE, facetSize: 0.02, cellSize: 0.02 } };
  const running = m.mesh(fine);
  const waiting = m.mesh(fine);
  await new Promise((ok) => setTimeout(ok, 300));
  m.terminate();
  assert.match((await rejection(running)).message, /terminated/);
  assert.match((await rejection(waiting)).message, /terminated/);
  assert.match((await rejection(m.mesh(fine))).message, /terminated/);
});

test('an idle mesher does not keep Node alive', () => {
  const index = new URL('../../js/index.js', import.meta.url).href;
  const script = `import { createMesher } from ${JSON.stringify(index)};
    const m = createMesher();
    const r = await m.mesh({ domain: { implicit: 'sphere' }, criteria: { facetSize: 0.2, cellSize: 0.2 } });
    console.log('vertices', r.stats.vertices);`;
  const t0 = Date.now();
  const r = spawnSync(process.execPath, ['--input-type=module', '-e', script], { cwd: ROOT, encoding: 'utf8', timeout: 20000 });
  assert.equal(r.status, 0, r.stderr);
  assert.match(r.stdout, /vertices \d+/);
  assert.ok(Date.now() - t0 < 15000);
});

test('createMesher: a call aborted while it waits for the one before rejects at once and does not run', async () => {
  const m = createMesher();
  try {
    const first = m.mesh({ domain: { implicit: 'sphere' }, criteria: REFERENCE });
    const ac = new AbortController();
    let progressed = false;
    const second = m.mesh({ domain: { implicit: 'torus' }, criteria: COARSE }, { signal: ac.signal, onProgress: () => (progressed = true) });
    const settled = { first: false };
    first.then(() => (settled.first = true), () => {});
    ac.abort();
    const e = await rejection(second);
    assert.equal(e.name, 'AbortError');
    assert.equal(settled.first, false, 'rejected before the first call ended');
    checkResult(assert, await first);
    assert.equal(progressed, false);
    checkResult(assert, await m.mesh({ domain: { implicit: 'heart' }, criteria: COARSE }));
  } finally {
    m.terminate();
  }
});
