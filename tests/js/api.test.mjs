// The JavaScript API in the calling thread: results, strides, labels, writers, determinism.

import test from 'node:test';
import assert from 'node:assert/strict';
import { mesh, version, implicitShapes, MeshResult } from '../../js/index.js';
import { Mesher, meshFile } from '../../pkg/delmesh.js';
import { COARSE, REFERENCE, checkResult, sameArrays, sphereF } from './helpers.mjs';

test('version and implicitShapes', async () => {
  assert.match(await version(), /^\d+\.\d+\.\d+/);
  const shapes = await implicitShapes();
  assert.ok(shapes.includes('sphere') && shapes.includes('nested_spheres'), shapes.join());
});

test('the issue example meshes the unit sphere in this thread (Node default)', async () => {
  const r = await mesh({ domain: { implicit: 'sphere' }, criteria: REFERENCE, seed: 0 });
  assert.ok(r instanceof MeshResult);
  const { nv, nt, nf } = checkResult(assert, r);
  assert.ok(nv > 10000 && nt > 50000 && nf > 3000, `${nv} vertices, ${nt} tetrahedra, ${nf} triangles`);
  for (const x of r.positions) assert.ok(Math.abs(x) < 1.01);
  for (const l of r.tetrahedronLabels) assert.equal(l, 1);
  for (let k = 0; k < nf; k++) assert.deepEqual([r.triangleSubdomains[2 * k], r.triangleSubdomains[2 * k + 1]], [1, 0]);
  // Surface vertices lie on the sphere.
  for (let i = 0; i < nv; i++) {
    if (r.vertexDimensions[i] === 2) {
      const [x, y, z] = r.positions.subarray(3 * i, 3 * i + 3);
      assert.ok(Math.abs(Math.hypot(x, y, z) - 1) < 1e-2);
    }
  }
  const s = r.stats;
  for (const k of ['vertices', 'boundaryFacets', 'cells', 'subdomains', 'timeS', 'refineS', 'totalS', 'verticesPerS',
    'minDihedralDeg', 'maxDihedralDeg', 'dihedralLt5', 'dihedralLt10', 'minFacetAngleDeg', 'wasmMemoryMb']) {
    assert.ok(k in s, `stats.${k}`);
  }
  assert.equal(s.subdomains, 1);
  assert.equal(s.complete, true);
  assert.ok(s.minFacetAngleDeg >= 29.9, `min facet angle ${s.minFacetAngleDeg}`);
  assert.ok(s.wasmMemoryMb > 1);
});

test('nested_spheres: several subdomains, interface triangles between them', async () => {
  const r = await mesh({ domain: { implicit: 'nested_spheres' }, criteria: COARSE });
  checkResult(assert, r);
  const labels = new Set(r.tetrahedronLabels);
  assert.ok(labels.size >= 2, `subdomain labels ${[...labels]}`);
  assert.equal(r.stats.subdomains, labels.size);
  const interfaces = [];
  for (let k = 0; k < r.triangleLabels.length; k++) {
    const a = r.triangleSubdomains[2 * k];
    const b = r.triangleSubdomains[2 * k + 1];
    if (a !== 0 && b !== 0) interfaces.push(k);
  }
  assert.ok(interfaces.length > 0, 'some triangles separate two subdomains');
});

test('a label function gives a multi-domain mesh', async () => {
  const label = (x, y, z) => {
    const r = Math.hypot(x, y, z);
    return r < 0.5 ? 2 : r < 1 ? 1 : 0;
  };
  const r = await mesh({ domain: { label, boundingRadius: 1.5 }, criteria: COARSE });
  checkResult(assert, r);
  assert.deepEqual([...new Set(r.tetrahedronLabels)].sort(), [1, 2]);
});

test('surfaceOnly gives triangles and no tetrahedra', async () => {
  const r = await mesh({ domain: { implicit: 'torus' }, criteria: COARSE, surfaceOnly: true });
  const { nt, nf } = checkResult(assert, r);
  assert.equal(nt, 0);
  assert.ok(nf > 100);
});

test('function, batch, source, module and the built-in sphere give the same mesh', async () => {
  const opts = (domain) => ({ domain, criteria: COARSE, seed: 1 });
  const f = await mesh(opts({ function: sphereF, boundingRadius: 2 }));
  const batch = (p, out) => {
    for (let i = 0; i < out.length; i++) out[i] = sphereF(p[3 * i], p[3 * i + 1], p[3 * i + 2]);
  };
  const b = await mesh(opts({ batch, boundingRadius: 2 }));
  const s = await mesh(opts({ source: 'return x*x + y*y + z*z - 1', boundingRadius: 2 }));
  const m = await mesh(opts({ module: 'data:text/javascript,export const f = (x, y, z) => x*x + y*y + z*z - 1', boundingRadius: 2 }));
  sameArrays(assert, f, b);
  sameArrays(assert, f, s);
  sameArrays(assert, f, m);
  // A batch callback may also return its values.
  const r = await mesh(opts({ batch: (p, out) => Float64Array.from(out, (_, i) => sphereF(p[3 * i], p[3 * i + 1], p[3 * i + 2])), boundingRadius: 2 }));
  sameArrays(assert, f, r);
});

test('a custom oracle meshes a cube-ish box (labels by isInDomainBatch, bisection for the surface)', async () => {
  const inside = (x, y, z) => Math.max(Math.abs(x), Math.abs(y), Math.abs(z)) < 0.5;
  const r = await mesh({
    domain: {
      oracle: {
        bbox: [-1, -1, -1, 1, 1, 1],
        isInDomainBatch: (p, out) => {
          for (let i = 0; i < out.length; i++) out[i] = inside(p[3 * i], p[3 * i + 1], p[3 * i + 2]) ? 1 : 0;
        },
      },
    },
    criteria: { facetSize: 0.15, facetDistance: 0.05, cellSize: 0.2 },
  });
  const { nt } = checkResult(assert, r);
  assert.ok(nt > 0);
  for (const x of r.positions) assert.ok(Math.abs(x) < 0.55);
});

test('the same options and seed give the same arrays; another seed another mesh', async () => {
  const o = { domain: { implicit: 'torus' }, criteria: COARSE, seed: 7 };
  const a = await mesh(o);
  const b = await mesh(o);
  sameArrays(assert, a, b);
  const c = await mesh({ ...o, seed: 8 });
  assert.ok(a.positions.length !== c.positions.length || a.positions.some((x, i) => x !== c.positions[i]));
});

test("the result's writers (stateless meshFile over its arrays) give the Mesher's own bytes", async () => {
  const cases = [
    { domain: { implicit: 'sphere' }, criteria: COARSE },
    { domain: { implicit: 'nested_spheres' }, criteria: COARSE, seed: 3 },
    { domain: { implicit: 'tanglecube' }, criteria: COARSE, surfaceOnly: true },
    { domain: { implicit: 'heart' }, criteria: COARSE, maxVertices: 700 },
  ];
  for (const o of cases) {
    const m = new Mesher(o);
    let p;
    do p = m.step(100000);
    while (!p.done);
    const r = new MeshResult({
      positions: m.positions(),
      vertexDimensions: m.vertexDimensions(),
      tetrahedra: m.tetrahedra(),
      tetrahedronLabels: m.tetrahedronLabels(),
      triangles: m.triangles(),
      triangleSubdomains: m.triangleSubdomains(),
      triangleLabels: m.triangleLabels(),
      stats: m.stats(),
      warnings: m.warnings(),
    });
    const name = JSON.stringify(o.domain) + (o.surfaceOnly ? ' surfaceOnly' : '') + (o.maxVertices ? ' partial' : '');
    const pairs = [
      [() => r.toMedit(), () => m.toMedit(), 'toMedit'],
      [() => r.toVtu(), () => m.toVtu(), 'toVtu'],
      [() => r.toOff(), () => m.toOff(), 'toOff'],
      [() => r.toStl(), () => m.toStl(), 'toStl'],
      [() => r.toMsh(), () => m.toMsh(false), 'toMsh'],
      [() => r.toMsh({ binary: true }), () => m.toMsh(true), 'toMsh binary'],
    ];
    for (const [ours, theirs, what] of pairs) {
      const a = Buffer.from(ours());
      const b = Buffer.from(theirs());
      assert.ok(a.length > 0 && a.equals(b), `${name}: ${what} differs from the Mesher's (${a.length} vs ${b.length} bytes)`);
    }
    m.free();
  }
});

test('meshFile writes files of more than one chunk whole, and rejects inconsistent arrays', async () => {
  const r = await mesh({ domain: { implicit: 'sphere' }, criteria: REFERENCE });
  const chunks = meshFile(r, 'mesh', false);
  assert.ok(chunks.length > 10, `${chunks.length} chunks`);
  const whole = r.toMedit();
  assert.equal(whole.length, chunks.reduce((n, c) => n + c.length, 0));
  const text = new TextDecoder().decode(whole);
  assert.ok(text.startsWith('MeshVersionFormatted 2\n') && text.endsWith('End\n'));
  assert.equal(text.split('\n').length, 1 + 3 + r.positions.length / 3 + 2 + r.triangles.length / 3 + 2 + r.tetrahedra.length / 4 + 2);
  const bad = [
    [{ ...r, positions: r.positions.subarray(1) }, /positions: .* not a multiple of 3/],
    [{ ...r, tetrahedronLabels: r.tetrahedronLabels.subarray(1) }, /tetrahedron labels: .* for .* tetrahedra \(one each\)/],
    [{ ...r, triangles: new Uint32Array([0, 1, 1e9]), triangleLabels: new Int32Array([1]), triangleSubdomains: new Int32Array([1, 0]) }, /triangles\[2\] = 1000000000 is not a vertex/],
    [{ ...r, positions: [0, 0, 0] }, /mesh.positions must be a typed array/],
  ];
  for (const [m, re] of bad) {
    assert.throws(() => meshFile(m, 'mesh', false), re);
    assert.throws(() => MeshResult.prototype.toMedit.call(m), re);
  }
  assert.throws(() => meshFile(r, 'ply', false), /unknown mesh file format 'ply'/);
  assert.throws(() => r.toMsh({ binary: 1 }), /binary must be true or false/);
  assert.throws(() => r.toMsh({ ascii: true }), /unknown key ascii/);
  // OFF and STL read the positions and triangles only.
  const surf = { positions: r.positions, triangles: r.triangles };
  assert.ok(Buffer.from(MeshResult.prototype.toOff.call(surf)).equals(Buffer.from(r.toOff())));
  assert.ok(Buffer.from(MeshResult.prototype.toStl.call(surf)).equals(Buffer.from(r.toStl())));
});
