// Under "script-src 'self' 'wasm-unsafe-eval'": `source` needs eval and is refused with a
// message that points at `module`; `module` and built-in shapes work, in a worker and not.
import { mesh } from './node_modules/delmesh/js/index.js';

const results = [];
const COARSE = { facetAngle: 30, facetSize: 0.1, facetDistance: 0.02, cellRadiusEdgeRatio: 2, cellSize: 0.1 };

async function check(name, fn) {
  try {
    results.push({ name, ok: true, detail: String((await fn()) || '') });
  } catch (e) {
    results.push({ name, ok: false, detail: `${e && e.name}: ${e && e.message}` });
  }
}

async function rejection(p) {
  try {
    await p;
  } catch (e) {
    return e;
  }
  throw new Error('expected a rejection');
}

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
