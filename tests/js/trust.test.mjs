// Trustworthy features and phases through the package (issue 23): duplicated, reversed,
// overlapping and over-sampled polylines are merged or refused with a message naming them,
// and the protection of sharp features stops at timeLimit and maxMemoryMb, in thread and in
// the worker.

import test from 'node:test';
import assert from 'node:assert/strict';
import { mesh, DelmeshError } from '../../js/index.js';
import { COARSE, rejection } from './helpers.mjs';

const CURVE = [-0.3, 0, 0, 0, 0, 0, 0.3, 0.1, 0];
const REVERSED = [0.3, 0.1, 0, 0, 0, 0, -0.3, 0, 0];

/** A closed box [0, 1]^3 as OFF bytes. */
function boxOff() {
  const quads = [[0, 2, 3, 1], [4, 5, 7, 6], [0, 1, 5, 4], [2, 6, 7, 3], [0, 4, 6, 2], [1, 3, 7, 5]];
  const v = [];
  for (let i = 0; i < 8; i++) v.push([i & 1 ? 1 : 0, i & 2 ? 1 : 0, i & 4 ? 1 : 0]);
  const text = `OFF\n8 6 0\n` + v.map((p) => p.join(' ')).join('\n') + '\n' + quads.map((q) => `4 ${q.join(' ')}`).join('\n') + '\n';
  return new TextEncoder().encode(text);
}

for (const worker of [false, true]) {
  const where = worker ? ' (worker)' : '';

  test(`a duplicated polyline is merged and said${where}`, async () => {
    const r = await mesh({ domain: { implicit: 'sphere' }, criteria: COARSE, features: { polylines: [CURVE, CURVE] }, timeLimit: 60, optimize: { perturb: false, exude: false } }, { worker });
    assert.ok(r.warnings.some((w) => /given more than once and were merged/.test(w) && /polyline 2/.test(w)), JSON.stringify(r.warnings));
    assert.equal(new Set(r.edgeLabels).size, 1, 'the two copies are one curve');
  });

  test(`a polyline and its reverse are one curve${where}`, async () => {
    const r = await mesh({ domain: { implicit: 'sphere' }, criteria: COARSE, features: { polylines: [CURVE, REVERSED] }, timeLimit: 60, optimize: { perturb: false, exude: false } }, { worker });
    assert.ok(r.warnings.some((w) => /reversed/.test(w)), JSON.stringify(r.warnings));
  });

  test(`overlapping polylines are refused naming them${where}`, async () => {
    const e = await rejection(mesh({ domain: { implicit: 'sphere' }, criteria: COARSE, features: { polylines: [CURVE, [-0.3, 0, 0, -0.1, 0, 0]] } }, { worker }));
    assert.ok(e instanceof DelmeshError, String(e));
    assert.match(e.message, /polylines 1 and 2 overlap/);
  });

  test(`a polyline sampled every 1e-6 beside an ordinary one meshes${where}`, async () => {
    const dense = [];
    for (let i = 0; i <= 1000; i++) dense.push(0.2 + i * 1e-6, 0.1 + 1e-7 * Math.sin(i), 0);
    const r = await mesh({ domain: { implicit: 'sphere' }, criteria: COARSE, features: { polylines: [dense, [-0.3, -0.3, 0, 0.3, -0.3, 0]] }, maxMemoryMb: 500, timeLimit: 5, optimize: { perturb: false, exude: false } }, { worker });
    assert.ok(r.tetrahedra.length > 0);
  });

  test(`protection stops at the memory budget before allocating${where}`, async () => {
    const e = await rejection(mesh({ domain: { surface: boxOff(), name: 'box.off' }, features: true, criteria: { facetSize: 0.05, edgeSize: 1e-5 }, maxMemoryMb: 200 }, { worker }));
    assert.match(e.message, /memory budget/);
  });
}

test('protection stops at timeLimit (in the init phase)', async () => {
  // Some 600k protecting balls on a unit box: their placement and triangulation took far
  // longer than the limit, which was checked only after them.
  const phases = [];
  const e = await rejection(mesh({ domain: { surface: boxOff(), name: 'box.off' }, features: true, criteria: { facetSize: 0.05, edgeSize: 1e-5 }, timeLimit: 1 }, { onProgress: (p) => phases.push(p.phase) }));
  assert.match(e.message, /time limit/);
  assert.ok(!phases.includes('surface'), `stopped after the init phase: ${phases}`);
});
