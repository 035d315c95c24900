// Progress events, warnings, cancellation and budgets, in the calling thread and in a worker.
//
// What keeps a page responsive is checked here as behaviour, in counts rather than in wall
// time (a loaded machine makes every step slower; timing goals are the benchmarks', and the
// demo page's long tasks and cancel latency are measured by tests/browser/demo.spec.mjs):
// every step of the stepping loop (js/run.js, the same in both threads) reports progress, the
// event loop turns between two steps, a refinement step inserts no more vertices than its
// budget and the budget follows the loop's rule, the hand-over from refinement to the
// optimization stages reports progress before the first stage has made a move, with a slow
// oracle the oracle work between two events stays bounded, and an abort takes effect at the
// next step.

import test from 'node:test';
import assert from 'node:assert/strict';
import { mesh, BudgetExceededError } from '../../js/index.js';
import { nextBudget } from '../../js/run.js';
import { loadWasm } from '../../js/wasm.js';
import { COARSE, REFERENCE, checkResult, rejection } from './helpers.mjs';

const FINE = { ...REFERENCE, facetSize: 0.03, cellSize: 0.03 };

/** The phases in which a step inserts vertices (up to its budget). */
const REFINING = new Set(['surface', 'cellScan', 'volume']);

/** js/run.js's FIRST_BUDGET: the first step's insertions, small so that progress comes soon. */
const FIRST_BUDGET = 64;

/** The stages that run by default, in order (CGAL's make_mesh_3). */
const DEFAULT_STAGES = ['perturb', 'exude'];

/**
 * Checks a run's progress events: the keys, counts that never decrease, `done` only at the
 * end, and, from the events alone, that no refinement step inserted more than the stepping
 * loop's budget allows. The rule (js/run.js, nextBudget): the first step gets FIRST_BUDGET
 * insertions; a step's budget is at most 4 times the one before, and grows only after a step
 * that used at least half of it; the first step of a new phase gets a sixteenth. So with B the
 * bound on a step's budget and d the vertices it added, the next step's budget is at most
 * max(B, min(4 B, 8 d)), or B / 16 after a phase change; initialization (the steps that start
 * in phase `init`) is not split by the budget, and an optimization step inserts nothing.
 * Returns the events' phases in order of first appearance.
 */
function checkEvents(events, r) {
  const keys = ['phase', 'vertices', 'facets', 'cells', 'queueFacets', 'queueCells', 'elapsedS'];
  for (const p of events) for (const k of keys) assert.ok(k in p, `progress.${k}`);
  const last = events.at(-1);
  assert.equal(last.phase, 'done');
  assert.equal(last.done, true);
  assert.equal(last.vertices, r.stats.vertices);
  let bound = FIRST_BUDGET;
  let before = { phase: 'init', vertices: 0, elapsedS: 0 };
  for (const [i, p] of events.entries()) {
    const d = p.vertices - before.vertices;
    assert.ok(d >= 0, 'vertices never decrease');
    assert.ok(p.elapsedS >= before.elapsedS, 'elapsedS never decreases');
    assert.ok(i === events.length - 1 || !p.done, `event ${i} of ${events.length} says done`);
    if (REFINING.has(before.phase)) {
      assert.ok(d <= bound, `event ${i} (${before.phase} -> ${p.phase}): ${d} vertices inserted, more than a budget of at most ${bound}`);
    } else if (before.phase === 'optimize') {
      assert.equal(d, 0, `event ${i}: an optimization step inserted vertices`);
    }
    bound = p.phase !== before.phase ? Math.max(1, Math.floor(bound / 16)) : Math.max(bound, Math.min(4 * bound, 8 * d));
    before = p;
  }
  return [...new Set(events.map((p) => p.phase))];
}

/**
 * Checks the optimization part of a run's progress events: the first event after refinement
 * (the step that hands over) names the first stage, and then every event names a stage of
 * the pipeline, in order.
 */
function checkStageEvents(events, stages) {
  const first = events.findIndex((p) => p.phase === 'optimize');
  assert.ok(first > 0, 'progress during the optimization stages');
  assert.ok(REFINING.has(events[first - 1].phase), `the event before the first optimization one is in phase ${events[first - 1].phase}`);
  assert.equal(events[first].stageIndex, 0);
  assert.equal(events[first].stage, stages[0]);
  let index = 0;
  for (const p of events.slice(first)) {
    assert.equal(p.stages, stages.length);
    assert.ok(p.stageIndex >= index, `stage index ${p.stageIndex} after ${index}`);
    index = p.stageIndex;
    assert.equal(p.stage, stages[p.stageIndex]);
  }
}

/**
 * Runs `run` (a mesh in this thread) with the binding's `Mesher.step` wrapped to record every
 * step: its budget, its progress, whether the event loop had a turn since the step before (a
 * `setImmediate` queued after that step has run), and, for the step after which the
 * optimization stages run, the stages' statistics at its end.
 */
async function recordingSteps(run) {
  const binding = await loadWasm();
  const step = binding.Mesher.prototype.step;
  const steps = [];
  let turned = true;
  binding.Mesher.prototype.step = function (budget) {
    const progress = step.call(this, budget);
    const s = { budget, progress, turned };
    const before = steps.length ? steps.at(-1).progress.phase : 'init';
    if (before !== 'optimize' && progress.phase === 'optimize') s.stagesAfter = this.stats().stages;
    steps.push(s);
    turned = false;
    setImmediate(() => {
      turned = true;
    });
    return progress;
  };
  try {
    return { r: await run(), steps };
  } finally {
    binding.Mesher.prototype.step = step;
  }
}

/**
 * A slow oracle (about 20 microseconds per evaluation, busy-waiting) for the unit sphere, as
 * the body of f(x, y, z); `count` is a statement run at each evaluation.
 */
const slowSphere = (count = '') =>
  `${count}; const t = performance.now(); while (performance.now() - t < 0.02) {} return x*x + y*y + z*z - 1`;
const SLOW_CRITERIA = { ...COARSE, facetSize: 0.15, cellSize: 0.15 };

/**
 * Vertices a step may insert with the slow oracle. Each insertion costs at least about 35
 * evaluations, 0.7 ms of busy-waiting whatever the machine, so a step aiming at 40 ms (in the
 * thread) or 50 ms (the worker) holds about 70 insertions once the budget has followed the
 * oracle's rate; a slower or loaded machine holds fewer. With a fast oracle the same run's
 * steps insert up to about 800.
 */
const SLOW_MAX_INSERTIONS = 200;

/** The most vertices a refinement step inserted, from a run's progress events. */
function mostInsertions(events) {
  let most = 0;
  for (let i = 1; i < events.length; i++) {
    if (REFINING.has(events[i - 1].phase)) most = Math.max(most, events[i].vertices - events[i - 1].vertices);
  }
  return most;
}

test('in-thread: every step reports progress, the event loop turns between steps, and a step inserts within its budget', async () => {
  const events = [];
  const { r, steps } = await recordingSteps(() => mesh({ domain: { implicit: 'sphere' }, criteria: REFERENCE }, { onProgress: (p) => events.push(p) }));
  assert.equal(events.length, steps.length, 'one progress event per step');
  for (const [i, s] of steps.entries()) {
    assert.equal(events[i].phase, s.progress.phase, `event ${i}`);
    assert.equal(events[i].vertices, s.progress.vertices, `event ${i}`);
  }
  const late = steps.findIndex((s, i) => i > 0 && !s.turned);
  assert.equal(late, -1, `step ${late} came without a turn of the event loop after the one before`);
  assert.ok(steps[0].budget <= FIRST_BUDGET, `first budget ${steps[0].budget}`);
  assert.ok(steps.length > 20, `${steps.length} steps`);
  let before = 'init';
  for (const [i, s] of steps.entries()) {
    const d = s.progress.vertices - (i ? steps[i - 1].progress.vertices : 0);
    if (REFINING.has(before)) assert.ok(d <= s.budget, `step ${i}: ${d} vertices inserted with a budget of ${s.budget}`);
    if (i > 0) {
      const [b0, b] = [steps[i - 1].budget, s.budget];
      const changed = steps[i - 1].progress.phase !== (i > 1 ? steps[i - 2].progress.phase : 'init');
      if (changed) assert.equal(b, Math.max(1, Math.floor(b0 / 16)), `step ${i}: a new phase starts at a sixteenth of ${b0}`);
      else assert.ok(b >= 1 && b <= 4 * b0, `step ${i}: budget ${b} after ${b0}`);
    }
    before = s.progress.phase;
  }
  // The step that ends refinement starts the first stage and returns: its moves come later.
  const h = steps.findIndex((s) => s.stagesAfter);
  assert.ok(h > 0, 'a step hands over to the optimization stages');
  const [first, ...more] = steps[h].stagesAfter;
  assert.equal(more.length, 0, 'one stage started');
  assert.equal(first.stage, DEFAULT_STAGES[0]);
  assert.equal(first.stop, 'running');
  assert.equal(first.moves, 0, 'the hand-over step made no move');
  assert.ok(r.stats.stages[0].moves > 0, 'the first stage moved vertices in the steps after');
  assert.ok(steps.length - h > 5, `${steps.length - h} optimization steps`);
  checkEvents(events, r);
  checkStageEvents(events, DEFAULT_STAGES);
});

test('in-thread: a slow oracle: the budget follows its rate, so the oracle work between two progress events stays bounded', async () => {
  let evaluations = 0;
  const body = new Function('x', 'y', 'z', 'count', slowSphere('count()'));
  const f = (x, y, z) => body(x, y, z, () => ++evaluations);
  const events = [];
  const at = [];
  const r = await mesh(
    { domain: { function: f, boundingRadius: 2 }, criteria: SLOW_CRITERIA },
    { onProgress: (p) => (events.push(p), at.push(evaluations)) },
  );
  checkEvents(events, r);
  let work = 0;
  for (let i = 0; i < events.length; i++) work = Math.max(work, at[i] - (i ? at[i - 1] : 0));
  // A step that the budget splits holds about 40 ms / 20 us = 2,000 evaluations, fewer on a
  // loaded machine; initialization runs in slices of 100 ms (5,000); one insertion cannot be
  // split, and the first one of the volume phase (which labels the cells) takes about 8,300.
  assert.ok(work <= 20000, `${work} oracle evaluations between two progress events (${evaluations} in all)`);
  assert.ok(work < evaluations / 8, `${work} of ${evaluations} oracle evaluations in one step`);
  const most = mostInsertions(events);
  assert.ok(most <= SLOW_MAX_INSERTIONS, `${most} vertices inserted in one step`);
});

test('worker: a slow callback: the budget adapts to it, so a step inserts few vertices', async () => {
  const events = [];
  const r = await mesh(
    { domain: { source: slowSphere(), boundingRadius: 2 }, criteria: SLOW_CRITERIA },
    { worker: true, onProgress: (p) => events.push(p) },
  );
  assert.ok(events.length >= 5, `${events.length} events`);
  checkEvents(events, r);
  const most = mostInsertions(events);
  assert.ok(most <= SLOW_MAX_INSERTIONS, `${most} vertices inserted in one step`);
});

for (const worker of [false, true]) {
  const where = worker ? 'worker' : 'in-thread';

  test(`${where}: progress comes at every step, within the insertion budget, through to the optimization stages and done`, async () => {
    const events = [];
    const r = await mesh({ domain: { implicit: 'sphere' }, criteria: REFERENCE }, { worker, onProgress: (p) => events.push(p) });
    assert.ok(events.length >= 5, `${events.length} events`);
    const phases = checkEvents(events, r);
    for (const ph of ['surface', 'volume', 'optimize', 'done']) assert.ok(phases.includes(ph), `phases ${phases.join()}`);
    checkStageEvents(events, DEFAULT_STAGES);
  });

  test(`${where}: onWarning gets the warnings (facetAngle 35 may not terminate)`, async () => {
    const warnings = [];
    // It may stop at the vertex budget: then the partial mesh keeps the warnings.
    let r;
    try {
      r = await mesh({ domain: { implicit: 'sphere' }, criteria: { facetAngle: 35, facetSize: 0.1 }, maxVertices: 3000 }, { worker, onWarning: (m) => warnings.push(m) });
    } catch (e) {
      assert.ok(e instanceof BudgetExceededError, e.message);
      r = e.result;
    }
    assert.ok(warnings.some((w) => /facet_?angle|facetAngle/i.test(w) && w.includes('35')), warnings.join(' | '));
    assert.deepEqual(r.warnings, warnings);
  });

  test(`${where}: no size criterion warns that default sizes are used`, async () => {
    const warnings = [];
    const r = await mesh({ domain: { implicit: 'sphere' } }, { worker, onWarning: (m) => warnings.push(m) });
    assert.equal(warnings.length, 1, warnings.join(' | '));
    assert.match(warnings[0], /size/);
    assert.deepEqual(r.warnings, warnings);
  });

  test(`${where}: abort during the run rejects with an AbortError`, async () => {
    const ac = new AbortController();
    let n = 0;
    const e = await rejection(
      mesh({ domain: { implicit: 'sphere' }, criteria: FINE }, { worker, signal: ac.signal, onProgress: () => ++n === 3 && ac.abort() }),
    );
    assert.ok(e instanceof DOMException, String(e));
    assert.equal(e.name, 'AbortError');
    // The abort takes effect before the next step (in the thread) or at once (the worker's
    // later messages are dropped): no progress after it, even a little later.
    await new Promise((resolve) => setTimeout(resolve, 100));
    assert.equal(n, 3, 'progress events after the abort');
  });

  test(`${where}: an already aborted signal rejects at once`, async () => {
    const e = await rejection(mesh({ domain: { implicit: 'sphere' } }, { worker, signal: AbortSignal.abort() }));
    assert.equal(e.name, 'AbortError');
  });

  test(`${where}: an abort reason of its own becomes the cause`, async () => {
    const ac = new AbortController();
    const reason = new Error('user closed the dialog');
    const p = mesh({ domain: { implicit: 'sphere' }, criteria: FINE }, { worker, signal: ac.signal, onProgress: () => ac.abort(reason) });
    const e = await rejection(p);
    assert.equal(e.name, 'AbortError');
    assert.equal(e.cause, reason);
  });

  test(`${where}: maxVertices rejects with BudgetExceededError and the partial mesh`, async () => {
    const e = await rejection(mesh({ domain: { implicit: 'sphere' }, criteria: REFERENCE, maxVertices: 2000 }, { worker }));
    assert.ok(e instanceof BudgetExceededError && e instanceof Error, String(e));
    assert.equal(e.name, 'BudgetExceededError');
    assert.match(e.message, /vertex budget/);
    const { nv } = checkResult(assert, e.result);
    assert.ok(nv >= 2000 && nv < 2100, `${nv} vertices`);
    assert.equal(e.result.stats.complete, false);
    assert.ok(e.result.toMedit().length > 1000);
  });

  test(`${where}: maxMemoryMb rejects with BudgetExceededError and the partial mesh`, async () => {
    const e = await rejection(mesh({ domain: { implicit: 'sphere' }, criteria: REFERENCE, maxMemoryMb: 4 }, { worker }));
    assert.ok(e instanceof BudgetExceededError, String(e));
    assert.equal(e.code, 'BUDGET_EXCEEDED');
    assert.match(e.message, /memory budget \(4 MB\)/);
    assert.match(e.message, /maxMemoryMb/);
    const { nv } = checkResult(assert, e.result);
    assert.equal(e.result.stats.complete, false);
    // The whole run has about 25,500 vertices; 4 MB stops it on the surface.
    assert.ok(nv > 500 && nv < 5000, `${nv} vertices`);
    assert.ok(e.result.toMedit().length > 1000);
    // A larger budget gets further.
    const f = await rejection(mesh({ domain: { implicit: 'sphere' }, criteria: REFERENCE, maxMemoryMb: 8 }, { worker }));
    assert.ok(f instanceof BudgetExceededError, String(f));
    assert.ok(checkResult(assert, f.result).nv > nv);
  });

  test(`${where}: timeLimit rejects with BudgetExceededError and the partial mesh`, async () => {
    // A run of millions of vertices, stopped after 1.5 s: even a 10x slower machine is past
    // initialization (the first step, about 0.1 s here, which inserts about 1,100 vertices).
    const e = await rejection(mesh({ domain: { implicit: 'sphere' }, criteria: { ...REFERENCE, facetSize: 0.01, cellSize: 0.01 }, timeLimit: 1.5 }, { worker }));
    assert.ok(e instanceof BudgetExceededError, String(e));
    assert.match(e.message, /time/);
    const { nv } = checkResult(assert, e.result);
    assert.ok(nv > 100);
  });

  test(`${where}: an onProgress that throws stops the run with its message`, async () => {
    const e = await rejection(
      mesh({ domain: { implicit: 'sphere' }, criteria: FINE }, { worker, onProgress: () => { throw new Error('render failed'); } }),
    );
    assert.match(e.message, /onProgress threw: render failed/);
  });
}

test('nextBudget: follows the rate, at most 4x per step, keeps the budget after a short step', () => {
  assert.equal(nextBudget(100, 100, 10, 40, false), 400);
  assert.equal(nextBudget(100, 100, 40, 40, false), 100);
  assert.equal(nextBudget(100, 100, 80, 40, false), 50);
  assert.equal(nextBudget(100, 100, 10000, 40, false), 25);
  assert.equal(nextBudget(100, 10, 1, 40, false), 100, 'stopped short: at a phase end');
  assert.equal(nextBudget(1000, 1000, 5, 40, true), 62, 'a new phase starts at a sixteenth');
  assert.equal(nextBudget(10, 10, 5, 40, true), 1);
  assert.equal(nextBudget(1, 1, 1000, 40, false), 1);
});
