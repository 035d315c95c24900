// The main thread's side of a worker: starts it (a module Web Worker in browsers,
// worker_threads in Node), sends jobs one at a time, turns its messages into callbacks and
// promise settlements, and replaces it after a crash, a trap or a hang.

import { isNode, importNodeBuiltin } from './env.js';
import { abortError, BudgetExceededError, messageOf } from './errors.js';
import { optionsForWorker } from './domain.js';
import { MeshResult } from './result.js';
import * as msg from './protocol.js';

/** Default milliseconds between an abort and terminating a worker that did not stop. */
export const DEFAULT_ABORT_GRACE_MS = 1000;

/**
 * Node flags for the worker: the parent's, less those about the parent's own script text
 * (`node --input-type=module -e '...'` would make the worker fail to start).
 */
export function workerExecArgv(argv) {
  const out = [];
  for (let i = 0; i < argv.length; i++) {
    const a = argv[i];
    if (a === '-e' || a === '--eval' || a === '-p' || a === '--print' || a === '--input-type') {
      i++; // and its value
    } else if (!a.startsWith('--input-type=') && !a.startsWith('--eval=') && !a.startsWith('--print=')) {
      out.push(a);
    }
  }
  return out;
}

/**
 * A started worker behind one interface: `post`, `terminate`, `ref`/`unref` (Node: an idle
 * worker does not keep the process alive), and two callbacks set by the owner.
 */
async function startWorker(onMessage, onCrash) {
  if (isNode) {
    const { Worker } = await importNodeBuiltin('node:worker_threads');
    const w = new Worker(new URL('./worker.js', import.meta.url), { execArgv: workerExecArgv(process.execArgv) });
    w.on('message', onMessage);
    w.on('error', (e) => onCrash(`it threw ${messageOf(e)}`));
    w.on('messageerror', (e) => onCrash(`a message could not be read: ${messageOf(e)}`));
    w.on('exit', (code) => onCrash(`it exited with code ${code}`));
    return {
      post: (m) => w.postMessage(m),
      terminate: () => {
        w.removeAllListeners();
        w.on('error', () => {});
        w.terminate();
      },
      ref: () => w.ref(),
      unref: () => w.unref(),
    };
  }
  if (typeof Worker !== 'function') {
    throw new Error('worker: true, but this environment has no Worker: pass worker: false');
  }
  // This expression, literally, is what bundlers look for to emit the worker as a chunk.
  const w = new Worker(new URL('./worker.js', import.meta.url), { type: 'module' });
  w.onmessage = (e) => onMessage(e.data);
  w.onerror = (e) => {
    e.preventDefault();
    onCrash(e.message ? `it threw ${e.message}` : 'it failed to start or threw (see the console)');
  };
  w.onmessageerror = () => onCrash('a message could not be read');
  return {
    post: (m) => w.postMessage(m),
    terminate: () => {
      w.onmessage = w.onerror = w.onmessageerror = null;
      w.terminate();
    },
    ref: () => {},
    unref: () => {},
  };
}

/**
 * A reusable worker-backed mesher: jobs run one at a time, in call order.
 */
export class WorkerMesher {
  /** @param {{ abortGraceMs?: number }} [config] */
  constructor(config = {}) {
    const grace = config.abortGraceMs === undefined ? DEFAULT_ABORT_GRACE_MS : config.abortGraceMs;
    if (typeof grace !== 'number' || !(grace >= 0)) {
      throw new Error(`abortGraceMs must be a non-negative number of milliseconds, got ${grace}`);
    }
    this.abortGraceMs = grace;
    this.worker = null;
    this.starting = null;
    this.job = null;
    this.nextId = 1;
    this.queue = Promise.resolve();
    this.terminated = false;
  }

  async ensureWorker() {
    if (this.worker !== null) return this.worker;
    if (this.starting === null) {
      this.starting = startWorker(
        (m) => this.onMessage(m),
        (reason) => this.onCrash(reason),
      ).then(
        (w) => {
          this.starting = null;
          if (this.terminated) {
            w.terminate();
            throw new Error('the mesher was terminated');
          }
          this.worker = w;
          w.unref();
          return w;
        },
        (e) => {
          this.starting = null;
          throw e;
        },
      );
    }
    return this.starting;
  }

  /** Drops the current worker (after a crash, a trap or a hang); the next job starts one. */
  dropWorker() {
    const w = this.worker;
    this.worker = null;
    if (w !== null) w.terminate();
  }

  onMessage(m) {
    const job = this.job;
    if (job !== null && m && m.id === job.id) job.handle(m);
  }

  onCrash(reason) {
    this.dropWorker();
    const job = this.job;
    if (job !== null) {
      job.fail(new Error(`the delmesh worker stopped unexpectedly (${reason}); a new worker is started for the next run`));
    }
  }

  /**
   * Meshes in the worker. See `mesh()` in js/index.js for options and callbacks.
   * @returns {Promise<MeshResult>}
   */
  mesh(options, callbacks = {}) {
    const state = { started: false };
    const run = this.queue.then(() => this.runJob(options, callbacks, state));
    this.queue = run.catch(() => {});
    const { signal } = callbacks;
    if (!signal) return run;
    // While it waits for the jobs before it, an aborted job rejects at once (and will not
    // run); once started, its own abort handling (cancel, then the grace period) decides.
    return new Promise((resolve, reject) => {
      const onAbort = () => {
        if (!state.started) reject(abortError(signal));
      };
      signal.addEventListener('abort', onAbort, { once: true });
      run.then(resolve, reject).finally(() => signal.removeEventListener('abort', onAbort));
    });
  }

  async runJob(options, { onProgress, onWarning, onSnapshot, snapshotEveryMs, signal }, state = { started: false }) {
    state.started = true;
    if (this.terminated) throw new Error('the mesher was terminated: create another with createMesher()');
    if (signal && signal.aborted) throw abortError(signal);
    const prepared = await optionsForWorker(options);
    const w = await this.ensureWorker();
    if (signal && signal.aborted) throw abortError(signal);
    const id = this.nextId++;
    return new Promise((resolve, reject) => {
      let timer = null;
      let settled = false;
      const settle = (f, v) => {
        if (settled) return;
        settled = true;
        if (timer !== null) clearTimeout(timer);
        if (signal) signal.removeEventListener('abort', onAbort);
        if (this.job === job) this.job = null;
        if (this.worker !== null) this.worker.unref();
        f(v);
      };
      // A callback of the caller's that throws stops the job like an abort would.
      const callHook = (name, fn, arg) => {
        if (typeof fn !== 'function') return;
        try {
          fn(arg);
        } catch (e) {
          this.cancel(id);
          settle(reject, new Error(`${name} threw: ${messageOf(e)}`, { cause: e }));
        }
      };
      const onAbort = () => {
        this.cancel(id);
        // A callback that hangs never lets the worker see the cancel: terminate it.
        timer = setTimeout(() => {
          if (settled) return;
          if (this.worker === w) this.dropWorker();
          settle(
            reject,
            abortError(signal, `the worker did not stop within ${this.abortGraceMs} ms (a callback may hang), so it was terminated`),
          );
        }, this.abortGraceMs);
      };
      const job = {
        id,
        handle: (m) => {
          switch (m.type) {
            case msg.PROGRESS:
              callHook('onProgress', onProgress, m.progress);
              break;
            case msg.WARNING:
              callHook('onWarning', onWarning, m.message);
              break;
            case msg.SNAPSHOT:
              callHook('onSnapshot', onSnapshot, m.snapshot);
              break;
            case msg.DONE:
              settle(resolve, new MeshResult(m.data));
              break;
            case msg.BUDGET:
              settle(reject, new BudgetExceededError(m.message, new MeshResult(m.data)));
              break;
            case msg.ABORTED:
              settle(reject, abortError(signal, undefined, m.data ? new MeshResult(m.data) : undefined));
              break;
            case msg.ERROR:
              if (m.fatal) this.dropWorker();
              settle(reject, new Error(m.fatal ? `${m.message}; a new worker is started for the next run` : m.message));
              break;
            default:
          }
        },
        fail: (e) => settle(reject, e),
      };
      this.job = job;
      if (signal) signal.addEventListener('abort', onAbort, { once: true });
      w.ref();
      try {
        const every = typeof onSnapshot === 'function' ? (snapshotEveryMs === undefined ? 1000 : snapshotEveryMs) : undefined;
        w.post({ type: msg.MESH, id, options: prepared, snapshotEveryMs: every });
      } catch (e) {
        settle(reject, new Error(`these options cannot be sent to a worker: ${messageOf(e)}`, { cause: e }));
      }
    });
  }

  cancel(id) {
    if (this.worker !== null) {
      try {
        this.worker.post({ type: msg.CANCEL, id });
      } catch {
        // A worker that is gone has stopped anyway.
      }
    }
  }

  /** Stops the worker; the running job and those waiting reject. */
  terminate() {
    if (this.terminated) return;
    this.terminated = true;
    const job = this.job;
    this.dropWorker();
    if (job !== null) job.fail(new Error('the mesher was terminated'));
  }
}
