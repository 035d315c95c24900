// Every error path: the promise rejects with an Error saying what was wrong; a callback's
// failure names the callback and carries its own message.

import test from 'node:test';
import assert from 'node:assert/strict';
import { mesh, createMesher, DelmeshError, ERROR_CODES } from '../../js/index.js';
import { COARSE, moduleUrl, rejection, sphereF } from './helpers.mjs';

const bounded = (d) => ({ ...d, boundingRadius: 2 });

/** Expects `mesh(options, callbacks)` to reject with an Error whose message matches all `patterns`. */
async function rejects(options, patterns, callbacks = {}) {
  const e = await rejection(mesh(options, callbacks));
  assert.ok(e instanceof Error, `an Error, got ${e}`);
  for (const p of patterns) assert.match(e.message, p);
  return e;
}

// The same failures in the calling thread (function/batch/label...) and, written as source or
// a module, in a worker.
const CALLBACK_FAILURES = [
  {
    what: 'a function that throws',
    here: { function: () => { throw new Error('boom at the origin'); } },
    source: 'throw new Error("boom at the origin")',
    module: 'export function f() { throw new Error("boom at the origin"); }',
    expect: [/threw/, /boom at the origin/],
    names: ['`function`', '`source`', '`f`'],
  },
  {
    what: 'a function that returns NaN',
    here: { function: () => NaN },
    source: 'return NaN',
    module: 'export const f = () => NaN;',
    expect: [/NaN/],
    names: ['`function`', '`source`', '`f`'],
  },
  {
    what: 'a function that returns a string',
    here: { function: () => 'inside' },
    source: 'return "inside"',
    module: 'export const f = () => "inside";',
    expect: [/non-number/],
    names: ['`function`', '`source`', '`f`'],
  },
];

for (const c of CALLBACK_FAILURES) {
  test(`in-thread: ${c.what}`, async () => {
    await rejects({ domain: bounded(c.here), criteria: COARSE }, [...c.expect, new RegExp(c.names[0])]);
  });
  for (const worker of [false, true]) {
    const where = worker ? 'worker' : 'in-thread';
    test(`${where}: ${c.what}, as source`, async () => {
      await rejects({ domain: bounded({ source: c.source }), criteria: COARSE }, [...c.expect, new RegExp(c.names[1])], { worker });
    });
    test(`${where}: ${c.what}, as a module`, async () => {
      await rejects({ domain: bounded({ module: moduleUrl(c.module) }), criteria: COARSE }, [...c.expect, new RegExp(c.names[2]), /exported by data:/], { worker });
    });
  }
}

test('batch: wrong length returned, NaN written, throws', async () => {
  await rejects({ domain: bounded({ batch: () => new Float64Array(3) }) }, [/`batch`/, /returned 3 values for \d+ points/]);
  await rejects({ domain: bounded({ batch: (p, out) => out.fill(NaN) }) }, [/`batch`/, /NaN/]);
  await rejects({ domain: bounded({ batch: () => { throw new TypeError('out of range'); } }) }, [/`batch`/, /threw: out of range/]);
  await rejects({ domain: bounded({ batch: () => 42 }) }, [/`batch`/, /returned 42 instead of writing/]);
});

test('batch as a module in a worker: wrong length', async () => {
  await rejects(
    { domain: bounded({ module: moduleUrl('export function batch(p, out) { return [1, 2]; }') }) },
    [/`batch` function exported by/, /returned 2 values/],
    { worker: true },
  );
});

test('label and labelBatch: non-integer labels, throws', async () => {
  await rejects({ domain: bounded({ label: () => 0.5 }) }, [/`label`/, /labels are integers/]);
  await rejects({ domain: bounded({ labelBatch: () => { throw new Error('no kernel'); } }) }, [/`labelBatch`/, /no kernel/]);
  await rejects({ domain: bounded({ labelBatch: () => new Int32Array(1) }) }, [/`labelBatch`/, /returned 1 values/]);
});

test('oracle: missing isInDomainBatch, bad bbox, throwing callbacks', async () => {
  const isIn = (p, out) => {
    for (let i = 0; i < out.length; i++) out[i] = sphereF(p[3 * i], p[3 * i + 1], p[3 * i + 2]) < 0 ? 1 : 0;
  };
  await rejects({ domain: { oracle: { bbox: [-2, -2, -2, 2, 2, 2] } } }, [/oracle.isInDomainBatch must be a function/]);
  await rejects({ domain: { oracle: { bbox: [0, 0, 0], isInDomainBatch: isIn } } }, [/oracle.bbox must be/]);
  await rejects({ domain: { oracle: { bbox: () => { throw new Error('no bounds'); }, isInDomainBatch: isIn } } }, [/oracle.bbox/, /no bounds/]);
  await rejects({ domain: { oracle: { bbox: [-2, -2, -2, 2, 2, 2], isInDomainBatch: () => { throw new Error('kernel down'); } } } }, [/oracle.isInDomainBatch/, /kernel down/]);
  await rejects(
    { domain: { oracle: { bbox: [-2, -2, -2, 2, 2, 2], isInDomainBatch: isIn, intersectSegment: () => { throw new Error('no hit'); } } }, criteria: COARSE },
    [/oracle.intersectSegment/, /no hit/],
  );
  await rejects({ domain: { oracle: { bbox: [-2, -2, -2, 2, 2, 2], isInDomainBatch: isIn, intersectSegmentt: () => null } } }, [/unknown key domain.oracle.intersectSegmentt/]);
});

test('unknown option keys are errors, at every level', async () => {
  await rejects({ domain: { implicit: 'sphere' }, criterion: COARSE }, [/unknown key options.criterion/]);
  await rejects({ domain: { implicit: 'sphere' }, criteria: { facetSizee: 0.1 } }, [/unknown key criteria.facetSizee/]);
  await rejects({ domain: { function: sphereF, boundingRadious: 2 } }, [/unknown key domain.boundingRadious/]);
  await rejects({ domain: { implicit: 'sphere', center: [0, 0, 0] } }, [/unknown key domain.center for a \{ implicit \} domain/]);
  await rejects({ domain: { implicit: 'sphere' } }, [/unknown key onprogress in mesh\(\)'s second argument/], { onprogress: () => {} });
});

test('bad criteria and options: the message names the option', async () => {
  await rejects({ domain: { implicit: 'sphere' }, criteria: { facetSize: -1 } }, [/facet_?size|facetSize/i, /-1/]);
  await rejects({ domain: { implicit: 'sphere' }, criteria: { facetAngle: 'thirty' } }, [/criteria.facetAngle must be a number/]);
  await rejects({ domain: { implicit: 'sphere' }, criteria: { cellSize: { bySubdomain: { 1: 0.1 } } } }, [/criteria.cellSize must be a number, \{ default/]);
  await rejects({ domain: { implicit: 'sphere' }, criteria: { cellSize: { default: 0.1, bySubdomain: { one: 0.1 } } } }, [/bySubdomain/, /'one' is not a subdomain number/]);
  await rejects({ domain: { implicit: 'sphere' }, seed: -1 }, [/seed must be a non-negative integer/]);
  await rejects({ domain: { implicit: 'sphere' }, seed: '1' }, [/options.seed must be a number/]);
  await rejects({ domain: { implicit: 'sphere' }, maxVertices: 1.5 }, [/maxVertices must be a non-negative integer/]);
  await rejects({ domain: { implicit: 'sphere' }, timeLimit: 0 }, [/timeLimit must be a positive number/]);
  await rejects({ domain: { implicit: 'sphere' }, surfaceOnly: 'yes' }, [/options.surfaceOnly must be true or false/]);
  await rejects(null, [/options must be an object/]);
});

test('bad domains: missing, ambiguous, unknown shape, no surface, bad bounds', async () => {
  await rejects({ criteria: COARSE }, [/options.domain is required/]);
  await rejects({ domain: {} }, [/options.domain has none of/]);
  await rejects({ domain: { implicit: 'sphere', function: sphereF } }, [/implicit and function: give exactly one/]);
  await rejects({ domain: { implicit: 'cube' } }, [/unknown implicit shape 'cube'/, /sphere/]);
  await rejects({ domain: { function: sphereF } }, [/boundingRadius is required/]);
  await rejects({ domain: { function: sphereF, boundingRadius: -1 } }, [/bounding radius must be a positive finite number/]);
  await rejects({ domain: { function: sphereF, boundingRadius: 2, center: [0, 0] } }, [/center must be/]);
  await rejects({ domain: { function: () => 1, boundingRadius: 2 } }, [/no surface found in the `function` domain/]);
  await rejects({ domain: { source: 'return 1', boundingRadius: 2 } }, [/no surface found in the domain of the `source` function/]);
  await rejects({ domain: { function: 'x*x', boundingRadius: 2 } }, [/domain.function must be a function/]);
});

test('source: a syntax error, not a string', async () => {
  await rejects({ domain: bounded({ source: 'return x*' }) }, [/domain.source does not compile/]);
  await rejects({ domain: bounded({ source: 'return x*' }) }, [/domain.source does not compile/], { worker: true });
  await rejects({ domain: bounded({ source: 42 }) }, [/domain.source must be a string/]);
});

test('module: cannot be imported, exports nothing usable, exports two', async () => {
  await rejects({ domain: bounded({ module: './no/such/module.mjs' }) }, [/domain.module: could not import file:\/\/.*no\/such\/module.mjs/]);
  await rejects({ domain: bounded({ module: './no/such/module.mjs' }) }, [/could not import file:/], { worker: true });
  await rejects({ domain: bounded({ module: moduleUrl('export const g = 1;') }) }, [/must export exactly one of f, batch, label, labelBatch/, /its exports are: g/]);
  await rejects({ domain: bounded({ module: moduleUrl('export const f = () => 1, batch = () => {};') }) }, [/it exports f and batch/]);
  await rejects({ domain: bounded({ module: moduleUrl('export const f = 3;') }) }, [/its export f must be a function/]);
  await rejects({ domain: bounded({ module: moduleUrl('throw new Error("top-level failure")') }) }, [/could not import/, /top-level failure/], { worker: true });
});

test('worker: true with a domain holding functions rejects and says what to do', async () => {
  for (const domain of [bounded({ function: sphereF }), bounded({ batch: () => {} }), bounded({ label: () => 1 }), bounded({ labelBatch: () => {} }), { oracle: { bbox: [0, 0, 0, 1, 1, 1], isInDomainBatch: () => {} } }]) {
    const e = await rejects({ domain }, [/cannot be sent to a worker/, /source/, /module/, /worker: false/], { worker: true });
    assert.ok(!('result' in e));
  }
  const m = createMesher();
  try {
    const e = await rejection(m.mesh({ domain: bounded({ function: sphereF }) }));
    assert.match(e.message, /cannot be sent to a worker/);
  } finally {
    m.terminate();
  }
});

test('surface and image domains: malformed bytes are read errors naming the file (also from a worker)', async () => {
  await rejects({ domain: { surface: new Uint8Array([1, 2, 3]), name: 'junk.bin' } }, [/junk\.bin/, /unrecognised surface format/]);
  await rejects({ domain: { surface: new TextEncoder().encode('OFF\n3 1 0\n0 0 0\n1 0 0\n'), name: 'short.off' } }, [/short\.off/, /OFF file, line/]);
  await rejects({ domain: { image: new Uint8Array([1, 2, 3]), format: 'inr', name: 'junk.inr' } }, [/junk\.inr/, /INR/], { worker: true });
  // A surface with a hole: a defect error that says how to go on.
  const open = 'OFF\n4 2 0\n0 0 0\n1 0 0\n0 1 0\n0 0 1\n3 0 2 1\n3 0 1 3\n';
  await rejects({ domain: { surface: new TextEncoder().encode(open), name: 'open.off' } }, [/boundary edges/, /acceptDefects/]);
});

test('callbacks argument: bad types', async () => {
  await rejects({ domain: { implicit: 'sphere' } }, [/onProgress must be a function/], { onProgress: 1 });
  await rejects({ domain: { implicit: 'sphere' } }, [/signal must be an AbortSignal/], { signal: {} });
  await rejects({ domain: { implicit: 'sphere' } }, [/worker must be true or false/], { worker: 'yes' });
  assert.throws(() => createMesher({ workers: 2 }), /unknown key workers/);
  assert.throws(() => createMesher({ abortGraceMs: -1 }), /abortGraceMs must be a non-negative number/);
});

test('an onWarning that throws stops the run with its message', async () => {
  await rejects({ domain: { implicit: 'sphere' } }, [/onWarning threw: no console/], { onWarning: () => { throw new Error('no console'); } });
  await rejects({ domain: { implicit: 'sphere' } }, [/onWarning threw: no console/], { worker: true, onWarning: () => { throw new Error('no console'); } });
});

test('every rejection is a DelmeshError with a stable code (or an AbortError)', async () => {
  const open = 'OFF\n4 2 0\n0 0 0\n1 0 0\n0 1 0\n0 0 1\n3 0 2 1\n3 0 1 3\n';
  const cases = [
    [{ domain: { implicit: 'cube' } }, 'INVALID_OPTION'],
    [{ domain: { implicit: 'sphere' }, criteria: { facetSize: -1 } }, 'INVALID_OPTION'],
    [{ domain: { implicit: 'sphere' }, criteria: { facetSizee: 1 } }, 'INVALID_OPTION'],
    [{ domain: { implicit: 'sphere' }, seed: 1.5 }, 'INVALID_OPTION'],
    [{ domain: { function: sphereF } }, 'INVALID_OPTION'],
    [{ domain: bounded({ source: 'return x*' }) }, 'INVALID_OPTION'],
    [{ domain: { surface: new Uint8Array([1, 2, 3]), name: 'junk.bin' } }, 'INVALID_INPUT'],
    [{ domain: { surface: new TextEncoder().encode(open), name: 'open.off' } }, 'INVALID_INPUT'],
    [{ domain: { image: new Uint8Array([1, 2, 3]), format: 'inr' } }, 'INVALID_INPUT'],
    [{ domain: bounded({ function: () => { throw new Error('boom'); } }), criteria: COARSE }, 'CALLBACK_FAILED'],
    [{ domain: bounded({ batch: () => new Float64Array(3) }) }, 'CALLBACK_FAILED'],
    [{ domain: { oracle: { bbox: () => { throw new Error('no bounds'); }, isInDomainBatch: () => {} } } }, 'CALLBACK_FAILED'],
    [{ domain: { function: () => 1, boundingRadius: 2 } }, 'NO_SURFACE'],
    [{ domain: { implicit: 'sphere' }, criteria: COARSE, maxVertices: 300 }, 'BUDGET_EXCEEDED'],
  ];
  for (const [options, code] of cases) {
    // Also from a worker, for the options that can go there.
    const holdsFunctions = ['function', 'batch', 'oracle'].some((k) => k in options.domain);
    for (const worker of holdsFunctions ? [false] : [false, true]) {
      const e = await rejection(mesh(options, { worker }));
      assert.ok(e instanceof DelmeshError, `${JSON.stringify(options)}: ${e}`);
      assert.equal(e.code, code, `${JSON.stringify(options)} (${worker ? 'worker' : 'in-thread'}): ${e.message}`);
    }
  }
  const e = await rejection(mesh({ domain: { implicit: 'sphere' } }, { onProgress: () => { throw new Error('no UI'); } }));
  assert.equal(e.code, 'CALLBACK_FAILED');
  const m = createMesher();
  const running = m.mesh({ domain: { implicit: 'sphere' }, criteria: { ...COARSE, facetSize: 0.02, cellSize: 0.02 } });
  m.terminate();
  assert.equal((await rejection(running)).code, 'TERMINATED');
  assert.deepEqual([...ERROR_CODES].sort(), ['BUDGET_EXCEEDED', 'CALLBACK_FAILED', 'INTERNAL', 'INVALID_INPUT', 'INVALID_OPTION', 'NO_SURFACE', 'TERMINATED', 'UNSUPPORTED_ENVIRONMENT', 'WORKER_FAILED']);
});
