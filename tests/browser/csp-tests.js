// Under "script-src 'self' 'wasm-unsafe-eval'": `source` needs eval and is refused with a
// message that points at `module`; `module` and built-in shapes work, in a worker and not.
import { mesh } from './node_modules/delmesh/js/index.js';
import { results, check, rejection } from './checks.js';

const COARSE = { facetAngle: 30, facetSize: 0.1, facetDistance: 0.02, cellRadiusEdgeRatio: 2, cellSize: 0.1 };

for (const worker of [false, true]) {
  const where = worker ? 'worker' : 'page';
  await check(`CSP, ${where}: source is refused and points at module`, async () => {
    const e = await rejection(mesh({ domain: { source: 'return x*x + y*y + z*z - 1', boundingRadius: 2 }, criteria: COARSE }, { worker }));
    if (!/Content-Security-Policy/.test(e.message) || !/module/.test(e.message)) throw new Error(e.message);
    return e.message;
  });
  await check(`CSP, ${where}: a module domain works`, async () => {
    const r = await mesh({ domain: { module: './sphere-module.js' }, criteria: COARSE }, { worker });
    return `${r.stats.vertices} vertices`;
  });
  await check(`CSP, ${where}: a built-in shape works`, async () => {
    const r = await mesh({ domain: { implicit: 'torus' }, criteria: COARSE }, { worker });
    return `${r.stats.vertices} vertices`;
  });
}

window.__results = results;
