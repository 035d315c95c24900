// Loads the wasm-bindgen module (pkg/, built by wasm-pack --target web) once per thread.

import init, * as binding from '../pkg/delmesh.js';
import { isNode, importNodeBuiltin } from './env.js';

// Written out here, with a literal path, so that bundlers (Vite, webpack, esbuild) see it and
// emit the .wasm file as an asset.
const WASM_URL = new URL('../pkg/delmesh_bg.wasm', import.meta.url);

let loading = null;
let poisoned = null;
let loaded = false;

/**
 * The initialised binding (`Mesher`, `version`, `implicitShapes`, `wasmMemoryMb`): the first
 * call fetches (browser) or reads (Node) `delmesh_bg.wasm` next to the glue code.
 * @returns {Promise<typeof binding>}
 * @throws {Error} when the .wasm file cannot be loaded or compiled, naming its URL.
 */
export function loadWasm() {
  if (poisoned !== null) {
    return Promise.reject(new Error(poisoned));
  }
  if (loading === null) {
    loading = (async () => {
      try {
        let source = WASM_URL;
        if (isNode && WASM_URL.protocol === 'file:') {
          const fs = await importNodeBuiltin('node:fs/promises');
          source = await fs.readFile(WASM_URL);
        }
        await init({ module_or_path: source });
        loaded = true;
      } catch (e) {
        loading = null;
        throw new Error(`delmesh: could not load ${WASM_URL.href}: ${e && e.message ? e.message : e}`, { cause: e });
      }
      return binding;
    })();
  }
  return loading;
}

/**
 * The binding, when `loadWasm()` has finished in this thread (the result's writers call it
 * synchronously).
 * @returns {typeof binding}
 * @throws {Error} when it is not loaded (or unusable after a trap), saying what to do.
 */
export function loadedBinding() {
  if (poisoned !== null) throw new Error(poisoned);
  if (!loaded) {
    throw new Error(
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
