// CAD faces through the package (issue 21, items 1-3): a surface given as arrays with one face
// id per triangle and face names comes out with the same ids on its triangles (checked here
// by the input face nearest to each triangle's centroid), its borders on feature edges, the
// names in `patchNames`, `stats.patches` and the MSH physical names; in this thread and in a
// worker; `features: { faceBorders: false }` turns the borders off.

import test from 'node:test';
import assert from 'node:assert/strict';
import { mesh } from '../../js/index.js';

/**
 * A block with four rounded vertical edges (as tests/faces.rs): half sides a, b, height h,
 * corner radius r, n segments per quarter circle. Faces: bottom 5, top 6, flat sides 11-14,
 * fillets 21-24 (meeting the flat sides tangentially).
 */
function filletedBlock(a = 1, b = 0.6, h = 0.5, r = 0.25, n = 8) {
  const centers = [[a - r, -(b - r)], [a - r, b - r], [-(a - r), b - r], [-(a - r), -(b - r)]];
  const outline = [];
  centers.forEach(([cx, cy], k) => {
    for (let j = 0; j <= n; j++) {
      const t = ((-90 + 90 * k + (90 * j) / n) * Math.PI) / 180;
      outline.push([cx + r * Math.cos(t), cy + r * Math.sin(t), k]);
    }
  });
  const m = outline.length;
  const positions = [];
  for (const z of [0, h]) for (const [x, y] of outline) positions.push(x, y, z);
  positions.push(0, 0, 0, 0, 0, h);
  const [cb, ct] = [2 * m, 2 * m + 1];
  const triangles = [];
  const patches = [];
  for (let i = 0; i < m; i++) {
    const j = (i + 1) % m;
    triangles.push(cb, j, i, ct, m + i, m + j);
    patches.push(5, 6);
    const id = outline[i][2] === outline[j][2] ? 21 + outline[i][2] : 11 + outline[i][2];
    triangles.push(i, j, m + j, i, m + j, m + i);
    patches.push(id, id);
  }
  return { positions: new Float64Array(positions), triangles: new Uint32Array(triangles), patches: new Int32Array(patches) };
}

const NAMES = { 5: 'bottom', 6: 'top', 11: 'side east', 21: 'fillet "ne"' };

function pointTriangleDistance(p, a, b, c) {
  const sub = (u, v) => [u[0] - v[0], u[1] - v[1], u[2] - v[2]];
  const dot = (u, v) => u[0] * v[0] + u[1] * v[1] + u[2] * v[2];
  const cross = (u, v) => [u[1] * v[2] - u[2] * v[1], u[2] * v[0] - u[0] * v[2], u[0] * v[1] - u[1] * v[0]];
  const seg = (u, v) => {
    const d = sub(v, u);
    const t = Math.min(1, Math.max(0, dot(sub(p, u), d) / dot(d, d)));
    return Math.hypot(...sub([u[0] + t * d[0], u[1] + t * d[1], u[2] + t * d[2]], p));
  };
  const nrm = cross(sub(b, a), sub(c, a));
  const inside = [[a, b], [b, c], [c, a]].every(([u, v]) => dot(cross(sub(v, u), sub(p, u)), nrm) >= 0);
  if (inside) return Math.abs(dot(sub(p, a), nrm)) / Math.hypot(...nrm);
  return Math.min(seg(a, b), seg(b, c), seg(c, a));
}

/** The id of the input face nearest to each output triangle's centroid (brute force). */
function nearestFaces(input, r) {
  const P = (arr, i) => [arr[3 * i], arr[3 * i + 1], arr[3 * i + 2]];
  const nIn = input.triangles.length / 3;
  const out = [];
  for (let k = 0; k < r.triangles.length / 3; k++) {
    const [a, b, c] = [0, 1, 2].map((j) => P(r.positions, r.triangles[3 * k + j]));
    const g = [0, 1, 2].map((i) => (a[i] + b[i] + c[i]) / 3);
    let best = [Infinity, -1];
    for (let t = 0; t < nIn; t++) {
      const [u, v, w] = [0, 1, 2].map((j) => P(input.positions, input.triangles[3 * t + j]));
      const d = pointTriangleDistance(g, u, v, w);
      if (d < best[0]) best = [d, input.patches[t]];
    }
    out.push(best[1]);
  }
  return out;
}

const CRITERIA = { facetAngle: 25, facetSize: 0.1, facetDistance: 0.01, cellRadiusEdgeRatio: 3, cellSize: 0.1, edgeSize: 0.05 };

for (const worker of [false, true]) {
  test(`face ids and names travel through the package (worker: ${worker})`, async () => {
    const surface = { ...filletedBlock(), patchNames: NAMES, subdomainNames: { 1: 'steel' } };
    const r = await mesh({ domain: { surface }, criteria: CRITERIA }, { worker });
    // Every triangle carries its input face's id (nearest to its centroid), not renumbered.
    const want = nearestFaces(surface, r);
    let wrong = 0;
    for (let k = 0; k < want.length; k++) if (r.triangleLabels[k] !== want[k]) wrong++;
    assert.equal(wrong, 0, `${wrong} of ${want.length} triangles carry another face's id`);
    assert.deepEqual([...new Set(r.triangleLabels)].sort((x, y) => x - y), [5, 6, 11, 12, 13, 14, 21, 22, 23, 24]);
    // The tangent borders are features: every vertical border line (x or y at a fillet's
    // end) is covered by feature edges.
    assert.ok(r.featureEdges.length / 2 > 80, `${r.featureEdges.length / 2} feature edges`);
    assert.deepEqual(r.patchNames, { 5: 'bottom', 6: 'top', 11: 'side east', 21: 'fillet "ne"' });
    assert.deepEqual(r.subdomainNames, { 1: 'steel' });
    const byId = Object.fromEntries(r.stats.patches.map((p) => [p.id, p]));
    assert.equal(byId[5].name, 'bottom');
    assert.equal(byId[12].name, null);
    assert.equal(r.stats.patches.reduce((s, p) => s + p.triangles, 0), r.triangles.length / 3);
    // The bottom's area: the input's outline polygon (shoelace formula).
    const m = (surface.positions.length / 3 - 2) / 2;
    let bottom = 0;
    for (let i = 0; i < m; i++) {
      const j = (i + 1) % m;
      bottom += 0.5 * (surface.positions[3 * i] * surface.positions[3 * j + 1] - surface.positions[3 * j] * surface.positions[3 * i + 1]);
    }
    assert.ok(Math.abs(byId[5].area - bottom) < 1e-9 * bottom, `bottom area ${byId[5].area}, the input's ${bottom}`);
    // MSH: the names (quotes replaced), patch_ID where there is none.
    const msh = new TextDecoder().decode(r.toMsh());
    for (const line of ['2 5 "bottom"', '2 6 "top"', '2 11 "side east"', '2 21 "fillet _ne_"', '2 12 "patch_12"', '3 1 "steel"']) {
      assert.ok(msh.includes(line), `${line} in $PhysicalNames`);
    }
  });
}

test('features: { faceBorders: false } leaves tangent borders unprotected, ids kept', async () => {
  const surface = filletedBlock();
  const on = await mesh({ domain: { surface }, criteria: CRITERIA, features: { angle: 60 } });
  const off = await mesh({ domain: { surface }, criteria: CRITERIA, features: { angle: 60, faceBorders: false } });
  // Without face borders: the two rims (closed loops: no corner on them). With them: the 8
  // vertical tangent borders too, whose ends (three faces) split each rim into 8 curves.
  assert.equal(off.stats.polylines, 2);
  assert.equal(on.stats.polylines, 8 + 2 * 8);
  for (const l of off.triangleLabels) assert.ok([5, 6, 11, 12, 13, 14, 21, 22, 23, 24].includes(l), `patch ${l}`);
  await assert.rejects(
    mesh({ domain: { surface }, criteria: CRITERIA, features: { faceBorders: 'no' } }),
    /features.faceBorders must be true or false/,
  );
  await assert.rejects(
    mesh({ domain: { surface: { ...surface, patchNames: { 7: 'nowhere' } } }, criteria: CRITERIA }),
    /face id 7, which no triangle carries/,
  );
});
