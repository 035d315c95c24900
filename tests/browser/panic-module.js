// A module domain that makes the worker's binding trap the way a Rust panic does (the panic
// hook prints, then the module hits `unreachable`): the browser tests check the worker is
// replaced. It runs inside the worker, so it patches that worker's binding only.
import { Mesher } from './node_modules/delmesh/pkg/delmesh.js';

Mesher.prototype.step = function () {
  console.error('panicked at src/refine/mod.rs:1:1:\na test panic');
  throw new WebAssembly.RuntimeError('unreachable');
};

export const f = (x, y, z) => x * x + y * y + z * z - 1;
