// Sizing functions in the worker: `{ source }` bodies and exports of a module (the domain's,
// `{ module: true }`, or another, `{ module: url }`) run inside the worker and give the mesh
// that the same fields give in native Rust (examples/sizing_field.rs), byte for byte. A plain
// function given to a worker mesher is still refused, naming these two forms.

import test from 'node:test';
import assert from 'node:assert/strict';
import { spawnSync } from 'node:child_process';
import { readFileSync } from 'node:fs';
import { join } from 'node:path';
import { mesh, createMesher } from '../../js/index.js';
import { COARSE, ROOT, rejection, sameArrays, tempDir, writeModule } from './helpers.mjs';

const dir = tempDir();

// The fields of examples/sizing_field.rs, with the same operations in the same order. The
// sources refuse to run in this (the main) thread: the mesh proves they ran in the worker.
globalThis.__delmeshMainThread = true;
const guard = 'if (globalThis.__delmeshMainThread) throw new Error("ran in the main thread");';
const base = { facetAngle: 30, facetDistance: 0.02, cellRadiusEdgeRatio: 2 };

function native() {
  const out = join(dir, 'native.mesh');
  const r = spawnSync('cargo', ['run', '--release', '--quiet', '--example', 'sizing_field', '--', out], { cwd: ROOT, encoding: 'utf8' });
  assert.equal(r.status, 0, `cargo run --example sizing_field: ${r.stderr}`);
  return readFileSync(out);
}

// facetSize per point, cellSize as a batch export (cellSizeBatch): both forms of an export.
const SIZING_MODULE = `import { isMainThread } from 'node:worker_threads';
export function facetSize(x, y, z) {
  if (isMainThread) throw new Error('ran in the main thread');
  return 0.05 + 0.05 * x * x;
}
export function cellSizeBatch(p, out) {
  if (isMainThread) throw new Error('ran in the main thread');
  for (let i = 0; i < out.length; i++) out[i] = 0.04 + 0.06 * Math.abs(p[3 * i + 2]);
}
`;

test('a worker mesher with { source } sizing and with a sizing module gives the native mesh of the same fields (byte for byte)', async () => {
  const theirs = native();
  const url = writeModule(dir, 'sizing.mjs', SIZING_MODULE);
  const m = createMesher();
  try {
    const bySource = await m.mesh({
      domain: { implicit: 'sphere' },
      criteria: {
        ...base,
        facetSize: { source: `${guard} return 0.05 + 0.05 * x * x` },
        cellSize: { source: `${guard} return 0.04 + 0.06 * Math.abs(z)` },
      },
    });
    assert.ok(bySource.stats.vertices > 5000, `${bySource.stats.vertices} vertices`);
    const a = Buffer.from(bySource.toMedit());
    assert.ok(a.equals(theirs), `source: wasm ${a.length} bytes vs native ${theirs.length} bytes`);
    const byModule = await m.mesh({ domain: { implicit: 'sphere' }, criteria: { ...base, facetSize: { module: url }, cellSize: { module: url } } });
    const b = Buffer.from(byModule.toMedit());
    assert.ok(b.equals(theirs), `module: wasm ${b.length} bytes vs native ${theirs.length} bytes`);
  } finally {
    m.terminate();
  }
});

test("{ module: true } takes the domain module's export; export: picks another; the in-thread mesh is the same", async () => {
  const url = writeModule(
    dir,
    'ellipsoid_sized.mjs',
    'export const boundingRadius = 2;\n' +
      'export function f(x, y, z) { return x * x / 1.5 + y * y + z * z - 1; }\n' +
      'export function cellSize(x, y, z) { return 0.08 + 0.1 * Math.abs(x); }\n' +
      'export const coarse = { batch(p, out) { for (let i = 0; i < out.length; i++) out[i] = 0.12 + 0.02 * p[3 * i]; } };\n',
  );
  const criteria = { ...COARSE, cellSize: { module: true }, facetSize: { module: true, export: 'coarse' } };
  const inWorker = await mesh({ domain: { module: url }, criteria }, { worker: true });
  const inThread = await mesh({ domain: { module: url }, criteria }, { worker: false });
  sameArrays(assert, inWorker, inThread);
  // The same fields as plain functions, in this thread.
  const plain = await mesh({
    domain: { module: url },
    criteria: {
      ...COARSE,
      cellSize: (x) => 0.08 + 0.1 * Math.abs(x),
      facetSize: { batch: (p, out) => { for (let i = 0; i < out.length; i++) out[i] = 0.12 + 0.02 * p[3 * i]; } },
    },
  });
  sameArrays(assert, inWorker, plain);
});

test('sizing code errors: a plain function names both forms; bad sources and exports are option errors', async () => {
  const m = createMesher();
  try {
    let e = await rejection(m.mesh({ domain: { implicit: 'sphere' }, criteria: { ...COARSE, cellSize: () => 0.1 } }));
    assert.equal(e.code, 'INVALID_OPTION');
    assert.match(e.message, /criteria\.cellSize is a JavaScript function, which cannot be sent to a worker/);
    assert.match(e.message, /\{ source: 'return \.\.\.' \}/);
    assert.match(e.message, /\{ module: url \}/);
    assert.match(e.message, /worker: false/);
    e = await rejection(m.mesh({ domain: { implicit: 'sphere' }, criteria: { ...COARSE, cellSize: { source: 'return (' } } }));
    assert.equal(e.code, 'INVALID_OPTION');
    assert.match(e.message, /criteria\.cellSize\.source does not compile/);
    e = await rejection(m.mesh({ domain: { implicit: 'sphere' }, criteria: { ...COARSE, cellSize: { source: 3 } } }));
    assert.match(e.message, /criteria\.cellSize\.source must be a string/);
    e = await rejection(m.mesh({ domain: { implicit: 'sphere' }, criteria: { ...COARSE, cellSize: { source: 'return 1', batch: true } } }));
    assert.match(e.message, /unknown key criteria\.cellSize\.batch/);
    e = await rejection(m.mesh({ domain: { implicit: 'sphere' }, criteria: { ...COARSE, cellSize: { module: true } } }));
    assert.match(e.message, /\{ module: true \} takes the export cellSize of the domain's module/);
    const url = writeModule(dir, 'nosize.mjs', 'export const g = 1;');
    e = await rejection(m.mesh({ domain: { implicit: 'sphere' }, criteria: { ...COARSE, facetSize: { module: url } } }));
    assert.equal(e.code, 'INVALID_OPTION');
    assert.match(e.message, /exports no facetSize \(or facetSizeBatch\); its exports are: g/);
    // A source that throws in the worker stops the run, naming the criterion.
    e = await rejection(m.mesh({ domain: { implicit: 'sphere' }, criteria: { ...COARSE, facetSize: { source: 'throw new Error("no size")' } } }));
    assert.equal(e.code, 'CALLBACK_FAILED');
    assert.match(e.message, /criteria\.facetSize threw at .*no size/);
  } finally {
    m.terminate();
  }
});
