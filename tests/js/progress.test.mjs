// Progress events, warnings, cancellation and budgets, in the calling thread and in a worker.

import test from 'node:test';
import assert from 'node:assert/strict';
import { mesh, BudgetExceededError } from '../../js/index.js';
import { nextBudget } from '../../js/run.js';
import { COARSE, REFERENCE, checkResult, rejection } from './helpers.mjs';

const FINE = { ...REFERENCE, facetSize: 0.03, cellSize: 0.03 };

for (const worker of [false, true]) {
  const where = worker ? 'worker' : 'in-thread';

  test(`${where}: progress events come several times a second and end with done`, async () => {
    const events = [];
    const r = await mesh({ domain: { implicit: 'sphere' }, criteria: FINE }, { worker, onProgress: (p) => events.push({ t: performance.now(), p }) });
    assert.ok(events.length >= 5, `${events.length} events`);
    const keys = ['phase', 'vertices', 'facets', 'cells', 'queueFacets', 'queueCells', 'elapsedS'];
    for (const { p } of events) for (const k of keys) assert.ok(k in p, `progress.${k}`);
    const last = events.at(-1).p;
    assert.equal(last.phase, 'done');
    assert.equal(last.done, true);
    assert.equal(last.vertices, r.stats.vertices);
    for (let i = 1; i < events.length; i++) {
      assert.ok(events[i].p.vertices >= events[i - 1].p.vertices, 'vertices never decrease');
      assert.ok(events[i].p.elapsedS >= events[i - 1].p.elapsedS, 'elapsedS never decreases');
    }
    // After the first step (initialisation, which a budget cannot split), no gap is longer
    // than half a second: "a few times a second". Generous against a loaded CI machine.
    const phases = new Set(events.map((e) => e.p.phase));
    assert.ok(phases.has('surface') && phases.has('volume'), [...phases].join());
    let gap = 0;
    for (let i = 2; i < events.length; i++) gap = Math.max(gap, events[i].t - events[i - 1].t);
    assert.ok(gap < 500, `longest gap between progress events ${gap.toFixed(0)} ms`);
  });

  test(`${where}: a slow callback still gets progress several times a second (the budget adapts)`, async () => {
    // About 20 microseconds per evaluation.
    const source = 'const t = performance.now(); while (performance.now() - t < 0.02) {} return x*x + y*y + z*z - 1';
    const times = [];
    await mesh(
      { domain: { source, boundingRadius: 2 }, criteria: { ...COARSE, facetSize: 0.15, cellSize: 0.15 } },
      { worker, onProgress: () => times.push(performance.now()) },
    );
    assert.ok(times.length >= 5, `${times.length} events`);
    let gap = 0;
    for (let i = 2; i < times.length; i++) gap = Math.max(gap, times[i] - times[i - 1]);
    assert.ok(gap < 600, `longest gap ${gap.toFixed(0)} ms`);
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
    const t0 = performance.now();
    const e = await rejection(
      mesh({ domain: { implicit: 'sphere' }, criteria: FINE }, { worker, signal: ac.signal, onProgress: () => ++n === 3 && ac.abort() }),
    );
    assert.ok(e instanceof DOMException, String(e));
    assert.equal(e.name, 'AbortError');
    assert.ok(performance.now() - t0 < 2000);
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
    const e = await rejection(mesh({ domain: { implicit: 'sphere' }, criteria: { ...REFERENCE, facetSize: 0.01, cellSize: 0.01 }, timeLimit: 0.3 }, { worker }));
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
