// The module worker: owns a wasm instance and runs jobs posted by js/client.js, one at a time.
// See js/protocol.js for the messages. Loaded in browsers as
// `new Worker(new URL('./worker.js', import.meta.url), { type: 'module' })` and in Node
// through worker_threads.
//
// No top-level await (bundlers may build workers as classic scripts), and the browser's
// message handler is installed synchronously, before any message can arrive.

import { runMesher } from './run.js';
import { loadWasm, useCompiledModule } from './wasm.js';
import { loadDomain, disposeDomain } from './worker_loaded.js';
import { isNode, importNodeBuiltin } from './env.js';
import { messageOf } from './errors.js';
import * as msg from './protocol.js';

/**
 * Milliseconds a step aims at: progress messages come about twenty times a second, and a
 * cancel is seen within about that long.
 */
const TARGET_STEP_MS = 50;

let post;
const cancelled = new Set();
let queue = Promise.resolve();

async function runJob(id, options, snapshotEveryMs) {
  // Cancels that came after their job ended.
  for (const c of cancelled) if (c < id) cancelled.delete(c);
  if (cancelled.has(id)) {
    cancelled.delete(id);
    post({ type: msg.ABORTED, id });
    return;
  }
  try {
    const r = await runMesher(options, {
      onProgress: (progress) => post({ type: msg.PROGRESS, id, progress }),
      onWarning: (message) => post({ type: msg.WARNING, id, message }),
      stopRequested: () => cancelled.has(id),
      targetStepMs: TARGET_STEP_MS,
      onSnapshot:
        snapshotEveryMs === undefined
          ? undefined
          : (snapshot) => post({ type: msg.SNAPSHOT, id, snapshot }, msg.transferListOfSnapshot(snapshot)),
      snapshotEveryMs,
    });
    if (r.outcome === 'aborted') {
      if (r.data) post({ type: msg.ABORTED, id, data: r.data }, msg.transferListOf(r.data));
      else post({ type: msg.ABORTED, id });
    } else if (r.outcome === 'budget') {
      post({ type: msg.BUDGET, id, message: r.message, data: r.data }, msg.transferListOf(r.data));
    } else {
      post({ type: msg.DONE, id, data: r.data }, msg.transferListOf(r.data));
    }
  } catch (e) {
    post({ type: msg.ERROR, id, message: messageOf(e), code: e && e.code, details: e && e.details, fatal: e && e.fatal === true });
  } finally {
    cancelled.delete(id);
  }
}

function onMessage(m) {
  if (m === null || typeof m !== 'object') return;
  if (m.type === msg.CANCEL) {
    cancelled.add(m.id);
  } else if (m.type === msg.INIT) {
    // Instantiate now, while the main thread prepares the first job; a failure is reported
    // by that job.
    useCompiledModule(m.module);
    loadWasm().catch(() => {});
  } else if (m.type === msg.MESH) {
    queue = queue.then(() => runJob(m.id, m.options, m.snapshotEveryMs));
  } else if (m.type === msg.LOAD) {
    queue = queue.then(() => loadDomain(m.id, m.options, post));
  } else if (m.type === msg.DISPOSE) {
    queue = queue.then(() => disposeDomain(m.loaded));
  }
}

if (!isNode) {
  post = (m, transfer) => self.postMessage(m, transfer || []);
  self.onmessage = (e) => onMessage(e.data);
} else {
  importNodeBuiltin('node:worker_threads').then(({ parentPort }) => {
    post = (m, transfer) => parentPort.postMessage(m, transfer || []);
    parentPort.on('message', onMessage);
  });
}

// The wasm module is instantiated from the compiled module of the INIT message, which comes
// first; a worker that got none compiles its own when its first job needs it.
