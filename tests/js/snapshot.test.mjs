// Snapshots of the partial mesh during a run (onSnapshot / snapshotEveryMs), in the calling
// thread and in a worker: what the demo page uses to show the mesh growing.

import test from 'node:test';
import assert from 'node:assert/strict';
import { mesh } from '../../js/index.js';
import { REFERENCE, rejection } from './helpers.mjs';

const FINE = { ...REFERENCE, facetSize: 0.03, cellSize: 0.03 };
const KEYS = { positions: Float64Array, tetrahedra: Uint32Array, tetrahedronLabels: Int32Array, triangles: Uint32Array, triangleSubdomains: Int32Array, triangleLabels: Int32Array };

for (const worker of [false, true]) {
  const where = worker ? 'worker' : 'in-thread';

  test(`${where}: snapshots come during the run, with valid arrays that grow`, async () => {
    const snaps = [];
    const r = await mesh({ domain: { implicit: 'sphere' }, criteria: FINE }, { worker, snapshotEveryMs: 100, onSnapshot: (s) => snaps.push(s) });
    assert.ok(snaps.length >= 3, `${snaps.length} snapshots`);
    for (const s of snaps) {
      for (const [k, T] of Object.entries(KEYS)) assert.ok(s[k] instanceof T, `${k} is a ${T.name}`);
      const n = s.positions.length / 3;
      assert.ok(Number.isInteger(n) && n > 0);
      assert.equal(s.tetrahedra.length, 4 * s.tetrahedronLabels.length);
      assert.equal(s.triangles.length, 3 * s.triangleLabels.length);
      assert.equal(s.triangleSubdomains.length, 2 * s.triangleLabels.length);
      assert.ok(s.tetrahedra.every((v) => v < n) && s.triangles.every((v) => v < n), 'indices in range');
      assert.ok(['init', 'surface', 'cellScan', 'volume', 'optimize'].includes(s.phase), s.phase);
    }
    for (let i = 1; i < snaps.length; i++) assert.ok(snaps[i].vertices >= snaps[i - 1].vertices);
    assert.ok(snaps.at(-1).vertices <= r.stats.vertices);
    assert.ok(snaps.some((s) => s.phase === 'volume' && s.tetrahedra.length > 0), 'a volume-phase snapshot with tetrahedra');
  });

  test(`${where}: no snapshots without onSnapshot; an onSnapshot that throws stops the run, named`, async () => {
    await mesh({ domain: { implicit: 'sphere' }, criteria: REFERENCE }, { worker, snapshotEveryMs: 0 });
    const e = await rejection(
      mesh({ domain: { implicit: 'sphere' }, criteria: FINE }, { worker, onSnapshot: () => { throw new Error('viewer broke'); } }),
    );
    assert.match(e.message, /onSnapshot threw: viewer broke/);
  });
}

test('snapshotEveryMs must be a non-negative number', async () => {
  const e = await rejection(mesh({ domain: { implicit: 'sphere' } }, { snapshotEveryMs: -1 }));
  assert.match(e.message, /snapshotEveryMs must be a non-negative number/);
});
