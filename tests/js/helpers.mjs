// Shared by the node:test files of the JavaScript API.

import { fileURLToPath } from 'node:url';
import { mkdtempSync, rmSync, writeFileSync } from 'node:fs';
import { tmpdir } from 'node:os';
import { join } from 'node:path';

export const ROOT = fileURLToPath(new URL('../../', import.meta.url));

/** The reference criteria (about 25,000 vertices on the unit sphere). */
export const REFERENCE = { facetAngle: 30, facetSize: 0.05, facetDistance: 0.025, cellRadiusEdgeRatio: 2, cellSize: 0.05 };

/** Coarse criteria: a few thousand vertices, well under a second. */
export const COARSE = { facetAngle: 30, facetSize: 0.1, facetDistance: 0.02, cellRadiusEdgeRatio: 2, cellSize: 0.1 };

export const sphereF = (x, y, z) => x * x + y * y + z * z - 1;

/** A data: URL of an ES module with this text. */
export const moduleUrl = (text) => 'data:text/javascript,' + encodeURIComponent(text);

/** A temporary directory, removed at process exit. */
export function tempDir(prefix = 'delmesh-test-') {
  const d = mkdtempSync(join(tmpdir(), prefix));
  process.on('exit', () => rmSync(d, { recursive: true, force: true }));
  return d;
}

/** Writes `text` to `dir/name` and returns its file URL. */
export function writeModule(dir, name, text) {
  const p = join(dir, name);
  writeFileSync(p, text);
  return new URL('file://' + p).href;
}

/** Rejection of `promise`, or a failure if it resolves. */
export async function rejection(promise) {
  try {
    await promise;
  } catch (e) {
    return e;
  }
  throw new Error('expected a rejection, but the promise resolved');
}

const ARRAYS = {
  positions: [Float64Array, 3],
  vertexDimensions: [Uint8Array, 1],
  tetrahedra: [Uint32Array, 4],
  tetrahedronLabels: [Int32Array, 1],
  triangles: [Uint32Array, 3],
  triangleSubdomains: [Int32Array, 2],
  triangleLabels: [Int32Array, 1],
};

/**
 * Checks a result's array types, strides and the consistency of indices, labels and stats;
 * returns the counts.
 */
export function checkResult(assert, r) {
  for (const [k, [T]] of Object.entries(ARRAYS)) {
    assert.ok(r[k] instanceof T, `${k} is a ${T.name}`);
  }
  const nv = r.positions.length / 3;
  const nt = r.tetrahedra.length / 4;
  const nf = r.triangles.length / 3;
  assert.ok(Number.isInteger(nv) && Number.isInteger(nt) && Number.isInteger(nf), 'strides 3, 4, 3');
  assert.equal(r.vertexDimensions.length, nv);
  assert.equal(r.tetrahedronLabels.length, nt);
  assert.equal(r.triangleSubdomains.length, 2 * nf);
  assert.equal(r.triangleLabels.length, nf);
  assert.equal(r.stats.vertices, nv);
  assert.equal(r.stats.cells, nt);
  assert.equal(r.stats.boundaryFacets, nf);
  for (const v of r.tetrahedra) assert.ok(v < nv);
  for (const v of r.triangles) assert.ok(v < nv);
  for (const d of r.vertexDimensions) assert.ok(d >= 0 && d <= 3, `vertex dimension ${d}`);
  for (const x of r.positions) assert.ok(Number.isFinite(x));
  for (const l of r.tetrahedronLabels) assert.ok(l > 0, 'tetrahedra are inside a subdomain');
  for (let k = 0; k < nf; k++) {
    assert.notEqual(r.triangleSubdomains[2 * k], r.triangleSubdomains[2 * k + 1], 'a boundary triangle separates two subdomains');
  }
  const f32 = r.positionsF32();
  assert.ok(f32 instanceof Float32Array);
  assert.equal(f32.length, r.positions.length);
  assert.equal(f32[0], Math.fround(r.positions[0]));
  return { nv, nt, nf };
}

/** Compares two results' arrays element by element. */
export function sameArrays(assert, a, b) {
  for (const k of Object.keys(ARRAYS)) {
    assert.equal(a[k].length, b[k].length, `${k} lengths`);
    assert.ok(Buffer.from(a[k].buffer, a[k].byteOffset, a[k].byteLength).equals(Buffer.from(b[k].buffer, b[k].byteOffset, b[k].byteLength)), `${k} equal`);
  }
}
