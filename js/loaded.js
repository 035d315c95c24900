// Domains that stay in a worker: `mesher.load(domain, options)` builds the domain once in the
// mesher's worker (a surface's tree, its features) and returns a DomainHandle;
// `mesher.mesh({ domain: handle, criteria })` meshes it again without sending or rebuilding
// it; `handle.dispose()` frees it. The worker keeps the domain in the binding's table
// (src/wasm/loaded.rs) under the handle's `id`; the worker receives `{ loaded: id }` as the
// domain.

import { DelmeshError, optionError } from './errors.js';

/** What only the package sees of a handle: its mesher, the worker holding it, its module. */
const internals = new WeakMap();

/**
 * A domain loaded in a worker-backed mesher's worker (see `createMesher().load`). Mesh it with
 * that mesher's `mesh({ domain: handle, criteria })`; free it with `dispose()`.
 */
export class DomainHandle {
  /**
   * @param {object} owner the WorkerMesher
   * @param {object} worker the worker that holds the domain
   * @param {{ id: number, warnings: string[], timeS: { domain: number }, polylines: number }} info
   * @param {string} [moduleUrl] the domain's module, for `{ module: true }` sizing
   */
  constructor(owner, worker, info, moduleUrl) {
    /** The domain's id in its worker. */
    this.id = info.id;
    /** The domain builder's warnings (each mesh of it reports them too). */
    this.warnings = info.warnings;
    /** Seconds the worker spent building the domain (`timeS.domain` of the first mesh of it). */
    this.timeS = { domain: info.timeS.domain };
    /** Feature curves protected (detected creases and given polylines). */
    this.polylines = info.polylines;
    internals.set(this, { owner, worker, moduleUrl, disposed: false });
  }

  /** True once `dispose()` was called (or its mesher terminated). */
  get disposed() {
    const i = internals.get(this);
    return i.disposed || i.owner.terminated;
  }

  /**
   * Frees the domain in the worker (after the jobs queued before this call). Later meshes of
   * this handle reject with `INVALID_OPTION`. Calling it again does nothing.
   */
  dispose() {
    const i = internals.get(this);
    if (i.disposed) return;
    i.disposed = true;
    i.owner.disposeLoaded(i.worker, this.id);
  }
}

/** Is `d` a DomainHandle? */
export const isHandle = (d) => d instanceof DomainHandle;

/** The domain's module URL of a handle (undefined when it was not a `{ module }` domain). */
export const handleModule = (h) => internals.get(h).moduleUrl;

/**
 * Checks, when a mesh is asked for, that `handle` can be meshed by `owner`.
 * @throws {DelmeshError} `INVALID_OPTION` for a disposed handle or one of another mesher
 */
export function checkHandle(handle, owner) {
  const i = internals.get(handle);
  if (i.owner !== owner) {
    throw optionError('options.domain is a domain loaded by another mesher: mesh it with the mesher whose load() returned it');
  }
  if (i.disposed) {
    throw optionError('options.domain is a loaded domain that was disposed (handle.dispose()): load the domain again');
  }
}

/**
 * The domain to post for `handle` to `worker`, its mesher's current worker.
 * @throws {DelmeshError} `INVALID_OPTION` for a handle whose worker stopped (crash, trap, an
 *   abort it did not honour): the domain went with it
 */
export function handleForWorker(handle, worker) {
  if (internals.get(handle).worker !== worker) {
    throw new DelmeshError(
      'INVALID_OPTION',
      'options.domain is a loaded domain whose worker stopped (it crashed, trapped or was replaced after an abort), ' +
        'and the domain went with it: load the domain again',
    );
  }
  return { loaded: handle.id };
}
