// Loads the wasm-bindgen module (pkg/, built by wasm-pack --target web): compiled once per
// page (or Node process) and instantiated once per thread.
//
// The main thread compiles `delmesh_bg.wasm` the first time anything needs it and keeps the
// `WebAssembly.Module`; every worker the package starts receives that module in its first
// message (js/protocol.js, INIT) and only instantiates it, so a page that meshes many times,
// in workers or not, fetches and compiles the 800 KB module once.

import init, * as binding from '../pkg/delmesh.js';
import { isNode, importNodeBuiltin } from './env.js';
import { DelmeshError, messageOf } from './errors.js';

// Written out here, with a literal path, so that bundlers (Vite, webpack, esbuild) see it and
// emit the .wasm file as an asset.
const WASM_URL = new URL('../pkg/delmesh_bg.wasm', import.meta.url);

let compiling = null;
let given = null;
let loading = null;
let poisoned = null;
let loaded = false;
let lastPanic;

function loadError(e) {
  return new DelmeshError('UNSUPPORTED_ENVIRONMENT', `delmesh: could not load ${WASM_URL.href}: ${messageOf(e)}`, { cause: e });
}

async function compile() {
  if (isNode && WASM_URL.protocol === 'file:') {
    const fs = await importNodeBuiltin('node:fs/promises');
    return WebAssembly.compile(await fs.readFile(WASM_URL));
  }
  const response = await fetch(WASM_URL);
  if (!response.ok) throw new Error(`HTTP ${response.status} ${response.statusText}`);
  const type = response.headers.get('Content-Type') || '';
  // Streaming compilation needs the right MIME type; a server without it still works.
  if (typeof WebAssembly.compileStreaming === 'function' && type.split(';')[0].trim() === 'application/wasm') {
    return WebAssembly.compileStreaming(response);
  }
  return WebAssembly.compile(await response.arrayBuffer());
}

/**
 * The compiled module (a `WebAssembly.Module`), compiled on first use and kept: the one a
 * worker was handed, or this thread's own.
 * @returns {Promise<WebAssembly.Module>}
 * @throws {DelmeshError} `UNSUPPORTED_ENVIRONMENT` when the file cannot be fetched or compiled
 *   (its URL is named)
 */
export function compiledModule() {
  if (given !== null) return Promise.resolve(given);
  if (compiling === null) {
    compiling = compile().catch((e) => {
      compiling = null;
      throw loadError(e);
    });
  }
  return compiling;
}

/**
 * Hands this thread a module compiled elsewhere (a worker gets the main thread's), to be used
 * instead of compiling its own. Call before anything loads the binding.
 * @param {WebAssembly.Module} module
 */
export function useCompiledModule(module) {
  if (module instanceof WebAssembly.Module) given = module;
}

/**
 * The initialised binding (`Mesher`, `version`, `implicitShapes`, `wasmMemoryMb`, ...): the
 * first call instantiates the compiled module in this thread.
 * @returns {Promise<typeof binding>}
 * @throws {DelmeshError} `UNSUPPORTED_ENVIRONMENT` when the .wasm file cannot be loaded or
 *   compiled, naming its URL; `INTERNAL` after a trap in this thread
 */
export function loadWasm() {
  if (poisoned !== null) {
    return Promise.reject(new DelmeshError('INTERNAL', poisoned));
  }
  if (loading === null) {
    loading = (async () => {
      try {
        const module = await compiledModule();
        await init({ module_or_path: module });
        loaded = true;
      } catch (e) {
        loading = null;
        throw e instanceof DelmeshError ? e : loadError(e);
      }
      // The panic hook hands a panic's message here before the module traps.
      binding.setPanicHandler((m) => {
        lastPanic = m;
      });
      return binding;
    })();
  }
  return loading;
}

/** The message of the last Rust panic in this thread, once (undefined if none). */
export function takePanicMessage() {
  const m = lastPanic;
  lastPanic = undefined;
  return m;
}

/**
 * The binding, when `loadWasm()` has finished in this thread (the result's writers call it
 * synchronously).
 * @returns {typeof binding}
 * @throws {Error} when it is not loaded (or unusable after a trap), saying what to do.
 */
export function loadedBinding() {
  if (poisoned !== null) throw new DelmeshError('INTERNAL', poisoned);
  if (!loaded) {
    throw new DelmeshError(
      'UNSUPPORTED_ENVIRONMENT',
      "delmesh: the WebAssembly module is not loaded in this thread, and the result's writers run in it: " +
        'await version() (or a mesh() call) here first',
    );
  }
  return binding;
}

/**
 * After a trap (a Rust panic: a bug) this thread's wasm instance may hold broken state, and
 * wasm-bindgen's glue cannot instantiate a second one: later calls in this thread reject with
 * `message`. Workers are replaced instead.
 * @param {string} message
 */
export function poisonWasm(message) {
  poisoned = message;
}

/** True for an exception raised by the wasm engine itself (a trap), not by a binding. */
export function isTrap(e) {
  return typeof WebAssembly !== 'undefined' && e instanceof WebAssembly.RuntimeError;
}
