// A module domain that makes the worker's binding panic for real (the binding's test export):
// the panic hook hands the message over, the module traps, and the browser tests check that
// the message reaches the caller and the worker is replaced. It runs inside the worker, so it
// patches that worker's binding only.
import { Mesher, __panicForTests } from './node_modules/delmesh/pkg/delmesh.js';

Mesher.prototype.step = function () {
  __panicForTests('a test panic');
};

export const f = (x, y, z) => x * x + y * y + z * z - 1;
