// The stepping loop, the same in the calling thread and in a worker: create the binding's
// Mesher, step it with a budget sized from the time the last steps took, report progress and
// warnings, yield to the event loop between steps (so that a page stays responsive and
// cancellation is seen), and read the result out as typed arrays.

import { loadWasm, isTrap, takePanicMessage } from './wasm.js';
import { optionsForBinding } from './domain.js';
import { yieldToEventLoop, nowMs } from './env.js';
import { DelmeshError, fromBinding, messageOf } from './errors.js';
import { SNAPSHOT_ARRAY_KEYS } from './result.js';
import { progressTracker } from './progress.js';

/** Insertions in the first step: small, so that the first progress report comes soon. */
const FIRST_BUDGET = 64;
const MAX_BUDGET = 1 << 22;

/**
 * The next step's insertion budget, aiming at `targetMs` per step.
 *
 * The rate is measured from the vertices the step added. A step that stopped well short of
 * its budget (at a phase change, or at the end) says nothing about the rate: the budget stays.
 * Otherwise the budget follows the rate, changing by at most 4x per step (a step's first
 * insertions include set-up work, and the cost per insertion varies with the phase and the
 * callback). A new phase starts cautiously, at a sixteenth of the budget: its first insertions
 * can cost far more than the last phase's (the volume phase's first ones label many cells).
 *
 * @param {number} budget the last step's budget
 * @param {number} inserted vertices the last step added
 * @param {number} elapsedMs the wall time the last step took
 * @param {number} targetMs
 * @param {boolean} phaseChanged
 */
export function nextBudget(budget, inserted, elapsedMs, targetMs, phaseChanged) {
  if (phaseChanged) return Math.max(1, Math.floor(budget / 16));
  if (inserted < budget / 2) return budget;
  const rate = inserted / Math.max(elapsedMs, 0.01);
  const wanted = Math.round(rate * targetMs);
  return Math.max(1, Math.floor(budget / 4), Math.min(budget * 4, MAX_BUDGET, wanted));
}

const PROGRESS_KEYS = ['phase', 'vertices', 'facets', 'cells', 'queueFacets', 'queueCells', 'elapsedS', 'done'];

/** Set during the optimization stages (phase 'optimize'). */
const OPTIMIZE_KEYS = ['stage', 'stageIndex', 'stages'];

function progressOf(p, fraction) {
  const o = { fraction };
  for (const k of PROGRESS_KEYS) o[k] = p[k];
  for (const k of OPTIMIZE_KEYS) if (p[k] !== undefined) o[k] = p[k];
  return o;
}

/**
 * The current partial mesh of a running Mesher, for a viewer to show it growing: fresh
 * typed arrays (copies out of wasm memory), the keys of SNAPSHOT_ARRAY_KEYS plus `phase` and
 * `vertices` (the triangulation's count, which can exceed the snapshot's own).
 */
function readSnapshot(m, p) {
  const s = { phase: p.phase, vertices: p.vertices };
  for (const k of SNAPSHOT_ARRAY_KEYS) s[k] = m[k]();
  return s;
}

/** The mesh of a Mesher as plain typed arrays (copies out of wasm memory) and stats. */
function readResult(m) {
  return {
    positions: m.positions(),
    vertexDimensions: m.vertexDimensions(),
    tetrahedra: m.tetrahedra(),
    tetrahedronLabels: m.tetrahedronLabels(),
    triangles: m.triangles(),
    triangleSubdomains: m.triangleSubdomains(),
    triangleLabels: m.triangleLabels(),
    featureEdges: m.featureEdges(),
    edgeLabels: m.edgeLabels(),
    order: m.order(),
    edgeNodes: m.edgeNodes(),
    tetrahedra10: m.tetrahedra10(),
    triangles6: m.triangles6(),
    lines3: m.lines3(),
    patchNames: m.patchNames(),
    subdomainNames: m.subdomainNames(),
    stats: m.stats(),
    warnings: m.warnings(),
  };
}

/**
 * An internal error: the wasm module trapped (a Rust panic, whose message the panic hook
 * handed to js/wasm.js, or running out of memory). `fatal` tells the caller that this
 * thread's wasm instance should not be used again.
 */
function trapError(e) {
  const panic = takePanicMessage();
  const what = panic ? `${panic} (${messageOf(e)})` : messageOf(e);
  const err = new DelmeshError(
    'INTERNAL',
    `delmesh: internal error, the WebAssembly module trapped: ${what}. This is a bug (or the wasm memory ` +
      'ran out): please report it with the options that caused it',
    { cause: e },
  );
  err.fatal = true;
  return err;
}

/**
 * Runs one meshing job to its end in this thread.
 *
 * @param {object} options the API's options (`source` and `module` domains are resolved here)
 * @param {object} hooks
 * @param {(p: object) => void} hooks.onProgress after every step
 * @param {(message: string) => void} hooks.onWarning once per warning
 * @param {() => boolean} hooks.stopRequested polled between steps
 * @param {number} hooks.targetStepMs the wall time a step should take
 * @param {(s: object) => void} [hooks.onSnapshot] the partial mesh (see readSnapshot) after the
 *   first step, then at most every `snapshotEveryMs` between steps; never after the last step
 * @param {number} [hooks.snapshotEveryMs] default 1000
 * @returns {Promise<{ outcome: 'done', data: object } | { outcome: 'budget', message: string,
 *   data: object } | { outcome: 'aborted', data?: object }>} (an abort during the optimization
 *   stages carries the mesh as it was after the last step)
 * @throws {DelmeshError} invalid options or a failed callback (the binding's code and
 *   message); with `fatal: true` after a trap
 */
export async function runMesher(options, hooks) {
  const binding = await loadWasm();
  const bindingOptions = await optionsForBinding(options);
  if (hooks.stopRequested()) return { outcome: 'aborted' };
  const wrap = (e) => (isTrap(e) ? trapError(e) : fromBinding(e));
  let m;
  try {
    m = new binding.Mesher(bindingOptions);
  } catch (e) {
    throw wrap(e);
  }
  let freed = false;
  const free = () => {
    if (!freed) {
      freed = true;
      try {
        m.free();
      } catch {
        // After a trap the handle may be unusable; its memory goes with the instance.
      }
    }
  };
  try {
    let warned = 0;
    const warnings = () => {
      const w = m.warnings();
      for (; warned < w.length; warned++) hooks.onWarning(w[warned]);
    };
    warnings();
    let budget = FIRST_BUDGET;
    let vertices = 0;
    let phase = 'init';
    const snapshotEveryMs = hooks.snapshotEveryMs === undefined ? 1000 : hooks.snapshotEveryMs;
    let lastSnapshot = -Infinity;
    const tracker = progressTracker(options);
    for (;;) {
      if (hooks.stopRequested()) {
        // Cancelled while optimizing: the mesh after the last step is complete and valid.
        if (phase !== 'optimize') return { outcome: 'aborted' };
        let data;
        try {
          data = readResult(m);
        } catch (e) {
          throw wrap(e);
        }
        return { outcome: 'aborted', data };
      }
      const t0 = nowMs();
      let p;
      try {
        p = m.step(budget);
      } catch (e) {
        throw wrap(e);
      }
      budget = nextBudget(budget, p.vertices - vertices, nowMs() - t0, hooks.targetStepMs, p.phase !== phase);
      vertices = p.vertices;
      phase = p.phase;
      warnings();
      hooks.onProgress(progressOf(p, tracker.next(p)));
      if (p.done) {
        let data;
        try {
          data = readResult(m);
        } catch (e) {
          throw wrap(e);
        }
        free();
        if (p.budgetExceeded !== undefined) return { outcome: 'budget', message: p.budgetExceeded, data };
        return { outcome: 'done', data };
      }
      if (hooks.onSnapshot && nowMs() - lastSnapshot >= snapshotEveryMs) {
        lastSnapshot = nowMs();
        let snap;
        try {
          snap = readSnapshot(m, p);
        } catch (e) {
          throw wrap(e);
        }
        hooks.onSnapshot(snap);
      }
      await yieldToEventLoop();
    }
  } finally {
    free();
  }
}
