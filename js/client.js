// The main thread's side of a worker: starts it (a module Web Worker in browsers,
// worker_threads in Node) with the page's compiled wasm module, sends jobs one at a time,
// turns its messages into callbacks and promise settlements, and replaces it after a crash,
// a trap or a hang.

import { isNode, importNodeBuiltin } from './env.js';
import { abortError, BudgetExceededError, DelmeshError, fromBinding, messageOf, optionError } from './errors.js';
import { optionsForWorker } from './domain.js';
import { MeshResult } from './result.js';
import { compiledModule, loadWasm } from './wasm.js';
import * as msg from './protocol.js';
import { DomainHandle, checkHandle, handleForWorker, isHandle } from './loaded.js';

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
 * worker does not keep the process alive), and two callbacks set by the owner. Its first
 * message hands it the compiled wasm `module`.
 */
async function startWorker(onMessage, onCrash, module) {
  const w = await createWorker(onMessage, onCrash);
  w.post({ type: msg.INIT, module });
  return w;
}

async function createWorker(onMessage, onCrash) {
  if (isNode) {
    const { Worker } = await importNodeBuiltin('node:worker_threads');
    const w = new Worker(new URL('./worker.js', import.meta.url), { execArgv: workerExecArgv(process.execArgv) });
    w.on('message', onMessage);
    w.on('error', (e) => onCrash(`it threw ${messageOf(e)}`));
    w.on('messageerror', (e) => onCrash(`a message could not be read: ${messageOf(e)}`));
    w.on('exit', (code) => onCrash(`it exited with code ${code}`));
    return {
      post: (m, transfer) => w.postMessage(m, transfer || []),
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
    throw new DelmeshError('UNSUPPORTED_ENVIRONMENT', 'worker: true, but this environment has no Worker: pass worker: false');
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
    post: (m, transfer) => w.postMessage(m, transfer || []),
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
      throw optionError(`abortGraceMs must be a non-negative number of milliseconds, got ${typeof grace === 'number' ? grace : typeof grace === 'string' ? JSON.stringify(grace) : `a value of type ${typeof grace}`}`);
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
      this.starting = compiledModule()
        .then((module) =>
          startWorker(
            (m) => this.onMessage(m),
            (reason) => this.onCrash(reason),
            module,
          ),
        )
        .then(
        (w) => {
          this.starting = null;
          if (this.terminated) {
            w.terminate();
            throw terminatedError();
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
      job.fail(
        new DelmeshError('WORKER_FAILED', `the delmesh worker stopped unexpectedly (${reason}); a new worker is started for the next run`),
      );
    }
  }

  /**
   * Meshes in the worker. See `mesh()` in js/index.js for options and callbacks.
   *
   * The promise settles when the worker answers, except after an abort: then it rejects at
   * once, while the worker stops at its next step (or is terminated after `abortGraceMs`);
   * the next call waits for that.
   * @returns {Promise<MeshResult>}
   */
  mesh(options, callbacks = {}) {
    if (options !== null && typeof options === 'object' && isHandle(options.domain)) {
      try {
        checkHandle(options.domain, this);
      } catch (e) {
        return Promise.reject(e);
      }
    }
    const state = { started: false };
    const job = this.queue.then(() => this.startJob(options, callbacks, state));
    // The next job starts when the worker is free again, not when this one's promise settles.
    this.queue = job.then(
      (j) => j.free,
      () => {},
    );
    const run = job.then((j) => j.result);
    const { signal } = callbacks;
    if (!signal) return run;
    // While it waits for the jobs before it, an aborted job rejects at once (and will not
    // run); once started, its own abort handling decides.
    return new Promise((resolve, reject) => {
      const onAbort = () => {
        if (!state.started) reject(abortError(signal));
      };
      signal.addEventListener('abort', onAbort, { once: true });
      run.then(resolve, reject).finally(() => signal.removeEventListener('abort', onAbort));
    });
  }

  /**
   * Starts one job: `{ result, free }`, the caller's promise and one that resolves when the
   * worker is free for the next job (it never rejects).
   */
  async startJob(options, callbacks, state) {
    state.started = true;
    let result;
    let free = Promise.resolve();
    try {
      const r = await this.runJob(options, callbacks);
      result = r.result;
      free = r.free;
    } catch (e) {
      result = Promise.reject(e);
    }
    result.catch(() => {}); // handled by the caller of mesh(); not an unhandled rejection here
    return { result, free };
  }

  async runJob(options, { onProgress, onWarning, onSnapshot, snapshotEveryMs, signal, transfer }) {
    if (this.terminated) throw terminatedError('create another with createMesher()');
    if (signal && signal.aborted) throw abortError(signal);
    let prepared = await optionsForWorker(options);
    const w = await this.ensureWorker();
    if (signal && signal.aborted) throw abortError(signal);
    if (isHandle(options.domain)) prepared = { ...prepared, domain: handleForWorker(options.domain, w) };
    const id = this.nextId++;
    let markFree;
    const free = new Promise((r) => {
      markFree = r;
    });
    const result = new Promise((resolve, reject) => {
      let timer = null;
      let settled = false;
      let finished = false;
      const settle = (f, v) => {
        if (settled) return;
        settled = true;
        if (signal) signal.removeEventListener('abort', onAbort);
        f(v);
      };
      // The worker is done with this job (it answered, crashed or was terminated).
      const finish = () => {
        if (finished) return;
        finished = true;
        if (timer !== null) clearTimeout(timer);
        if (this.job === job) this.job = null;
        if (this.worker !== null) this.worker.unref();
        markFree();
      };
      const end = (f, v) => {
        settle(f, v);
        finish();
      };
      // A callback of the caller's that throws stops the job like an abort would.
      const callHook = (name, fn, arg) => {
        if (typeof fn !== 'function' || settled) return;
        try {
          fn(arg);
        } catch (e) {
          this.cancel(id);
          settle(reject, new DelmeshError('CALLBACK_FAILED', `${name} threw: ${messageOf(e)}`, { cause: e }));
          graceTimer();
        }
      };
      // A job that does not stop within the grace period (a callback that hangs never lets the
      // worker see the cancel) loses its worker.
      const graceTimer = () => {
        if (timer !== null) return;
        timer = setTimeout(() => {
          if (finished) return;
          if (this.worker === w) this.dropWorker();
          settle(reject, abortError(signal, `the worker did not stop within ${this.abortGraceMs} ms, so it was terminated`));
          finish();
        }, this.abortGraceMs);
      };
      // The phase of the last progress: an abort during the optimization stages waits (within
      // the grace period) for the worker's answer, which carries the mesh of that moment.
      let phase = 'init';
      const onAbort = () => {
        this.cancel(id);
        if (phase !== 'optimize') settle(reject, abortError(signal));
        graceTimer();
      };
      const job = {
        id,
        handle: (m) => {
          switch (m.type) {
            case msg.PROGRESS:
              phase = m.progress.phase;
              callHook('onProgress', onProgress, m.progress);
              break;
            case msg.WARNING:
              callHook('onWarning', onWarning, m.message);
              break;
            case msg.SNAPSHOT:
              callHook('onSnapshot', onSnapshot, m.snapshot);
              break;
            // The result's writers run in this thread's wasm instance: it is loaded (once)
            // before the result is handed out; if it cannot be, the writers say why.
            case msg.DONE:
              loadWasm()
                .catch(() => {})
                .then(() => end(resolve, new MeshResult(m.data)));
              break;
            case msg.BUDGET:
              loadWasm()
                .catch(() => {})
                .then(() => end(reject, new BudgetExceededError(m.message, new MeshResult(m.data))));
              break;
            case msg.ABORTED:
              if (m.data) {
                // Cancelled during the optimization stages: the mesh of that moment.
                loadWasm()
                  .catch(() => {})
                  .then(() => end(reject, abortError(signal, undefined, new MeshResult(m.data))));
              } else {
                end(reject, abortError(signal));
              }
              break;
            case msg.ERROR: {
              if (m.fatal) this.dropWorker();
              const e = fromBinding(m);
              if (m.fatal) e.message += '; a new worker is started for the next run';
              end(reject, e);
              break;
            }
            default:
          }
        },
        fail: (e) => end(reject, e),
      };
      this.job = job;
      if (signal) signal.addEventListener('abort', onAbort, { once: true });
      w.ref();
      try {
        const every = typeof onSnapshot === 'function' ? (snapshotEveryMs === undefined ? 1000 : snapshotEveryMs) : undefined;
        w.post({ type: msg.MESH, id, options: prepared, snapshotEveryMs: every }, transfer ? msg.transferListOfInput(prepared) : []);
      } catch (e) {
        end(reject, new DelmeshError('INVALID_OPTION', `these options cannot be sent to a worker: ${messageOf(e)}`, { cause: e }));
      }
    });
    return { result, free };
  }

  /**
   * Builds a domain in the worker and keeps it there (js/loaded.js): one job in the queue.
   * `options`: `{ features, relativeErrorBound }`, the options that shape a domain.
   * @returns {Promise<DomainHandle>}
   */
  load(domain, options = {}) {
    const run = this.queue.then(() => this.runLoad(domain, options));
    this.queue = run.then(
      () => {},
      () => {},
    );
    return run;
  }

  async runLoad(domain, options) {
    if (this.terminated) throw terminatedError('create another with createMesher()');
    if (options === null || typeof options !== 'object') {
      throw optionError('load(domain, options): options must be an object { features, relativeErrorBound }');
    }
    for (const k of Object.keys(options)) {
      if (k !== 'features' && k !== 'relativeErrorBound') {
        throw optionError(`unknown key ${k} in load()'s options (known: features, relativeErrorBound; criteria and the rest go to mesh())`);
      }
    }
    if (isHandle(domain) || (domain !== null && typeof domain === 'object' && domain.loaded !== undefined)) {
      throw optionError('load(domain): this domain is loaded already: mesh it as it is');
    }
    const prepared = await optionsForWorker({ ...options, domain });
    const w = await this.ensureWorker();
    const id = this.nextId++;
    return new Promise((resolve, reject) => {
      const end = (f, v) => {
        if (this.job === job) this.job = null;
        if (this.worker !== null) this.worker.unref();
        f(v);
      };
      const job = {
        id,
        handle: (m) => {
          if (m.type === msg.LOADED) {
            end(resolve, new DomainHandle(this, w, m.loaded, prepared.domain.module));
          } else if (m.type === msg.ERROR) {
            if (m.fatal) this.dropWorker();
            const e = fromBinding(m);
            if (m.fatal) e.message += '; a new worker is started for the next run';
            end(reject, e);
          }
        },
        fail: (e) => end(reject, e),
      };
      this.job = job;
      w.ref();
      try {
        w.post({ type: msg.LOAD, id, options: prepared });
      } catch (e) {
        end(reject, new DelmeshError('INVALID_OPTION', `this domain cannot be sent to a worker: ${messageOf(e)}`, { cause: e }));
      }
    });
  }

  /** Frees loaded domain `id` in `worker`, after the jobs queued before (js/loaded.js). */
  disposeLoaded(worker, id) {
    this.queue = this.queue.then(() => {
      if (this.worker === worker) {
        try {
          worker.post({ type: msg.DISPOSE, loaded: id });
        } catch {
          // A worker that is gone has freed everything.
        }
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
    if (job !== null) job.fail(terminatedError());
  }
}

/** The rejection of a job whose mesher was terminated. */
function terminatedError(hint) {
  return new DelmeshError('TERMINATED', hint ? `the mesher was terminated: ${hint}` : 'the mesher was terminated');
}
