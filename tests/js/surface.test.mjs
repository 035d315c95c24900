// Surfaces in and out as arrays: `{ surface: { positions, indices } }` domains (what a
// renderer's geometry holds), `transfer: true` for input bytes, and `result.surface()`'s
// renderer-ready geometry (used vertices only, sorted groups, normals split at patches,
// outward winding).

import test from 'node:test';
import assert from 'node:assert/strict';
import { readFileSync } from 'node:fs';
import { join } from 'node:path';
import { mesh, MeshResult } from '../../js/index.js';
import { COARSE, ROOT, checkResult, rejection, sameArrays } from './helpers.mjs';

const FANDISK = { facetAngle: 25, facetSize: 0.05, facetDistance: 0.002, cellRadiusEdgeRatio: 3, cellSize: 0.05 };
const fandisk = () => new Uint8Array(readFileSync(join(ROOT, 'tests/data/fandisk.off')));

/** Signed volume enclosed by triangles (positive: oriented outward). */
function signedVolume(p, idx) {
  let v = 0;
  for (let k = 0; k < idx.length; k += 3) {
    const [a, b, c] = [idx[k], idx[k + 1], idx[k + 2]].map((i) => [p[3 * i], p[3 * i + 1], p[3 * i + 2]]);
    v += a[0] * (b[1] * c[2] - b[2] * c[1]) - a[1] * (b[0] * c[2] - b[2] * c[0]) + a[2] * (b[0] * c[1] - b[1] * c[0]);
  }
  return v / 6;
}

test('a surface given as arrays meshes as its OFF bytes do (typed and plain arrays)', async () => {
  const src = await mesh({ domain: { implicit: 'sphere' }, criteria: { ...COARSE, facetSize: 0.15 }, surfaceOnly: true });
  const fromBytes = await mesh({ domain: { surface: src.toOff(), name: 'sphere.off' }, criteria: COARSE });
  const fromArrays = await mesh({ domain: { surface: { positions: src.positions, indices: src.triangles }, name: 'sphere' }, criteria: COARSE });
  checkResult(assert, fromArrays);
  sameArrays(assert, fromArrays, fromBytes);
  const plain = await mesh({ domain: { surface: { positions: Array.from(src.positions), indices: Array.from(src.triangles) } }, criteria: COARSE });
  sameArrays(assert, plain, fromArrays);
});

test('surface arrays: wrong shapes are errors that name the array', async () => {
  const positions = new Float64Array([0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0, 1]);
  const cases = [
    [{ positions, indices: new Uint32Array([0, 2, 1, 0, 1, 3, 0, 3, 2, 1, 2, 4]) }, 'INVALID_INPUT', /indices\[11\] = 4 is not a vertex index \(0 to 3\)/],
    [{ positions: positions.subarray(0, 11), indices: new Uint32Array(12) }, 'INVALID_INPUT', /positions has 11 numbers, not a multiple of 3/],
    [{ positions, indices: new Uint32Array([0, 2, 1, 0]) }, 'INVALID_INPUT', /indices has 4 numbers/],
    [{ positions, indices: new BigUint64Array(12) }, 'INVALID_OPTION', /indices must be an array or a typed array of numbers/],
    [{ positions, indices: new Uint32Array([0, 2, 1, 0, 1, 3]) }, 'INVALID_INPUT', /boundary edges/],
    [{ positions, indices: new Uint32Array(12), normals: [] }, 'INVALID_OPTION', /unknown key domain\.surface\.normals/],
  ];
  for (const [surface, code, re] of cases) {
    const e = await rejection(mesh({ domain: { surface }, criteria: COARSE }));
    assert.equal(e.code, code, e.message);
    assert.match(e.message, re);
  }
  const e = await rejection(mesh({ domain: { surface: { positions, indices: new Uint32Array(12) }, format: 'off' } }));
  assert.match(e.message, /domain.format 'off' applies to file bytes/);
});

test('transfer: true moves the input bytes to the worker instead of copying them', async () => {
  const kept = fandisk();
  const a = await mesh({ domain: { surface: kept, name: 'fandisk.off' }, criteria: FANDISK }, { worker: true });
  assert.equal(kept.byteLength, fandisk().byteLength, 'without transfer the caller keeps its bytes');
  const moved = fandisk();
  const pending = mesh({ domain: { surface: moved, name: 'fandisk.off' }, criteria: FANDISK }, { worker: true, transfer: true });
  const b = await pending;
  assert.equal(moved.byteLength, 0, 'the buffer was transferred (detached here)');
  sameArrays(assert, a, b);
  // In the calling thread there is nothing to transfer: the bytes stay.
  const here = fandisk();
  await mesh({ domain: { surface: here, name: 'fandisk.off' }, criteria: FANDISK, surfaceOnly: true }, { transfer: true });
  assert.equal(here.byteLength, fandisk().byteLength);
});

test('result.surface(): used vertices only, Float32 and Uint32, the same triangles, outward winding', async () => {
  const r = await mesh({ domain: { implicit: 'torus' }, criteria: COARSE });
  const g = r.surface();
  assert.ok(g.positions instanceof Float32Array && g.indices instanceof Uint32Array);
  const used = new Set(r.triangles);
  assert.equal(g.positions.length, 3 * used.size);
  assert.ok(used.size < 0.7 * (r.positions.length / 3), `${used.size} of ${r.positions.length / 3} vertices are on the surface`);
  assert.equal(g.indices.length, r.triangles.length);
  for (let k = 0; k < g.indices.length / 3; k++) {
    const t = g.triangleIds[k];
    for (let j = 0; j < 3; j++) {
      const v = g.vertexIds[g.indices[3 * k + j]];
      assert.equal(v, r.triangles[3 * t + j], 'same triangle, same corner order');
      assert.equal(g.positions[3 * g.indices[3 * k + j]], Math.fround(r.positions[3 * v]));
    }
  }
  assert.ok(signedVolume(g.positions, g.indices) > 0, 'counter-clockwise seen from outside: positive volume');
  assert.equal(g.normals, undefined);
  // compact: false indexes the result's own positions.
  const full = r.surface({ compact: false });
  assert.equal(full.positions.length, r.positions.length);
  assert.deepEqual(Array.from(full.indices), Array.from(r.triangles));
});

test('result.surface(): groups are contiguous and sorted, per patch or per pair of subdomains; subdomain orients out of it', async () => {
  const r = await mesh({ domain: { implicit: 'nested_spheres' }, criteria: COARSE });
  for (const groupBy of ['patch', 'subdomains']) {
    const g = r.surface({ groupBy });
    assert.ok(g.groups.length >= 2, JSON.stringify(g.groups));
    let next = 0;
    for (const [i, gr] of g.groups.entries()) {
      assert.equal(gr.start, next, 'contiguous, in index order');
      assert.equal(gr.materialIndex, i);
      next += gr.count;
      for (let k = gr.start / 3; k < (gr.start + gr.count) / 3; k++) {
        const t = g.triangleIds[k];
        if (groupBy === 'patch') assert.equal(r.triangleLabels[t], gr.patch);
        else assert.deepEqual([r.triangleSubdomains[2 * t], r.triangleSubdomains[2 * t + 1]], gr.subdomains);
      }
      if (i > 0) {
        const prev = g.groups[i - 1];
        assert.ok(groupBy === 'patch' ? prev.patch < gr.patch : prev.subdomains[0] < gr.subdomains[0] || (prev.subdomains[0] === gr.subdomains[0] && prev.subdomains[1] < gr.subdomains[1]));
      }
    }
    assert.equal(next, g.indices.length, 'the groups cover every triangle');
  }
  const inner = r.surface({ subdomain: 2 });
  const outer = r.surface({ subdomain: 1 });
  const all = r.surface();
  const vInner = signedVolume(inner.positions, inner.indices);
  const vOuter = signedVolume(outer.positions, outer.indices);
  const vAll = signedVolume(all.positions, all.indices);
  assert.ok(vInner > 0, `the inner ball's boundary, out of subdomain 2: ${vInner}`);
  assert.ok(vOuter > 0 && vOuter < vAll, `subdomain 1's boundary (outer sphere, interface flipped): ${vOuter}`);
  // Subdomain 1 is the shell: its volume plus the inner ball's is the outer boundary's.
  const boundary = [];
  for (let t = 0; t < r.triangles.length / 3; t++) {
    if (r.triangleSubdomains[2 * t + 1] === 0) boundary.push(r.triangles[3 * t], r.triangles[3 * t + 1], r.triangles[3 * t + 2]);
  }
  const vBoundary = signedVolume(r.positions, boundary);
  assert.ok(Math.abs(vOuter + vInner - vBoundary) < 1e-4 * vBoundary, `${vOuter} + ${vInner} vs ${vBoundary}`);
  assert.equal(r.surface({ subdomain: 7 }).indices.length, 0);
});

test('result.surface({ normals: true }): unit normals, vertices split at patch boundaries', () => {
  // A unit cube, two triangles per face, one patch per face: 8 corners become 24 copies.
  const positions = new Float64Array([0, 0, 0, 1, 0, 0, 1, 1, 0, 0, 1, 0, 0, 0, 1, 1, 0, 1, 1, 1, 1, 0, 1, 1]);
  const quads = [[0, 3, 2, 1], [4, 5, 6, 7], [0, 1, 5, 4], [2, 3, 7, 6], [1, 2, 6, 5], [0, 4, 7, 3]];
  const tris = [];
  const labels = [];
  quads.forEach((q, f) => {
    tris.push(q[0], q[1], q[2], q[0], q[2], q[3]);
    labels.push(f + 10, f + 10);
  });
  const cube = new MeshResult({
    positions,
    vertexDimensions: new Uint8Array(8).fill(2),
    tetrahedra: new Uint32Array(0),
    tetrahedronLabels: new Int32Array(0),
    triangles: new Uint32Array(tris),
    triangleSubdomains: new Int32Array(24).fill(0).map((_, i) => (i % 2 === 0 ? 1 : 0)),
    triangleLabels: new Int32Array(labels),
    stats: {},
    warnings: [],
  });
  const g = cube.surface({ normals: true });
  assert.equal(g.positions.length / 3, 24);
  assert.equal(g.groups.length, 6);
  for (let i = 0; i < 24; i++) {
    const n = [g.normals[3 * i], g.normals[3 * i + 1], g.normals[3 * i + 2]];
    assert.ok(Math.abs(Math.hypot(...n) - 1) < 1e-6);
    // Each copy belongs to one face: its normal is that face's outward axis.
    assert.equal(n.filter((x) => Math.abs(x) > 0.999).length, 1, `normal ${n}`);
    const axis = n.findIndex((x) => Math.abs(x) > 0.999);
    const p = g.positions[3 * i + axis];
    assert.equal(n[axis] > 0 ? 1 : 0, p, `outward at ${p}`);
  }
  assert.ok(signedVolume(g.positions, g.indices) > 0.999);
  assert.equal(cube.surface().positions.length / 3, 8, 'without normals nothing is split');
  assert.throws(() => cube.surface({ normals: true, compact: false }), /needs compact positions/);
  assert.throws(() => cube.surface({ groupby: 'patch' }), /unknown key groupby/);
});
