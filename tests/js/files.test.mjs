// Surface and image domains from file bytes, in the calling thread and in a worker.
import test from 'node:test';
import assert from 'node:assert/strict';
import { readFile } from 'node:fs/promises';
import { mesh } from '../../js/index.js';

const data = (f) => readFile(new URL(`../data/${f}`, import.meta.url));

/** An icosahedron as OFF text: a closed surface of 20 triangles. */
function icosahedron() {
  const t = (1 + Math.sqrt(5)) / 2;
  const v = [[-1, t, 0], [1, t, 0], [-1, -t, 0], [1, -t, 0], [0, -1, t], [0, 1, t], [0, -1, -t], [0, 1, -t],
    [t, 0, -1], [t, 0, 1], [-t, 0, -1], [-t, 0, 1]];
  const f = [[0, 11, 5], [0, 5, 1], [0, 1, 7], [0, 7, 10], [0, 10, 11], [1, 5, 9], [5, 11, 4], [11, 10, 2], [10, 7, 6],
    [7, 1, 8], [3, 9, 4], [3, 4, 2], [3, 2, 6], [3, 6, 8], [3, 8, 9], [4, 9, 5], [2, 4, 11], [6, 2, 10], [8, 6, 7], [9, 8, 1]];
  return `OFF\n12 20 0\n${v.map((p) => p.join(' ')).join('\n')}\n${f.map((q) => `3 ${q.join(' ')}`).join('\n')}\n`;
}

for (const worker of [false, true]) {
  test(`a triangle surface from bytes (${worker ? 'worker' : 'in-thread'})`, async () => {
    const r = await mesh({
      domain: { surface: new TextEncoder().encode(icosahedron()), name: 'ico.off' },
      criteria: { facetAngle: 25, facetSize: 0.3, facetDistance: 0.05, cellRadiusEdgeRatio: 3, cellSize: 0.3 },
    }, { worker });
    assert.ok(r.stats.vertices > 50, `${r.stats.vertices} vertices`);
    assert.equal(r.stats.subdomains, 1);
    // Volume of the tetrahedra near the icosahedron's (2.18169 * edge^3 with edge 2).
    let vol = 0;
    const p = r.positions;
    for (let k = 0; k < r.tetrahedra.length; k += 4) {
      const [a, b, c, d] = [0, 1, 2, 3].map((i) => 3 * r.tetrahedra[k + i]);
      const u = [p[b] - p[a], p[b + 1] - p[a + 1], p[b + 2] - p[a + 2]];
      const v = [p[c] - p[a], p[c + 1] - p[a + 1], p[c + 2] - p[a + 2]];
      const w = [p[d] - p[a], p[d + 1] - p[a + 1], p[d + 2] - p[a + 2]];
      vol += (u[0] * (v[1] * w[2] - v[2] * w[1]) - u[1] * (v[0] * w[2] - v[2] * w[0]) + u[2] * (v[0] * w[1] - v[1] * w[0])) / 6;
    }
    const exact = (5 * (3 + Math.sqrt(5)) / 12) * 8;
    assert.ok(Math.abs(vol - exact) / exact < 0.03, `volume ${vol} vs ${exact}`);
  });
}

test('the liver image from bytes in a worker: three labelled subdomains', async () => {
  const r = await mesh({
    domain: { image: await data('liver.inr.gz'), name: 'liver.inr.gz' },
    criteria: { facetAngle: 30, facetSize: 6, facetDistance: 4, cellRadiusEdgeRatio: 3, cellSize: 8 },
  }, { worker: true });
  assert.deepEqual([...new Set(r.tetrahedronLabels)].sort((a, b) => a - b), [85, 127, 255]);
});
