// The kept-aside hostile set of issue 14 through the package (see tests/hostile_more.rs):
// further hostile and careless options and callbacks of the three classes. A result that does
// not match its input is an error or a loud warning; every run ends when its budget or its
// caller says so, optimization included; options are strict and say how to fix them, and an
// option that does not apply is an error or a warning, never silently ignored. The ones that
// were wrong on main (d2c51ed) say so.

import test from 'node:test';
import assert from 'node:assert/strict';
import { mesh, DelmeshError } from '../../js/index.js';
import { COARSE, rejection, sphereF } from './helpers.mjs';

async function rejects(options, patterns, code = undefined, callbacks = {}) {
  const e = await rejection(mesh(options, callbacks));
  assert.ok(e instanceof DelmeshError, `a DelmeshError, got ${e}`);
  for (const p of patterns) assert.match(e.message, p);
  assert.doesNotMatch(e.message, /unwrap|panicked|RuntimeError|\[object Object\]/);
  if (code) assert.equal(e.code, code, e.message);
  return e;
}

const spin = (ms) => {
  const t = performance.now() + ms;
  while (performance.now() < t);
};

const seconds = (t0) => (performance.now() - t0) / 1000;

// ----- 1. a result that does not match its input -------------------------------------------

test('built-in shapes are checked against their exact volumes', async () => {
  // Wrong on main: the built-in shapes declared no volume (nothing checked their meshes, and
  // a bySubdomain label they do not have was ignored).
  for (const implicit of ['sphere', 'ellipsoid', 'torus', 'nested_spheres']) {
    const r = await mesh({ domain: { implicit }, criteria: { ...COARSE, facetSize: 0.08, cellSize: 0.08, facetDistance: 0.01 } });
    assert.equal(r.stats.volumeMismatch, false, `${implicit}: ${JSON.stringify(r.warnings)}`);
    assert.ok(!r.warnings.some((w) => /does not match/.test(w)), `${implicit}: ${JSON.stringify(r.warnings)}`);
  }
  await rejects({ domain: { implicit: 'sphere' }, criteria: { ...COARSE, cellSize: { default: 0.1, bySubdomain: { 7: 0.05 } } } }, [
    /criteria\.cellSize\.bySubdomain = 7/,
    /subdomains: 1/,
  ]);
});

test('a function whose answers waver is an error, not a mesh of no one shape', async () => {
  // Wrong on main: complete, with no word.
  const noisy = (x, y, z) => sphereF(x, y, z) + (Math.random() - 0.5) * 0.2;
  await rejects({ domain: { function: noisy, boundingRadius: 2 }, criteria: COARSE }, [/answered differently for the same point/, /depend on the point only/]);
  // State kept between calls: the same.
  let calls = 0;
  const stateful = (x, y, z) => sphereF(x, y, z) + (calls++ % 2 ? 0.05 : -0.05);
  await rejects({ domain: { function: stateful, boundingRadius: 2, name: 'the stateful function' }, criteria: COARSE }, [/the stateful function/, /answered differently/]);
});

test('bounds far beyond what doubles resolve for their size are refused with the fix', async () => {
  // Wrong on main: "no surface found".
  await rejects({ domain: { function: sphereF, boundingRadius: 2, center: [1e300, 0, 0] }, criteria: COARSE }, [/too far from the origin/, /translate/]);
  // Too small for doubles (the predicates underflow): refused too.
  await rejects({ domain: { function: sphereF, boundingRadius: 1e-40 }, criteria: COARSE }, [/too small for double-precision/, /scale the domain up/]);
  const tiny = new TextEncoder().encode('OFF\n4 4 0\n0 0 0\n1e-100 0 0\n0 1e-100 0\n0 0 1e-100\n3 0 2 1\n3 0 1 3\n3 1 2 3\n3 2 0 3\n');
  await rejects({ domain: { surface: tiny, format: 'off' } }, [/too small for double-precision geometry/, /scale it up/], 'INVALID_INPUT');
});

test('a wavering source in a worker is an error too', async () => {
  const source = 'return x * x + y * y + z * z - 1 + (Math.random() - 0.5) * 0.2';
  await rejects({ domain: { source, boundingRadius: 2 }, criteria: COARSE }, [/answered differently for the same point/], 'CALLBACK_FAILED', { worker: true });
});

test('a weld tolerance larger than the model is an option error naming it', async () => {
  // Wrong on main: the welded cube collapsed and the message blamed the surface.
  const cube = new TextEncoder().encode('OFF\n8 6 0\n0 0 0\n1 0 0\n0 1 0\n1 1 0\n0 0 1\n1 0 1\n0 1 1\n1 1 1\n4 0 2 3 1\n4 4 5 7 6\n4 0 1 5 4\n4 2 6 7 3\n4 0 4 6 2\n4 1 3 7 5\n');
  await rejects({ domain: { surface: cube, format: 'off', weld: 10 } }, [/domain\.weld 10 is too large/, /below 0\.0173/], 'INVALID_OPTION');
});

test('a polyline outside the domain is said to be left out', async () => {
  // Wrong on main: silently no feature edge for it.
  const r = await mesh({ domain: { implicit: 'sphere' }, criteria: COARSE, features: { polylines: [[100, 100, 100, 101, 100, 100]] } });
  assert.ok(r.warnings.some((w) => /1 of 1 polylines \(1\) have no edge in the mesh/.test(w)), JSON.stringify(r.warnings));
});

// ----- 2. every run ends when its budget or its caller says so ------------------------------

test('timeLimit bounds the optimization stages too', async () => {
  // Wrong on main: Lloyd with convergence 0 and a huge iteration count ran on past the limit.
  const t0 = performance.now();
  const r = await mesh({ domain: { implicit: 'sphere' }, criteria: COARSE, optimize: { lloyd: { convergence: 0, freezeBound: 0, maxIterations: 1e9 } }, timeLimit: 2 });
  assert.ok(seconds(t0) < 20, `${seconds(t0)} s for a 2 s limit`);
  assert.equal(r.stats.complete, true);
  assert.ok(r.stats.stages.some((s) => s.stop === 'time_limit'), JSON.stringify(r.stats.stages));
  assert.ok(r.warnings.some((w) => /optimization stopped at the time limit \(timeLimit = 2 s\)/.test(w)), JSON.stringify(r.warnings));
});

test('smoothing that could never stop is refused', async () => {
  // Wrong on main: accepted, and ran until aborted. Now every global stage has an iteration
  // limit (50 unless given: issue 22), so convergence 0 stops there.
  for (const stage of ['odt', 'lloyd']) {
    const r = await mesh({ domain: { implicit: 'sphere' }, criteria: { ...COARSE, facetSize: 0.3, cellSize: 0.3 }, optimize: { perturb: false, exude: false, [stage]: { convergence: 0, freezeBound: 0 } } });
    const s = r.stats.stages.find((x) => x.stage === stage);
    assert.equal(s.stop, 'max_iterations', JSON.stringify(r.stats.stages));
    assert.equal(s.iterations, 50);
  }
});

test('an abort stops an endless-looking optimization with the mesh as it was', async () => {
  const ac = new AbortController();
  setTimeout(() => ac.abort(), 1500);
  const t0 = performance.now();
  const e = await rejection(mesh({ domain: { implicit: 'sphere' }, criteria: COARSE, optimize: { odt: { convergence: 0, freezeBound: 0, maxIterations: 1e9 } } }, { signal: ac.signal }));
  assert.equal(e.name, 'AbortError', String(e));
  assert.ok(seconds(t0) < 20, `${seconds(t0)} s`);
});

test('a slow sizing function stops at the time limit', async () => {
  // Wrong on main: the cell scan evaluated cellSize at every cell in one step, whatever the
  // time limit (over 40 s for a 1 s limit).
  const t0 = performance.now();
  const e = await rejection(mesh({ domain: { implicit: 'sphere' }, criteria: { ...COARSE, cellSize: () => (spin(1), 0.1) }, timeLimit: 1 }));
  assert.equal(e.code, 'BUDGET_EXCEEDED', String(e));
  assert.ok(seconds(t0) < 20, `${seconds(t0)} s for a 1 s limit`);
});

test('a slow oracle.intersectSegment stops at the time limit during initialization', async () => {
  // Wrong on main: initialization called it thousands of times past the limit.
  const oracle = {
    bbox: [-2, -2, -2, 2, 2, 2],
    isInDomainBatch: (p, o) => {
      for (let i = 0; i < o.length; i++) o[i] = sphereF(p[3 * i], p[3 * i + 1], p[3 * i + 2]) < 0 ? 1 : 0;
    },
    intersectSegment: () => (spin(5), null),
  };
  const t0 = performance.now();
  const e = await rejection(mesh({ domain: { oracle }, criteria: COARSE, timeLimit: 1 }));
  assert.equal(e.code, 'BUDGET_EXCEEDED', String(e));
  assert.ok(seconds(t0) < 20, `${seconds(t0)} s for a 1 s limit`);
});

test('vertex budgets of 0, 1 and 4 stop at once and say that initialization alone reached them', async () => {
  for (const maxVertices of [0, 1, 4]) {
    const e = await rejection(mesh({ domain: { implicit: 'sphere' }, criteria: COARSE, maxVertices }));
    assert.equal(e.code, 'BUDGET_EXCEEDED', String(e));
    assert.ok(e.result.warnings.some((w) => /initialization alone placed/.test(w) && w.includes(`vertex budget of ${maxVertices}`)), JSON.stringify(e.result.warnings));
  }
});

test('an abort before the call, the same signal twice, and an abort after the end', async () => {
  const before = AbortSignal.abort();
  for (let k = 0; k < 2; k++) {
    const e = await rejection(mesh({ domain: { implicit: 'sphere' }, criteria: COARSE }, { signal: before }));
    assert.equal(e.name, 'AbortError', String(e));
  }
  const ac = new AbortController();
  const r = await mesh({ domain: { implicit: 'sphere' }, criteria: COARSE }, { signal: ac.signal });
  ac.abort();
  ac.abort();
  assert.equal(r.stats.complete, true);
  assert.ok(r.tetrahedra.length > 0);
  // The package is usable afterwards.
  const again = await mesh({ domain: { implicit: 'sphere' }, criteria: COARSE });
  assert.deepEqual(again.tetrahedra, r.tetrahedra);
});

// ----- 3. options are strict ---------------------------------------------------------------

test('feature sizes without features are errors, not ignored', async () => {
  // Wrong on main: ignored (the CLI refused them already).
  for (const k of ['edgeSize', 'edgeDistance', 'edgeMinSize']) {
    await rejects({ domain: { implicit: 'sphere' }, criteria: { ...COARSE, [k]: 0.1 } }, [new RegExp(`criteria\\.${k} applies to protected features`), /features: \{ polylines \}/], 'INVALID_OPTION');
  }
  // With polylines they apply.
  const r = await mesh({ domain: { implicit: 'sphere' }, criteria: { ...COARSE, edgeSize: 0.1 }, features: { polylines: [[0, 0, -0.5, 0, 0, 0.5]] } });
  assert.ok(r.featureEdges.length > 0);
});

test('cell options in a surface-only run are said to be ignored', async () => {
  // Wrong on main: ignored without a word.
  const r = await mesh({ domain: { implicit: 'sphere' }, criteria: COARSE, surfaceOnly: true, optimize: { odt: true } });
  const w = r.warnings.find((x) => /surface-only run makes none/.test(x));
  assert.ok(w && /criteria\.cellSize/.test(w) && /criteria\.cellRadiusEdgeRatio/.test(w) && /optimize/.test(w), JSON.stringify(r.warnings));
  const plain = await mesh({ domain: { implicit: 'sphere' }, criteria: { facetSize: 0.1, facetDistance: 0.02 }, surfaceOnly: true });
  assert.ok(!plain.warnings.some((x) => /surface-only/.test(x)), JSON.stringify(plain.warnings));
});

test('createMesher with a careless abortGraceMs is an INVALID_OPTION naming the value', async () => {
  // Wrong on main: a plain Error without a code.
  const { createMesher } = await import('../../js/index.js');
  for (const [v, shown] of [[NaN, 'NaN'], [-1, '-1'], ['5', '"5"']]) {
    assert.throws(() => createMesher({ abortGraceMs: v }), (e) => e instanceof DelmeshError && e.code === 'INVALID_OPTION' && e.message.includes(`got ${shown}`));
  }
});

test('a minimum size above its size, and surface arrays of strings or nulls, are refused', async () => {
  // Wrong on main: accepted (no cell refined; '0' and null read as 0).
  await rejects({ domain: { implicit: 'sphere' }, criteria: { ...COARSE, cellMinSize: 1 } }, [/criteria\.cellMinSize = 1 is invalid/, /below cellSize \(0\.1\)/], 'INVALID_OPTION');
  const indices = [0, 2, 1, 0, 1, 3, 1, 2, 3, 2, 0, 3];
  for (const [bad, shown] of [['0', /'0' \(a string\)/], [null, /null/]]) {
    const positions = [bad, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0, 1];
    await rejects({ domain: { surface: { positions, indices } } }, [/domain\.surface\.positions\[0\] must be a number, got/, shown], 'INVALID_OPTION');
  }
  await rejects({ domain: { surface: { positions: [0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0, 1], indices: ['0', ...indices.slice(1)] } } }, [/domain\.surface\.indices\[0\] must be a number/], 'INVALID_OPTION');
});

test('messages name the value that was wrong', async () => {
  // Wrong on main: these said what was expected but not what was given.
  await rejects({ domain: { implicit: 'sphere' }, criteria: COARSE, optimize: { odt: { timeLimit: '5' } } }, [/optimize\.odt\.timeLimit must be a number, got '5'/], 'INVALID_OPTION');
  await rejects({ domain: { implicit: 'sphere' }, criteria: COARSE, optimize: [] }, [/optimize must be an object, got/], 'INVALID_OPTION');
  await rejects({ domain: { surface: new Uint8Array(8) }, features: { angle: 200 } }, [/features\.angle must be an angle in \(0, 180\) degrees, got 200/], 'INVALID_OPTION');
});

// A sweep of careless values for every top-level option and criterion: each an INVALID_OPTION
// naming the key (no panic, no default substituted).
const CARELESS = [NaN, Infinity, -1, '5', [1], { a: 1 }, null, true];
for (const key of ['seed', 'maxVertices', 'timeLimit', 'maxMemoryMb', 'relativeErrorBound']) {
  test(`options.${key}: careless values are errors naming it`, async () => {
    for (const v of CARELESS) {
      await rejects({ domain: { implicit: 'sphere' }, criteria: COARSE, [key]: v }, [new RegExp(key)], 'INVALID_OPTION');
    }
  });
}
for (const key of ['facetAngle', 'facetSize', 'facetDistance', 'cellRadiusEdgeRatio', 'cellSize', 'facetMinSize', 'cellMinSize']) {
  test(`criteria.${key}: careless values are errors naming it`, async () => {
    for (const v of [...CARELESS, 0, { default: 0.1, bySubdomian: {} }]) {
      await rejects({ domain: { implicit: 'sphere' }, criteria: { ...COARSE, [key]: v } }, [new RegExp(`criteria\\.${key}`)], 'INVALID_OPTION');
    }
  });
}

test('misspelt keys at every level are errors naming the key and the known ones', async () => {
  const base = { domain: { implicit: 'sphere' }, criteria: COARSE };
  const cases = [
    [{ ...base, maxVertex: 5 }, /unknown key options\.maxVertex/],
    [{ ...base, criteria: { ...COARSE, facetsize: 0.1 } }, /unknown key criteria\.facetsize/],
    [{ ...base, optimize: { ODT: true } }, /unknown key optimize\.ODT/],
    [{ ...base, optimize: { odt: { maxIteration: 5 } } }, /unknown key optimize\.odt\.maxIteration/],
    [{ ...base, features: { angel: 30 } }, /unknown key features\.angel/],
    [{ ...base, criteria: { ...COARSE, facetSize: { default: 0.1, bySubdomains: {} } } }, /unknown key criteria\.facetSize\.bySubdomains/],
    [{ ...base, criteria: { ...COARSE, edgeSize: { default: 0.1, byPolyLine: {} } }, features: { polylines: [[0, 0, 0, 1, 0, 0]] } }, /unknown key criteria\.edgeSize\.byPolyLine/],
    [{ domain: { implicit: 'sphere', boundingRadius: 3 } }, /unknown key domain\.boundingRadius/],
    [{ domain: { function: sphereF, boundingRadius: 2, centre: [0, 0, 0] } }, /unknown key domain\.centre/],
    [{ domain: { oracle: { bbox: [-1, -1, -1, 1, 1, 1], isInDomainBatch: () => {}, initialPoint: () => [] } } }, /unknown key domain\.oracle\.initialPoint/],
    [{ domain: { surface: { positions: [], indice: [] } } }, /unknown key domain\.surface\.indice/],
  ];
  for (const [o, p] of cases) await rejects(o, [p, /known/], 'INVALID_OPTION');
});

test('a callback that throws, returns NaN, a string or a non-integer label names itself and the point', async () => {
  const cases = [
    [{ function: () => { throw new Error('boom'); } }, /`function` callback threw: boom/],
    [{ function: () => NaN }, /`function` callback returned NaN at \(/],
    [{ function: () => '1' }, /`function` callback returned a non-number/],
    [{ label: (x, y, z) => (sphereF(x, y, z) < 0 ? 1.5 : 0) }, /`label` callback returned 1\.5 .*labels are integers/],
    [{ label: (x, y, z) => (sphereF(x, y, z) < 0 ? 2 ** 40 : 0) }, /`label` callback returned 1099511627776/],
    [{ batch: () => [1, 2] }, /`batch` callback returned 2 values for \d+ points/],
  ];
  for (const [d, p] of cases) await rejects({ domain: { ...d, boundingRadius: 2 }, criteria: COARSE }, [p], 'CALLBACK_FAILED');
});
