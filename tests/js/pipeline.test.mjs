// The binding drives the library's pipeline (issue 20): warnings carry their kinds, and the
// progress goes from refinement to the optimization stages to done.

import test from 'node:test';
import assert from 'node:assert/strict';
import { version } from '../../js/index.js';
import { Mesher } from '../../pkg/delmesh.js';
import { COARSE } from './helpers.mjs';

// Loads the module (the package initializes it once).
await version();

test('warningKinds() gives the kind of each warning, in the order of warnings()', async () => {
  // No size criterion (default sizes) and a facet angle above 30 (may not terminate).
  const m = new Mesher({ domain: { implicit: 'sphere' }, criteria: { facetAngle: 35 }, maxVertices: 3000 });
  let p;
  do p = m.step(100000);
  while (!p.done);
  const w = m.warnings();
  const k = m.warningKinds();
  assert.equal(k.length, w.length, JSON.stringify({ w, k }));
  assert.ok(k.includes('criteria') && k.includes('default_sizes'), JSON.stringify(k));
  assert.match(w[k.indexOf('default_sizes')], /no size criterion/);
  for (const x of k) assert.match(x, /^[a-z_]+$/);
  m.free();
});

test('the stages follow refinement: optimize while they run, then done with their statistics', async () => {
  const m = new Mesher({ domain: { implicit: 'sphere' }, criteria: COARSE, seed: 0 });
  const phases = [];
  let p;
  do {
    p = m.step(100000);
    if (phases.at(-1) !== p.phase) phases.push(p.phase);
  } while (!p.done);
  assert.equal(phases.at(-1), 'done', phases.join());
  assert.ok(phases.indexOf('optimize') > phases.indexOf('volume'), phases.join());
  // The last progress names the last stage; the statistics list the default stages.
  assert.equal(p.stage, 'exude');
  assert.equal(p.stages, 2);
  const s = m.stats();
  assert.deepEqual(s.stages.map((x) => x.stage), ['perturb', 'exude']);
  assert.equal(s.complete, true);
  assert.ok(s.optimizeS >= 0 && s.totalS >= s.refineS, JSON.stringify(s));
  m.free();
});
