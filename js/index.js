// delmesh: 3D mesh generation in WebAssembly. The public API: `mesh`, `createMesher`,
// `version`, `implicitShapes`. See docs/js.md.

import { isNode } from './env.js';
import { loadWasm, poisonWasm } from './wasm.js';
import { runMesher } from './run.js';
import { checkOptions, functionsIn } from './domain.js';
import { WorkerMesher } from './client.js';
import { MeshResult } from './result.js';
import { abortError, BudgetExceededError, DelmeshError, ERROR_CODES, messageOf, optionError } from './errors.js';

export { BudgetExceededError, DelmeshError, ERROR_CODES, MeshResult };
export { DomainHandle } from './loaded.js';

/** Milliseconds a step aims at in the calling thread: short, so that a page stays fluid. */
const IN_THREAD_STEP_MS = 40;

const CALLBACK_KEYS = ['onProgress', 'onWarning', 'onSnapshot', 'snapshotEveryMs', 'signal', 'worker', 'transfer', 'abortGraceMs'];

function checkCallbacks(callbacks) {
  if (callbacks === null || typeof callbacks !== 'object') {
    throw optionError('mesh(options, callbacks): callbacks must be an object { onProgress, onWarning, signal, worker }');
  }
  for (const k of Object.keys(callbacks)) {
    if (!CALLBACK_KEYS.includes(k)) {
      throw optionError(`unknown key ${k} in mesh()'s second argument (known: ${CALLBACK_KEYS.join(', ')})`);
    }
  }
  for (const k of ['onProgress', 'onWarning', 'onSnapshot']) {
    if (callbacks[k] !== undefined && typeof callbacks[k] !== 'function') {
      throw optionError(`${k} must be a function`);
    }
  }
  const every = callbacks.snapshotEveryMs;
  if (every !== undefined && !(typeof every === 'number' && every >= 0)) {
    throw optionError(`snapshotEveryMs must be a non-negative number of milliseconds, got ${String(every)}`);
  }
  const s = callbacks.signal;
  if (s !== undefined && (s === null || typeof s.aborted !== 'boolean' || typeof s.addEventListener !== 'function')) {
    throw optionError('signal must be an AbortSignal (new AbortController().signal)');
  }
  for (const k of ['worker', 'transfer']) {
    if (callbacks[k] !== undefined && typeof callbacks[k] !== 'boolean') {
      throw optionError(`${k} must be true or false, got ${String(callbacks[k])}`);
    }
  }
}

const POISONED =
  "delmesh: this thread's WebAssembly instance is unusable after an internal error (a trap, reported " +
  'by an earlier run): reload the page or restart the process, or mesh in a worker (worker: true), which ' +
  'is replaced after such an error';

/** Meshes in this thread, stepping with yields to the event loop. */
async function meshInThisThread(options, { onProgress, onWarning, onSnapshot, snapshotEveryMs, signal }) {
  if (signal && signal.aborted) throw abortError(signal);
  let hookError = null;
  const callHook = (name, fn, arg) => {
    if (typeof fn !== 'function' || hookError !== null) return;
    try {
      fn(arg);
    } catch (e) {
      hookError = new DelmeshError('CALLBACK_FAILED', `${name} threw: ${messageOf(e)}`, { cause: e });
    }
  };
  let r;
  try {
    r = await runMesher(options, {
      onProgress: (p) => callHook('onProgress', onProgress, p),
      onWarning: (m) => callHook('onWarning', onWarning, m),
      onSnapshot: typeof onSnapshot === 'function' ? (s) => callHook('onSnapshot', onSnapshot, s) : undefined,
      snapshotEveryMs,
      stopRequested: () => hookError !== null || (signal !== undefined && signal.aborted),
      targetStepMs: IN_THREAD_STEP_MS,
    });
  } catch (e) {
    if (e && e.fatal) poisonWasm(POISONED);
    throw e;
  }
  if (hookError !== null) throw hookError;
  if (r.outcome === 'aborted') throw abortError(signal, undefined, r.data ? new MeshResult(r.data) : undefined);
  const result = new MeshResult(r.data);
  if (r.outcome === 'budget') throw new BudgetExceededError(r.message, result);
  return result;
}

/** The default place to mesh: a worker in browsers (unless the options hold functions). */
function defaultWorker(options) {
  if (isNode || typeof Worker !== 'function') return false;
  return functionsIn(options).length === 0;
}

/**
 * Meshes a domain.
 *
 * @param {object} options `{ domain, criteria, seed, surfaceOnly, maxVertices, timeLimit,
 *   maxMemoryMb, relativeErrorBound }`
 * @param {object} [callbacks] `{ onProgress, onWarning, onSnapshot, snapshotEveryMs, signal,
 *   worker, transfer, abortGraceMs }`
 * @returns {Promise<MeshResult>}
 * @throws {DelmeshError} (as a rejection) with a `code`: invalid options, a failed callback
 *   (named in the message), ...; {@link BudgetExceededError} with the partial mesh as
 *   `result`; a DOMException named `AbortError` after `signal` aborted
 */
export async function mesh(options, callbacks = {}) {
  checkCallbacks(callbacks);
  checkOptions(options);
  const inWorker = callbacks.worker === undefined ? defaultWorker(options) : callbacks.worker;
  if (!inWorker) return meshInThisThread(options, callbacks);
  const m = new WorkerMesher({ abortGraceMs: callbacks.abortGraceMs });
  try {
    return await m.mesh(options, callbacks);
  } finally {
    m.terminate();
  }
}

/**
 * A reusable worker-backed mesher: `{ mesh(options, callbacks), load(domain, options),
 * terminate() }` (`load`: a domain kept in the worker, see js/loaded.js). Its worker
 * (and wasm instance) starts now and serves every call, one at a time in call order; it is
 * replaced after a crash, a trap, or an abort it did not honour within `abortGraceMs`.
 *
 * @param {{ abortGraceMs?: number }} [config]
 */
export function createMesher(config = {}) {
  if (config === null || typeof config !== 'object') throw optionError('createMesher(config): config must be an object');
  for (const k of Object.keys(config)) {
    if (k !== 'abortGraceMs') throw optionError(`unknown key ${k} in createMesher()'s config (known: abortGraceMs)`);
  }
  const m = new WorkerMesher(config);
  // Start the worker (and its wasm compilation) now; a failure is reported by the first call.
  m.ensureWorker().catch(() => {});
  return {
    mesh(options, callbacks = {}) {
      try {
        checkCallbacks(callbacks);
        if (callbacks.worker === false) throw optionError('worker: false makes no sense for a worker-backed mesher: use mesh()');
        if (callbacks.abortGraceMs !== undefined) throw optionError("abortGraceMs is createMesher()'s setting, not a call's");
      } catch (e) {
        return Promise.reject(e);
      }
      return m.mesh(options, callbacks);
    },
    // A domain built once and kept in the worker (js/loaded.js): a DomainHandle.
    load(domain, options = {}) {
      return m.load(domain, options);
    },
    terminate() {
      m.terminate();
    },
  };
}

/**
 * The delmesh version. Loads the wasm module in this thread on first use: compiled once per
 * page, and handed to the workers that mesh, which do not compile it again.
 */
export async function version() {
  return (await loadWasm()).version();
}

/** Names of the built-in implicit shapes, for `{ implicit: NAME }`. */
export async function implicitShapes() {
  return (await loadWasm()).implicitShapes();
}
