// Mesh optimization through the JavaScript API (issue 12): `optimize: { lloyd, odt, perturb,
// exude }`, progress events naming the stage, the stages' statistics, and cancellation inside
// every stage with a valid partial result; in the calling thread and in a worker.

import test from 'node:test';
import assert from 'node:assert/strict';
import { mesh } from '../../js/index.js';
import { COARSE, checkResult, rejection, sameArrays } from './helpers.mjs';

const ALL = { lloyd: { maxIterations: 2 }, odt: { maxIterations: 2 }, perturb: true, exude: true };

/** The smallest dihedral angle of a result's tetrahedra, computed here (degrees). */
function minDihedral(r) {
  const p = (i) => [r.positions[3 * i], r.positions[3 * i + 1], r.positions[3 * i + 2]];
  const sub = (a, b) => [a[0] - b[0], a[1] - b[1], a[2] - b[2]];
  const cross = (a, b) => [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]];
  const dot = (a, b) => a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
  let min = 180;
  for (let t = 0; t < r.tetrahedra.length; t += 4) {
    const v = [0, 1, 2, 3].map((k) => p(r.tetrahedra[t + k]));
    for (const [a, b, c, d] of [[0, 1, 2, 3], [0, 2, 1, 3], [0, 3, 1, 2], [1, 2, 0, 3], [1, 3, 0, 2], [2, 3, 0, 1]]) {
      const e = sub(v[b], v[a]);
      const n1 = cross(e, sub(v[c], v[a]));
      const n2 = cross(e, sub(v[d], v[a]));
      const ang = (Math.atan2(Math.hypot(...cross(n1, n2)), dot(n1, n2)) * 180) / Math.PI;
      min = Math.min(min, ang);
    }
  }
  return min;
}

for (const worker of [false, true]) {
  const where = worker ? 'worker' : 'in-thread';

  test(`${where}: by default perturb then exude run, raise the smallest angle, and report it`, async () => {
    const stages = [];
    const r = await mesh(
      { domain: { implicit: 'sphere' }, criteria: COARSE },
      { worker, onProgress: (p) => p.stage && stages.at(-1) !== p.stage && stages.push(p.stage) },
    );
    checkResult(assert, r);
    assert.deepEqual(stages, ['perturb', 'exude']);
    const s = r.stats;
    assert.deepEqual(s.stages.map((x) => x.stage), ['perturb', 'exude']);
    for (const x of s.stages) {
      for (const k of ['seconds', 'verticesMoved', 'moves', 'minDihedralBefore', 'minDihedralAfter', 'dihedralLt10Before', 'dihedralLt10After']) {
        assert.equal(typeof x[k], 'number', `stages[].${k}`);
      }
      assert.ok(x.minDihedralAfter >= x.minDihedralBefore - 1e-9, `${x.stage} never lowers the smallest angle`);
      assert.equal(s.timeS[x.stage], x.seconds);
    }
    assert.ok(s.stages[0].verticesMoved > 0);
    assert.ok(Math.abs(s.optimizeS - s.stages.reduce((a, x) => a + x.seconds, 0)) < 1e-6);
    assert.ok(Math.abs(s.totalS - (s.timeS.domain + s.refineS + s.optimizeS)) < 1e-6);
    const measured = minDihedral(r);
    assert.ok(Math.abs(measured - s.minDihedralDeg) < 1e-6, `${measured} vs ${s.minDihedralDeg}`);
    assert.ok(Math.abs(s.stages.at(-1).minDihedralAfter - measured) < 1e-6);
    assert.ok(measured > s.stages[0].minDihedralBefore && measured > 10, `optimized to ${measured}`);
    // The histogram before optimization: as many angles, and more of them small.
    const before = s.dihedralHistogramBefore;
    assert.equal(before.length, 18);
    assert.equal(s.dihedralHistogram[0], 0);
    assert.ok(before[0] > 0, 'refinement left angles below 10 degrees');
  });

  test(`${where}: no stage, or all four, as asked`, async () => {
    const off = await mesh({ domain: { implicit: 'torus' }, criteria: COARSE, optimize: { perturb: false, exude: false } }, { worker });
    assert.deepEqual(off.stats.stages, []);
    assert.equal(off.stats.optimizeS, 0);
    const stages = [];
    const r = await mesh(
      { domain: { implicit: 'torus' }, criteria: COARSE, optimize: ALL },
      { worker, onProgress: (p) => p.stage && stages.at(-1) !== p.stage && stages.push(p.stage) },
    );
    checkResult(assert, r);
    assert.deepEqual(stages, ['lloyd', 'odt', 'perturb', 'exude']);
    assert.deepEqual(r.stats.stages.map((x) => x.stage), ['lloyd', 'odt', 'perturb', 'exude']);
    for (const x of r.stats.stages.slice(0, 2)) assert.ok(x.iterations >= 1 && x.iterations <= 2, `${x.stage}: ${x.iterations}`);
    assert.equal(r.stats.vertices, off.stats.vertices, 'optimization moves vertices, it does not add any');
  });

  test(`${where}: same options, same mesh`, async () => {
    const opts = { domain: { implicit: 'nested_spheres' }, criteria: COARSE, seed: 4, optimize: ALL };
    sameArrays(assert, await mesh(opts, { worker }), await mesh(opts, { worker }));
  });

  for (const stage of ['lloyd', 'odt', 'perturb', 'exude']) {
    test(`${where}: cancelled during ${stage}, the result is the valid mesh of that moment`, async () => {
      const ac = new AbortController();
      let at = null;
      const e = await rejection(
        mesh(
          // That stage alone, so that it has most of the work (the abort comes at its first
          // progress event, long before its end).
          {
            domain: { implicit: 'sphere' },
            criteria: COARSE,
            optimize: { perturb: false, exude: false, [stage]: stage === 'lloyd' || stage === 'odt' ? { maxIterations: 5 } : true },
          },
          {
            worker,
            signal: ac.signal,
            onProgress: (p) => {
              if (p.stage === stage && !p.done && at === null) {
                at = p;
                ac.abort();
              }
            },
          },
        ),
      );
      assert.equal(e.name, 'AbortError', e.message);
      assert.ok(at !== null, `the run reached ${stage}`);
      assert.ok(e.result, 'the partial result comes with the AbortError');
      checkResult(assert, e.result);
      assert.equal(e.result.stats.complete, true, 'refinement had finished');
      const done = e.result.stats.stages.map((x) => x.stage);
      assert.equal(done.at(-1), stage, `stages so far: ${done}`);
      assert.equal(e.result.stats.stages.at(-1).stop, 'running');
    });
  }

  test(`${where}: a cancel during refinement has no result`, async () => {
    const ac = new AbortController();
    let n = 0;
    const e = await rejection(
      mesh({ domain: { implicit: 'sphere' }, criteria: { ...COARSE, facetSize: 0.03, cellSize: 0.03 } }, { worker, signal: ac.signal, onProgress: () => ++n === 2 && ac.abort() }),
    );
    assert.equal(e.name, 'AbortError');
    assert.equal(e.result, undefined);
  });

  test(`${where}: invalid optimize options are errors that name them`, async () => {
    const m = (optimize) => rejection(mesh({ domain: { implicit: 'sphere' }, criteria: COARSE, optimize }, { worker }));
    assert.match((await m({ smooth: true })).message, /unknown key optimize\.smooth/);
    assert.match((await m({ perturb: 'yes' })).message, /optimize\.perturb must be true, false or an object/);
    assert.match((await m({ exude: { sliver: 10 } })).message, /unknown key optimize\.exude\.sliver/);
    assert.match((await m({ perturb: { sliverBound: 95 } })).message, /sliverBound/);
    assert.match((await m({ odt: { maxIterations: 1.5 } })).message, /optimize\.odt\.maxIterations/);
    assert.match((await m({ lloyd: { timeLimit: 'long' } })).message, /optimize\.lloyd\.timeLimit must be a number/);
  });
}
