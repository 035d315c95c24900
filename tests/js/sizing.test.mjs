// Sizing fields from JavaScript: `facetSize`, `facetDistance`, `cellSize` as functions of the
// point, per point or in batches. The same fields written in Rust (examples/sizing_field.rs,
// run natively) give the same mesh, byte for byte; a value that is not a positive finite
// number, or a throw, stops the run with an error naming the criterion and the point.

import test from 'node:test';
import assert from 'node:assert/strict';
import { spawnSync } from 'node:child_process';
import { readFileSync } from 'node:fs';
import { join } from 'node:path';
import { mesh, DelmeshError } from '../../js/index.js';
import { COARSE, ROOT, rejection, sameArrays, tempDir } from './helpers.mjs';

const dir = tempDir();

// The fields of examples/sizing_field.rs, with the same operations in the same order.
const facetSize = (x, y, z) => 0.05 + 0.05 * x * x;
const cellSize = (x, y, z) => 0.04 + 0.06 * Math.abs(z);
const criteria = { facetAngle: 30, facetSize, facetDistance: 0.02, cellRadiusEdgeRatio: 2, cellSize };

/** A per-point field as a batch callback that writes into `out`. */
const batchOf = (f) => ({
  batch: (p, out) => {
    for (let i = 0; i < out.length; i++) out[i] = f(p[3 * i], p[3 * i + 1], p[3 * i + 2]);
  },
});

function native() {
  const out = join(dir, 'native.mesh');
  const r = spawnSync('cargo', ['run', '--release', '--quiet', '--example', 'sizing_field', '--', out], { cwd: ROOT, encoding: 'utf8' });
  assert.equal(r.status, 0, `cargo run --example sizing_field: ${r.stderr}`);
  return readFileSync(out);
}

test('JavaScript sizing functions give the mesh of the same fields in native Rust (byte for byte)', async () => {
  const r = await mesh({ domain: { implicit: 'sphere' }, criteria });
  const ours = Buffer.from(r.toMedit());
  const theirs = native();
  assert.ok(r.stats.vertices > 5000, `${r.stats.vertices} vertices`);
  assert.ok(ours.equals(theirs), `wasm ${ours.length} bytes vs native ${theirs.length} bytes`);
  // The batch form is the same field.
  const b = await mesh({ domain: { implicit: 'sphere' }, criteria: { ...criteria, facetSize: batchOf(facetSize), cellSize: batchOf(cellSize) } });
  sameArrays(assert, r, b);
});

test('a graded field grades the mesh: the cells are smaller where the size is', async () => {
  const r = await mesh({ domain: { implicit: 'sphere' }, criteria: { ...COARSE, cellSize: (x) => (x < 0 ? 0.05 : 0.2), facetSize: 0.2 } });
  let left = 0;
  let right = 0;
  for (let t = 0; t < r.tetrahedra.length; t += 4) {
    const x = r.positions[3 * r.tetrahedra[t]];
    if (x < -0.2) left++;
    else if (x > 0.2) right++;
  }
  assert.ok(left > 5 * right, `${left} tetrahedra at x < -0.2, ${right} at x > 0.2`);
});

test('a size that is not a positive finite number stops the run, naming the criterion and the point', async () => {
  for (const [bad, shown] of [[-1, /returned -1/], [0, /returned 0/], [NaN, /returned NaN/], [Infinity, /returned Infinity/], ['0.1', /returned 0\.1 .*\(a number\)/]]) {
    const e = await rejection(mesh({ domain: { implicit: 'sphere' }, criteria: { ...COARSE, cellSize: (x, y, z) => (z > 0.5 ? bad : 0.1) } }));
    assert.ok(e instanceof DelmeshError, String(e));
    assert.equal(e.code, 'CALLBACK_FAILED');
    assert.match(e.message, /criteria\.cellSize/);
    assert.match(e.message, shown);
    assert.match(e.message, /at \(-?[\d.e-]+, -?[\d.e-]+, -?[\d.e-]+\)/);
    assert.equal(e.details.criterion, 'cellSize');
    assert.equal(e.details.point.length, 3);
    assert.ok(e.details.point[2] > 0.5, `the point ${e.details.point} is where the field is bad`);
    assert.ok(!('result' in e), 'no mesh');
  }
});

test('a sizing function that throws, or a batch that returns the wrong count, stops the run', async () => {
  let e = await rejection(mesh({ domain: { implicit: 'sphere' }, criteria: { ...COARSE, facetSize: () => { throw new Error('no size here'); } } }));
  assert.equal(e.code, 'CALLBACK_FAILED');
  assert.match(e.message, /criteria\.facetSize threw at \(.*\): no size here/);
  assert.equal(e.details.criterion, 'facetSize');
  e = await rejection(mesh({ domain: { implicit: 'sphere' }, criteria: { ...COARSE, facetDistance: { batch: () => [1, 2] } } }));
  assert.equal(e.code, 'CALLBACK_FAILED');
  assert.match(e.message, /criteria\.facetDistance\.batch returned 2 values for 1 point/);
});

test('sizing functions run in the calling thread: worker: true says what to do; bad shapes are option errors', async () => {
  let e = await rejection(mesh({ domain: { implicit: 'sphere' }, criteria: { ...COARSE, cellSize: () => 0.1 } }, { worker: true }));
  assert.equal(e.code, 'INVALID_OPTION');
  assert.match(e.message, /criteria\.cellSize is a JavaScript function, which cannot be sent to a worker: .*\{ source: .*\{ module: url \}.* or pass worker: false/);
  e = await rejection(mesh({ domain: { implicit: 'sphere' }, criteria: { ...COARSE, cellSize: { batch: 3 } } }));
  assert.equal(e.code, 'INVALID_OPTION');
  assert.match(e.message, /criteria\.cellSize must be a number, .*a function \(x, y, z\) => size or \{ batch/);
});

test('edgeSize per polyline: { default, byPolyline } samples that polyline at its own size; bySubdomain is refused there', async () => {
  // The sphere's equator as a 96-gon polyline (id 1 in edgeLabels).
  const ring = [];
  for (let k = 0; k <= 96; k++) {
    const t = ((k % 96) / 96) * 2 * Math.PI;
    ring.push(Math.cos(t), Math.sin(t), 0);
  }
  const base = { facetAngle: 25, facetSize: 0.1, facetDistance: 0.01 };
  const run = (edgeSize) => mesh({ domain: { implicit: 'sphere' }, surfaceOnly: true, features: { polylines: [ring] }, criteria: { ...base, edgeSize } });
  const coarse = await run(0.1);
  const fine = await run({ default: 0.1, byPolyline: { 1: 0.03 } });
  const edges = (r) => r.featureEdges.length / 2;
  assert.equal(edges(coarse), 96, 'every bend of the 96-gon is a vertex');
  assert.ok(edges(fine) >= ((2 * Math.PI) / 0.03) * 0.95, `${edges(fine)} edges at size 0.03`);
  assert.ok(fine.edgeLabels.every((l) => l === 1));
  let e = await rejection(run({ default: 0.1, byPolyline: { 2: 0.03 } }));
  assert.match(e.message, /edge_?[sS]ize.*2.*polyline id of the features \(1 to 1/);
  e = await rejection(run({ default: 0.1, bySubdomain: { 1: 0.03 } }));
  assert.equal(e.code, 'INVALID_OPTION');
  assert.match(e.message, /unknown key criteria\.edgeSize\.bySubdomain \(known: default, byPolyline\)/);
});
