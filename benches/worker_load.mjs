// Re-meshing a loaded domain (issue 21, item 6): the whole call time of a worker mesher's
// first and second call on fandisk, interleaved, medians of REPS (default 3).
//
//   plain   mesher.mesh({ domain: { surface }, features: true, criteria })   (sends and builds)
//   first   mesher.load(surface, { features: true }) + mesher.mesh({ domain: handle, criteria })
//   second  mesher.mesh({ domain: handle, criteria })   (the same handle again)
//
// Usage: node benches/worker_load.mjs [facetSize] (default 0.04); NO_PERTURB=1 turns the
// perturber off (most of a default fandisk run's time, and noisy). A fresh mesher per
// repetition; each is warmed up by one small mesh first (V8 tiers wasm up in the background).

import { readFileSync } from 'node:fs';
import { createMesher } from '../js/index.js';

const h = Number(process.argv[2] || 0.04);
const reps = Number(process.env.REPS || 3);
const criteria = { facetSize: h };
const extra = process.env.NO_PERTURB ? { optimize: { perturb: false } } : {};
const bytes = readFileSync(new URL('../tests/data/fandisk.off', import.meta.url));
const surface = () => ({ surface: new Uint8Array(bytes), name: 'fandisk.off' });
const now = () => performance.now() / 1000;
const median = (a) => [...a].sort((x, y) => x - y)[Math.floor(a.length / 2)];

const times = { plain: [], first: [], second: [] };
const domainS = { plain: [], first: [], second: [] };
let vertices;
for (let k = 0; k < reps; k++) {
  const m = createMesher();
  await m.mesh({ domain: { implicit: 'sphere' }, criteria: { facetSize: 0.05, cellSize: 0.05 } });
  let t = now();
  const p = await m.mesh({ domain: surface(), features: true, criteria, ...extra });
  times.plain.push(now() - t);
  domainS.plain.push(p.stats.timeS.domain);
  t = now();
  const handle = await m.load(surface(), { features: true });
  const a = await m.mesh({ domain: handle, criteria, ...extra });
  times.first.push(now() - t);
  domainS.first.push(a.stats.timeS.domain);
  t = now();
  const b = await m.mesh({ domain: handle, criteria, ...extra });
  times.second.push(now() - t);
  domainS.second.push(b.stats.timeS.domain);
  vertices = b.stats.vertices;
  if (a.positions.length !== b.positions.length || p.positions.length !== b.positions.length) throw new Error('different meshes');
  handle.dispose();
  m.terminate();
}
for (const k of Object.keys(times)) {
  console.log(
    `${k.padEnd(7)} median ${median(times[k]).toFixed(3)} s (${times[k].map((x) => x.toFixed(3)).join(', ')}); ` +
      `timeS.domain median ${median(domainS[k]).toFixed(3)} s`,
  );
}
console.log(`fandisk, features: true, facetSize ${h}${extra.optimize ? ', no perturber' : ''}: ${vertices} vertices; second/first = ${(median(times.second) / median(times.first)).toFixed(3)}`);
