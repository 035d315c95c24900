// Domains that stay: `mesher.load(domain, options)` builds a domain once in the worker;
// `mesher.mesh({ domain: handle, criteria })` meshes it again with new criteria (no time in
// the domain phase) and gives the mesh a plain call gives; `handle.dispose()` frees it.

import test from 'node:test';
import assert from 'node:assert/strict';
import { readFileSync } from 'node:fs';
import { join } from 'node:path';
import { createMesher, mesh, DomainHandle } from '../../js/index.js';
import { COARSE, ROOT, moduleUrl, rejection, sameArrays } from './helpers.mjs';

const fandisk = () => new Uint8Array(readFileSync(join(ROOT, 'tests/data/fandisk.off')));
// The perturber is most of a fandisk run's time and not what is tested here.
const NO_PERTURB = { perturb: false };
const sizes = (h) => ({ facetAngle: 25, facetSize: h, facetDistance: 0.008, cellRadiusEdgeRatio: 3, cellSize: h, edgeSize: h });

test('a loaded fandisk meshes at two sizes as plain calls do; the second call spends no time on the domain', async () => {
  const m = createMesher();
  try {
    const h = await m.load({ surface: fandisk(), name: 'fandisk.off' }, { features: true });
    assert.ok(h instanceof DomainHandle);
    assert.ok(h.timeS.domain > 0, `built in ${h.timeS.domain} s`);
    assert.ok(h.polylines > 10, `${h.polylines} feature curves`);
    const a = await m.mesh({ domain: h, optimize: NO_PERTURB, criteria: sizes(0.12) });
    const b = await m.mesh({ domain: h, optimize: NO_PERTURB, criteria: sizes(0.09) });
    // The first mesh of a loaded domain reports the time spent building it, later ones none.
    assert.equal(a.stats.timeS.domain, h.timeS.domain);
    assert.equal(b.stats.timeS.domain, 0);
    assert.ok(b.stats.vertices > a.stats.vertices, `${a.stats.vertices} then ${b.stats.vertices} vertices`);
    const plainA = await m.mesh({ domain: { surface: fandisk(), name: 'fandisk.off' }, features: true, optimize: NO_PERTURB, criteria: sizes(0.12) });
    const plainB = await m.mesh({ domain: { surface: fandisk(), name: 'fandisk.off' }, features: true, optimize: NO_PERTURB, criteria: sizes(0.09) });
    assert.ok(plainB.stats.timeS.domain > 0);
    sameArrays(assert, a, plainA);
    sameArrays(assert, b, plainB);
    for (const k of ['featureEdges', 'edgeLabels']) assert.deepEqual([...b[k]], [...plainB[k]], k);
    assert.deepEqual(b.warnings, plainB.warnings);
    // Disposed: a later use is a clear error, and the worker has freed it.
    h.dispose();
    assert.equal(h.disposed, true);
    h.dispose(); // again: nothing
    const e = await rejection(m.mesh({ domain: h, optimize: NO_PERTURB, criteria: sizes(0.12) }));
    assert.equal(e.code, 'INVALID_OPTION');
    assert.match(e.message, /loaded domain that was disposed/);
    const gone = await rejection(m.mesh({ domain: { loaded: h.id }, optimize: NO_PERTURB, criteria: sizes(0.12) }));
    assert.equal(gone.code, 'INVALID_OPTION');
    assert.match(gone.message, new RegExp(`no loaded domain ${h.id} in this instance: it was disposed`));
  } finally {
    m.terminate();
  }
});

test('load: source and implicit domains; options that shape the domain go to load; handles stay with their mesher', async () => {
  const m = createMesher();
  const other = createMesher();
  try {
    const src = { source: 'return x*x/1.5 + y*y + z*z - 1', boundingRadius: 2 };
    const h = await m.load(src);
    sameArrays(assert, await m.mesh({ domain: h, criteria: COARSE }), await m.mesh({ domain: src, criteria: COARSE }));
    // Sizing code with a loaded domain.
    const sized = { ...COARSE, cellSize: { source: 'return 0.06 + 0.1 * Math.abs(x)' } };
    sameArrays(assert, await m.mesh({ domain: h, criteria: sized }), await m.mesh({ domain: src, criteria: sized }));
    let e = await rejection(m.mesh({ domain: h, criteria: COARSE, features: true }));
    assert.equal(e.code, 'INVALID_OPTION');
    assert.match(e.message, /options\.features shapes the domain/);
    e = await rejection(m.mesh({ domain: h, criteria: COARSE, relativeErrorBound: 1e-4 }));
    assert.match(e.message, /options\.relativeErrorBound shapes the domain/);
    e = await rejection(other.mesh({ domain: h, criteria: COARSE }));
    assert.match(e.message, /loaded by another mesher/);
    e = await rejection(mesh({ domain: h, criteria: COARSE }));
    assert.match(e.message, /lives in its mesher's worker/);
    e = await rejection(m.load({ implicit: 'sphere' }, { criteria: COARSE }));
    assert.match(e.message, /unknown key criteria in load\(\)'s options/);
    e = await rejection(m.load({ implicit: 'nope' }));
    assert.equal(e.code, 'INVALID_OPTION');
    e = await rejection(m.load({ implicit: 'sphere' }, { features: true }));
    assert.match(e.message, /features: true .* detects the creases of surface domains/);
    const s = await m.load({ implicit: 'sphere' });
    sameArrays(assert, await m.mesh({ domain: s, criteria: COARSE }), await mesh({ domain: { implicit: 'sphere' }, criteria: COARSE }));
    assert.notEqual(s.id, h.id);
    // A mesh asked for before dispose() runs; one after it is refused.
    const before = m.mesh({ domain: s, criteria: COARSE });
    s.dispose();
    assert.ok((await before).stats.vertices > 0);
    e = await rejection(m.mesh({ domain: s, criteria: COARSE }));
    assert.match(e.message, /disposed/);
  } finally {
    m.terminate();
    other.terminate();
  }
});

test('a loaded domain goes with its worker: after a crash its handle says to load it again', async () => {
  const m = createMesher();
  try {
    const h = await m.load({ implicit: 'sphere' });
    const exit = moduleUrl('export const f = (x, y, z) => { process.exit(7); };');
    const crashed = await rejection(m.mesh({ domain: { module: exit, boundingRadius: 2 } }));
    assert.match(crashed.message, /exited with code 7/);
    const e = await rejection(m.mesh({ domain: h, criteria: COARSE }));
    assert.equal(e.code, 'INVALID_OPTION');
    assert.match(e.message, /loaded domain whose worker stopped .*load the domain again/);
    // Loaded again in the new worker, it meshes.
    const again = await m.load({ implicit: 'sphere' });
    assert.ok((await m.mesh({ domain: again, criteria: COARSE })).stats.vertices > 0);
  } finally {
    m.terminate();
  }
});
