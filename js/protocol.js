// The messages between the main thread (js/client.js) and the worker (js/worker.js).
//
// A worker runs one job at a time, in the order the jobs arrive; every message carries the
// job's `id`.
//
// main -> worker
//   { type: 'init', module }        first, once: the page's compiled WebAssembly.Module, which
//                                   the worker instantiates instead of fetching and compiling
//   { type: 'mesh', id, options, snapshotEveryMs? }
//                                   options as the API takes them, with a `source`, `module`,
//                                   `implicit`, `surface` or `image` domain (a `module` URL
//                                   already absolute); with snapshotEveryMs (the caller has an
//                                   onSnapshot), the worker sends snapshots that often; with
//                                   transfer: true, the input's buffers are transferred
//   { type: 'cancel', id }          stop job `id` at the next step (or before it starts)
//   { type: 'load', id, options }   build `options.domain` (with `features`,
//                                   `relativeErrorBound`) and keep it (js/loaded.js); a job
//   { type: 'dispose', loaded }     free loaded domain `loaded` (after the jobs before it)
//
// worker -> main
//   { type: 'progress', id, progress }   after every step
//   { type: 'warning', id, message }     once per warning
//   { type: 'snapshot', id, snapshot }   the partial mesh, typed arrays transferred (js/run.js)
//   { type: 'done', id, data }           the mesh: typed arrays (transferred), stats, warnings
//   { type: 'budget', id, message, data } stopped at maxVertices / timeLimit / maxMemoryMb: partial mesh
//   { type: 'aborted', id, data? }       stopped after a 'cancel' (with the mesh when it was
//                                        cancelled during the optimization stages)
//   { type: 'loaded', id, loaded }       the answer to 'load': `{ id, warnings, timeS, polylines }`
//                                        (a mesh of `{ domain: { loaded: id } }` meshes it)
//   { type: 'error', id, message, code, details?, fatal }
//                                        invalid options, or a callback that failed, with the
//                                        DelmeshError's code and details; with fatal: true the
//                                        wasm module trapped (a bug) and the main thread
//                                        replaces the worker
//
// The mesh data's typed arrays are transferred, not copied: after posting, the worker's
// copies are detached. The file writers (toMedit, ...) run on the main thread over these
// arrays (the binding's stateless meshFile, js/result.js), so no wasm state outlives a job
// but the loaded domains, which 'dispose' frees.

import { ARRAY_KEYS, SNAPSHOT_ARRAY_KEYS } from './result.js';

export const INIT = 'init';
export const MESH = 'mesh';
export const CANCEL = 'cancel';
export const LOAD = 'load';
export const LOADED = 'loaded';
export const DISPOSE = 'dispose';
export const PROGRESS = 'progress';
export const WARNING = 'warning';
export const SNAPSHOT = 'snapshot';
export const DONE = 'done';
export const BUDGET = 'budget';
export const ABORTED = 'aborted';
export const ERROR = 'error';

/** The buffers to transfer with a snapshot (js/run.js). */
export function transferListOfSnapshot(s) {
  return SNAPSHOT_ARRAY_KEYS.map((k) => s[k].buffer).filter((b, i, all) => all.indexOf(b) === i);
}

/**
 * The buffers to transfer with a mesh data object: those of its typed arrays (each array
 * owns its buffer: the binding returns fresh copies).
 * @returns {ArrayBuffer[]}
 */
export function transferListOf(data) {
  const list = [];
  for (const k of ARRAY_KEYS) {
    const b = data[k] && data[k].buffer;
    if (b && !list.includes(b)) list.push(b);
  }
  return list;
}

/**
 * The buffers of the input arrays in mesh options (a surface's or an image's bytes, a
 * surface's `positions`, `indices`, `patches`), for `transfer: true`. Shared buffers are left
 * out (they are not copied anyway), each buffer is listed once.
 * @returns {ArrayBuffer[]}
 */
export function transferListOfInput(options) {
  const d = options.domain || {};
  const values = [];
  for (const key of ['surface', 'image']) {
    const v = d[key];
    if (v === undefined || v === null) continue;
    if (ArrayBuffer.isView(v) || v instanceof ArrayBuffer) values.push(v);
    else if (typeof v === 'object') values.push(v.positions, v.indices, v.patches);
  }
  const list = [];
  for (const v of values) {
    const b = v instanceof ArrayBuffer ? v : ArrayBuffer.isView(v) ? v.buffer : null;
    if (b instanceof ArrayBuffer && !list.includes(b)) list.push(b);
  }
  return list;
}
