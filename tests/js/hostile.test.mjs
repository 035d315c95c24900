// Hostile and careless inputs through the package (issue 14): options are strict and say how
// to fix them; a callback's wrong answer is an error naming it; a domain that cannot be what
// the caller meant (inside at its whole bounding sphere) is refused; impossible criteria are
// refused; a mesh that does not match its input is reported.

import test from 'node:test';
import assert from 'node:assert/strict';
import { mesh, DelmeshError } from '../../js/index.js';
import { COARSE, rejection, sphereF } from './helpers.mjs';

async function rejects(options, patterns, code = undefined) {
  const e = await rejection(mesh(options));
  assert.ok(e instanceof DelmeshError, `a DelmeshError, got ${e}`);
  for (const p of patterns) assert.match(e.message, p);
  assert.doesNotMatch(e.message, /unwrap|panicked|RuntimeError/);
  if (code) assert.equal(e.code, code);
  return e;
}

/** An OFF file of axis-aligned boxes [lo, hi, flipped], one closed shell each. */
function boxesOff(boxes) {
  const quads = [[0, 2, 3, 1], [4, 5, 7, 6], [0, 1, 5, 4], [2, 6, 7, 3], [0, 4, 6, 2], [1, 3, 7, 5]];
  const v = [];
  const f = [];
  for (const [lo, hi, flip] of boxes) {
    const base = v.length;
    for (let i = 0; i < 8; i++) v.push([i & 1 ? hi[0] : lo[0], i & 2 ? hi[1] : lo[1], i & 4 ? hi[2] : lo[2]]);
    for (const q of quads) {
      const r = q.map((k) => k + base);
      f.push(flip ? r.reverse() : r);
    }
  }
  const text = `OFF\n${v.length} ${f.length} 0\n` + v.map((p) => p.join(' ')).join('\n') + '\n' + f.map((q) => `4 ${q.join(' ')}`).join('\n') + '\n';
  return new TextEncoder().encode(text);
}

function volume(r) {
  const p = r.positions;
  const t = r.tetrahedra;
  let v = 0;
  for (let k = 0; k < t.length; k += 4) {
    const [a, b, c, d] = [t[k], t[k + 1], t[k + 2], t[k + 3]].map((i) => [p[3 * i], p[3 * i + 1], p[3 * i + 2]]);
    const u = [b[0] - a[0], b[1] - a[1], b[2] - a[2]];
    const w = [c[0] - a[0], c[1] - a[1], c[2] - a[2]];
    const z = [d[0] - a[0], d[1] - a[1], d[2] - a[2]];
    v += Math.abs(u[0] * (w[1] * z[2] - w[2] * z[1]) - u[1] * (w[0] * z[2] - w[2] * z[0]) + u[2] * (w[0] * z[1] - w[1] * z[0])) / 6;
  }
  return v;
}

const CUBE = boxesOff([[[0, 0, 0], [1, 1, 1], false]]);
const BOX_CRITERIA = { facetAngle: 25, facetSize: 0.3, facetDistance: 0.03, cellRadiusEdgeRatio: 3, cellSize: 0.3 };

// ----- 3. options are strict ----------------------------------------------------------------

for (const [key, value] of [['isovalue', 1], ['acceptDefect', true], ['welding', 0.1], ['inSide', 'below']]) {
  test(`an unknown surface domain key (${key}) is an error naming it`, async () => {
    await rejects({ domain: { surface: CUBE, format: 'off', [key]: value } }, [new RegExp(`unknown key domain\\.${key}`), /known: /], 'INVALID_OPTION');
  });
}

test('unknown or mistyped image domain keys are errors naming the field and the value', async () => {
  const bytes = new Uint8Array(16);
  await rejects({ domain: { image: bytes, inSide: 'below', iso: 1 } }, [/unknown key domain\.inSide/], 'INVALID_OPTION');
  await rejects({ domain: { image: bytes, iso: '0.9' } }, [/domain\.iso must be a number, got '0\.9'/, /write iso: 0\.9/], 'INVALID_OPTION');
});

test('acceptDefects: "yes" is an error naming the value', async () => {
  await rejects({ domain: { surface: CUBE, format: 'off', acceptDefects: 'yes' } }, [/acceptDefects must be true or false, got 'yes'/], 'INVALID_OPTION');
});

test('a batch oracle that leaves entries of out unwritten is an error, not zeros', async () => {
  const batch = (pts, out) => {
    for (let i = 0; i < out.length; i += 2) out[i] = pts[3 * i] ** 2 + pts[3 * i + 1] ** 2 + pts[3 * i + 2] ** 2 - 1;
  };
  await rejects({ domain: { batch, boundingRadius: 2 }, criteria: COARSE }, [/`batch`/, /left out\[1\] unwritten/, /one\s+value per point/]);
  const labelBatch = (pts, out) => { out[0] = 1; };
  await rejects({ domain: { labelBatch, boundingRadius: 2 }, criteria: COARSE }, [/`labelBatch`/, /left out\[1\] unwritten/]);
});

test('a function returning undefined, and a source without return, name the function and the fix', async () => {
  await rejects({ domain: { function: () => undefined, boundingRadius: 2 }, criteria: COARSE }, [/`function`/, /non-number \(undefined\)/, /must return a number/]);
  for (const worker of [false, true]) {
    const e = await rejection(mesh({ domain: { source: 'x * x + y * y + z * z - 1', boundingRadius: 2 }, criteria: COARSE }, { worker }));
    assert.match(e.message, /`source`/);
    assert.match(e.message, /needs `return`/);
    assert.doesNotMatch(e.message, /unwrap/);
  }
});

test('an unknown bySubdomain label is an error naming it and the subdomains', async () => {
  await rejects(
    { domain: { surface: CUBE, format: 'off' }, criteria: { ...BOX_CRITERIA, cellSize: { default: 0.3, bySubdomain: { 7: 0.1 } } } },
    [/criteria\.cellSize\.bySubdomain = 7 is invalid/, /subdomains: 1/],
  );
  // A label the domain has is fine.
  const r = await mesh({ domain: { surface: CUBE, format: 'off' }, criteria: { ...BOX_CRITERIA, cellSize: { default: 0.3, bySubdomain: { 1: 0.2 } } } });
  assert.ok(r.tetrahedra.length > 0);
});

test('a seed above 2^64 is an error, not saturated', async () => {
  const domain = { function: sphereF, boundingRadius: 2 };
  await rejects({ domain, criteria: COARSE, seed: 2 ** 70 }, [/seed/, /2\^64/]);
  await rejects({ domain, criteria: COARSE, seed: 2n ** 64n + 5n }, [/seed/]);
});

// ----- 1. a result that does not match its input -------------------------------------------

test('a function domain inside at its whole bounding sphere is refused', async () => {
  await rejects({ domain: { function: () => -1, boundingRadius: 2 }, criteria: COARSE }, [/bounding sphere/, /boundingRadius/], 'INVALID_INPUT');
  await rejects({ domain: { function: sphereF, boundingRadius: 0.5 }, criteria: COARSE }, [/every one of \d+ points of its bounding sphere/], 'INVALID_INPUT');
  // A half-space cut by its sphere: meshed, with a warning.
  const r = await mesh({ domain: { function: (x) => x, boundingRadius: 1 }, criteria: COARSE });
  assert.ok(r.warnings.some((w) => /reaches its bounding sphere/.test(w)), JSON.stringify(r.warnings));
  const ok = await mesh({ domain: { function: sphereF, boundingRadius: 2 }, criteria: COARSE });
  assert.ok(!ok.warnings.some((w) => /bounding sphere/.test(w)), JSON.stringify(ok.warnings));
});

test('two nested shells in one OFF are read by parity (a cavity)', async () => {
  for (const flip of [false, true]) {
    const surface = boxesOff([[[-2, -2, -2], [3, 3, 3], false], [[0, 0, 0], [1, 1, 1], flip]]);
    const r = await mesh({ domain: { surface, format: 'off' }, criteria: BOX_CRITERIA });
    const v = volume(r);
    assert.ok(Math.abs(v - 124) < 0.5, `inner flipped ${flip}: volume ${v}, expected 124`);
    assert.ok(!r.warnings.some((w) => /does not match/.test(w)), JSON.stringify(r.warnings));
  }
});

test('a thin plate that default sizes cannot follow is refused with the thickness and the fix', async () => {
  const surface = boxesOff([[[0, 0, 0], [10, 10, 0.01], false]]);
  await rejects({ domain: { surface, format: 'off' } }, [/has parts 0\.01 thick/, /maxVertices/, /smaller sizes/], 'INVALID_INPUT');
});

test('default sizes follow a thin plate: its volume is kept', async () => {
  const surface = boxesOff([[[0, 0, 0], [1, 1, 0.01], false]]);
  const r = await mesh({ domain: { surface, format: 'off' } });
  const v = volume(r);
  assert.ok(Math.abs(v - 0.01) < 0.0005, `volume ${v}, expected 0.01`);
  assert.ok(r.warnings.some((w) => /lowered to the local thickness/.test(w)), JSON.stringify(r.warnings));
  assert.ok(!r.warnings.some((w) => /does not match/.test(w)), JSON.stringify(r.warnings));
});

test('a function domain is checked against the volume its probe grid saw', async () => {
  // A ball in a shell 0.05 thick: at size 0.1 the shell is missed, and that is said.
  const label = (x, y, z) => {
    const r = Math.hypot(x, y, z);
    return r < 0.5 || Math.abs(r - 1) < 0.025 ? 1 : 0;
  };
  const criteria = { facetAngle: 25, facetSize: 0.1, facetDistance: 0.01, cellRadiusEdgeRatio: 3, cellSize: 0.1 };
  const r = await mesh({ domain: { label, boundingRadius: 2 }, criteria });
  assert.ok(r.warnings.some((w) => /grid probing of the domain estimates/.test(w)), JSON.stringify(r.warnings));
  const ball = await mesh({ domain: { label: (x, y, z) => (Math.hypot(x, y, z) < 0.5 ? 1 : 0), boundingRadius: 2 }, criteria });
  assert.ok(!ball.warnings.some((w) => /does not match/.test(w)), JSON.stringify(ball.warnings));
});

// ----- 2. bounded runs --------------------------------------------------------------------

test('a relative error bound below double resolution is refused', async () => {
  await rejects({ domain: { function: sphereF, boundingRadius: 2 }, criteria: COARSE, relativeErrorBound: 1e-17, timeLimit: 1 }, [/relativeErrorBound/, /1e-15/], 'INVALID_OPTION');
});

test('an impossible radius-edge ratio is refused', async () => {
  await rejects({ domain: { implicit: 'sphere' }, criteria: { ...COARSE, cellRadiusEdgeRatio: 0.5 } }, [/0\.6124/]);
});

test('absurd sizes are refused unless a vertex budget is set', async () => {
  await rejects({ domain: { implicit: 'sphere' }, criteria: { facetSize: 1e-12 } }, [/criteria\.facetSize = 1e-12/, /vertices/, /maxVertices/]);
});

test('a slow JavaScript oracle with timeLimit stops during initialization, not after it', async () => {
  // 0.5 ms per call: initialization alone makes tens of thousands of calls (tens of seconds).
  let calls = 0;
  const slow = (x, y, z) => {
    calls++;
    const t = performance.now() + 0.5;
    while (performance.now() < t);
    return x * x + y * y + z * z - 1;
  };
  const e = await rejection(mesh({ domain: { function: slow, boundingRadius: 2 }, criteria: COARSE, timeLimit: 1 }));
  assert.equal(e.code, 'BUDGET_EXCEEDED', String(e));
  assert.match(e.message, /time limit/);
  // About 2,000 calls fit in a second; the whole initialization needs far more.
  assert.ok(calls < 20000, `${calls} calls after the time limit`);
});

test('initial points outside the oracle box are refused, not an empty complete mesh', async () => {
  const oracle = {
    bbox: [-2, -2, -2, 2, 2, 2],
    isInDomainBatch: (pts, out) => {
      for (let i = 0; i < out.length; i++) out[i] = sphereF(pts[3 * i], pts[3 * i + 1], pts[3 * i + 2]) < 0 ? 1 : 0;
    },
    initialPoints: () => [[5, 5, 5], [6, 5, 5], [5, 6, 5], [5, 5, 6]],
  };
  await rejects({ domain: { oracle }, criteria: COARSE }, [/initialPoints/, /outside oracle\.bbox/]);
});

test('in the calling thread, an abort stops initialization (run in slices) at once', async () => {
  let calls = 0;
  const slow = (x, y, z) => {
    calls++;
    const t = performance.now() + 0.5;
    while (performance.now() < t);
    return x * x + y * y + z * z - 1;
  };
  const ac = new AbortController();
  setTimeout(() => ac.abort(), 300);
  const e = await rejection(mesh({ domain: { function: slow, boundingRadius: 2 }, criteria: COARSE }, { signal: ac.signal }));
  assert.equal(e.name, 'AbortError', String(e));
  assert.ok(calls < 20000, `${calls} calls`);
});

test('initialization in slices gives the same mesh as in one step', async () => {
  // A function slow enough that initialization spans several slices, and the same function
  // at full speed (one slice): the same arrays.
  const slowish = (x, y, z) => {
    const t = performance.now() + 0.01;
    while (performance.now() < t);
    return sphereF(x, y, z);
  };
  const a = await mesh({ domain: { function: slowish, boundingRadius: 2 }, criteria: COARSE });
  const b = await mesh({ domain: { function: sphereF, boundingRadius: 2 }, criteria: COARSE });
  assert.deepEqual(a.positions, b.positions);
  assert.deepEqual(a.tetrahedra, b.tetrahedra);
});

test('a surface far from the origin for its size is warned about', async () => {
  const far = boxesOff([[[1e15, 1e15, 1e15], [1e15 + 1, 1e15 + 1, 1e15 + 1], false]]);
  const r = await mesh({ domain: { surface: far, format: 'off' }, criteria: BOX_CRITERIA });
  assert.ok(r.warnings.some((w) => /far from the origin/.test(w) && /translate the model/.test(w)), JSON.stringify(r.warnings));
});

test('a concave OBJ polygon is triangulated properly, not reported as a self-intersection', async () => {
  let s = '';
  for (const z of [0, 1]) for (const [x, y] of [[0, 0], [2, 0], [2, 1], [1, 1], [1, 2], [0, 2]]) s += `v ${x} ${y} ${z}\n`;
  s += 'f 6 5 4 3 2 1\nf 7 8 9 10 11 12\n';
  for (let k = 0; k < 6; k++) {
    const [a, b] = [k + 1, ((k + 1) % 6) + 1];
    s += `f ${a} ${b} ${b + 6} ${a + 6}\n`;
  }
  const r = await mesh({ domain: { surface: new TextEncoder().encode(s), format: 'obj' }, criteria: BOX_CRITERIA });
  const v = volume(r);
  assert.ok(Math.abs(v - 3) < 0.1, `volume ${v}`);
});

test('mistyped callback domain keys name the field and the value', async () => {
  const f = sphereF;
  await rejects({ domain: { function: f, boundingRadius: '2' }, criteria: COARSE }, [/domain\.boundingRadius must be a number/, /'2' \(a string\)/], 'INVALID_OPTION');
  await rejects({ domain: { function: f, boundingRadius: 2, center: [0, 0] }, criteria: COARSE }, [/domain\.center must be \[x, y, z\]/, /\[0,0\]/], 'INVALID_OPTION');
  await rejects({ domain: { function: f, boundingRadius: 2, name: 5 }, criteria: COARSE }, [/domain\.name must be a string/, /5/], 'INVALID_OPTION');
});
