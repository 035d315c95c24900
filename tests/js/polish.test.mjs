// Boundary vertices of JavaScript function domains on the zero set (issue 21 item 7): the
// point found by bisection is polished to the function's zero (Brent's method on the same
// segment; batches run it in lock step), so every boundary vertex is within 1e-12 of the
// unit sphere relative to the bounding radius (bisection alone: 1e-3).

import test from 'node:test';
import assert from 'node:assert/strict';
import { mesh } from '../../js/index.js';
import { COARSE, sphereF } from './helpers.mjs';

/** The largest | |x| - 1 | of the boundary vertices (dimension 2), and their number. */
function worstOnSphere(r) {
  let worst = 0;
  let n = 0;
  for (let i = 0; i < r.vertexDimensions.length; i++) {
    if (r.vertexDimensions[i] !== 2) continue;
    const [x, y, z] = r.positions.subarray(3 * i, 3 * i + 3);
    worst = Math.max(worst, Math.abs(Math.sqrt(x * x + y * y + z * z) - 1));
    n++;
  }
  return { worst, n };
}

const batch = (p, out) => {
  for (let i = 0; i < out.length; i++) out[i] = sphereF(p[3 * i], p[3 * i + 1], p[3 * i + 2]);
};

for (const [name, domain, worker] of [
  ['function', { function: sphereF, boundingRadius: 2 }, false],
  ['batch', { batch, boundingRadius: 2 }, false],
  ['source (in a worker)', { source: 'return x*x + y*y + z*z - 1', boundingRadius: 2 }, true],
]) {
  test(`a JS ${name} domain's boundary vertices lie on the zero set`, async () => {
    const r = await mesh({ domain, criteria: COARSE, seed: 1 }, { worker });
    const { worst, n } = worstOnSphere(r);
    assert.ok(n > 300, `${n} boundary vertices`);
    assert.ok(worst <= 1e-12 * 2, `a boundary vertex is ${worst} off the sphere`);
  });
}

test('a JS label domain keeps bisection (within its bound, not on the sphere)', async () => {
  const label = (x, y, z) => (sphereF(x, y, z) < 0 ? 1 : 0);
  const r = await mesh({ domain: { label, boundingRadius: 2 }, criteria: COARSE, seed: 1 });
  const { worst } = worstOnSphere(r);
  assert.ok(worst <= 2e-3 + 1e-9 && worst > 1e-9, `${worst}`);
});
