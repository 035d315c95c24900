// The worker's side of loaded domains (js/loaded.js): 'load' builds a domain with the
// binding's loadDomain and answers with its id; 'dispose' frees it. Both run in the worker's
// job queue (js/worker.js), in order with the meshes.

import { loadWasm, isTrap, takePanicMessage } from './wasm.js';
import { optionsForBinding } from './domain.js';
import { messageOf } from './errors.js';
import * as msg from './protocol.js';

/** Builds `options.domain` (source compiled, module imported) and keeps it; posts the answer. */
export async function loadDomain(id, options, post) {
  try {
    const binding = await loadWasm();
    const o = await optionsForBinding(options);
    const args = { domain: o.domain };
    for (const k of ['features', 'relativeErrorBound']) if (o[k] !== undefined) args[k] = o[k];
    let loaded;
    try {
      loaded = binding.loadDomain(args);
    } catch (e) {
      if (!isTrap(e)) throw e;
      const panic = takePanicMessage();
      post({
        type: msg.ERROR,
        id,
        code: 'INTERNAL',
        message: `delmesh: internal error, the WebAssembly module trapped while loading the domain: ${panic ? `${panic} (${messageOf(e)})` : messageOf(e)}. This is a bug: please report it`,
        fatal: true,
      });
      return;
    }
    post({ type: msg.LOADED, id, loaded });
  } catch (e) {
    post({ type: msg.ERROR, id, message: messageOf(e), code: e && e.code, details: e && e.details, fatal: false });
  }
}

/** Frees loaded domain `loaded` (nothing when it is gone already). */
export async function disposeDomain(loaded) {
  try {
    (await loadWasm()).disposeDomain(loaded);
  } catch {
    // No binding: nothing was loaded.
  }
}
