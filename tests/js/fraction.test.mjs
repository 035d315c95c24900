// The progress events' `fraction` (js/progress.js): 0 to 1, never decreasing, 1 exactly on
// the last event, in the calling thread and in a worker, with and without optimization.

import test from 'node:test';
import assert from 'node:assert/strict';
import { mesh } from '../../js/index.js';
import { plannedStages, progressTracker } from '../../js/progress.js';
import { COARSE } from './helpers.mjs';

/** Checks a run's fractions; returns them. */
function checkFractions(events) {
  const f = events.map((p) => p.fraction);
  assert.ok(f.length >= 3, `${f.length} progress events`);
  for (const [i, x] of f.entries()) {
    assert.equal(typeof x, 'number', `event ${i}: fraction ${x}`);
    assert.ok(x >= 0 && x <= 1, `event ${i}: fraction ${x} outside [0, 1]`);
    if (i > 0) assert.ok(x >= f[i - 1], `event ${i}: fraction ${x} after ${f[i - 1]}`);
    if (i < f.length - 1) assert.ok(x < 1, `event ${i} of ${f.length}: fraction 1 before the end`);
  }
  assert.equal(f.at(-1), 1, 'the last event says 1');
  return f;
}

for (const worker of [false, true]) {
  test(`fraction runs from 0 to 1 and never decreases (${worker ? 'worker' : 'calling thread'})`, async () => {
    const events = [];
    await mesh({ domain: { implicit: 'sphere' }, criteria: COARSE }, { worker, onProgress: (p) => events.push(p) });
    const f = checkFractions(events);
    // The optimization stages own the last share: some event is in it before the end.
    const opt = events.filter((p) => p.phase === 'optimize');
    assert.ok(opt.length > 0, 'optimization events');
    assert.ok(opt.every((p) => p.fraction >= 0.5), `optimization fractions ${opt.map((p) => p.fraction)}`);
    // And the volume refinement moves it on: not stuck at the phase's start.
    const volume = events.filter((p) => p.phase === 'volume').map((p) => p.fraction);
    assert.ok(volume.length >= 2 && volume.at(-1) > volume[0], `volume fractions ${volume}`);
    assert.ok(f[0] < 0.5, `first fraction ${f[0]}`);
  });
}

test('fraction with surfaceOnly and without optimization stages', async () => {
  for (const extra of [{ surfaceOnly: true }, { optimize: { perturb: false, exude: false } }]) {
    const events = [];
    await mesh({ domain: { implicit: 'torus' }, criteria: COARSE, ...extra }, { onProgress: (p) => events.push(p) });
    checkFractions(events);
    assert.ok(!events.some((p) => p.phase === 'optimize'), JSON.stringify(extra));
  }
});

test('plannedStages follows the optimize option and its defaults', () => {
  assert.equal(plannedStages({}), 2);
  assert.equal(plannedStages({ surfaceOnly: true }), 0);
  assert.equal(plannedStages({ optimize: { odt: true } }), 3);
  assert.equal(plannedStages({ optimize: { lloyd: { maxIterations: 3 }, perturb: false, exude: false } }), 1);
});

test('the tracker never goes back when a queue grows', () => {
  const t = progressTracker({});
  let clock = 0;
  const e = (phase, vertices, queueFacets, queueCells, extra = {}) => ({ phase, vertices, facets: 0, cells: 0, queueFacets, queueCells, elapsedS: (clock += 0.5), done: false, ...extra });
  const f = [
    t.next(e('init', 10, 0, 0)),
    t.next(e('surface', 10, 100, 0)),
    t.next(e('surface', 60, 50, 0)),
    t.next(e('surface', 70, 500, 0)), // the queue grew: the estimate drops, the fraction stays
    t.next(e('volume', 400, 0, 300)),
    t.next(e('optimize', 900, 0, 0, { stage: 'perturb', stageIndex: 0, stages: 2 })),
    t.next(e('optimize', 900, 0, 0, { stage: 'exude', stageIndex: 1, stages: 2 })),
    t.next(e('optimize', 900, 0, 0, { stage: 'exude', stageIndex: 1, stages: 2 })), // time passes within the stage
    t.next({ ...e('done', 900, 0, 0), done: true }),
  ];
  for (let i = 1; i < f.length; i++) assert.ok(f[i] >= f[i - 1], `${f}`);
  assert.equal(f[3], f[2]);
  assert.ok(f[6] > f[5] && f[7] > f[6] && f[7] < 1, `${f}`);
  assert.equal(f.at(-1), 1);
});
