// Second-order elements through the package (`order: 2`, issue 21 item 4): the edge nodes and
// 10-node tetrahedra of the package equal the native CLI's `--order 2` output (its Medit
// `TetrahedraP2` read back, and its MSH byte for byte), in the calling thread and in a worker;
// the implicit sphere's boundary edge nodes lie on the unit sphere; bad `order` values are
// refused.

import test from 'node:test';
import assert from 'node:assert/strict';
import { spawnSync } from 'node:child_process';
import { readFileSync } from 'node:fs';
import { join } from 'node:path';
import { mesh, createMesher, MeshResult, BudgetExceededError } from '../../js/index.js';
import { COARSE, ROOT, tempDir, rejection } from './helpers.mjs';

const dir = tempDir('delmesh-order2-');

const FLAGS = {
  facetAngle: '--facet-angle',
  facetSize: '--facet-size',
  facetDistance: '--facet-distance',
  cellRadiusEdgeRatio: '--cell-radius-edge-ratio',
  cellSize: '--cell-size',
  edgeSize: '--edge-size',
};

const FANDISK = join(ROOT, 'tests', 'data', 'fandisk.off');

const SPHERE = { domain: { implicit: 'sphere' }, criteria: COARSE, seed: 3 };
const FANDISK_OPTS = {
  domain: { surface: readFileSync(FANDISK), format: 'off' },
  file: FANDISK,
  features: true,
  criteria: { edgeSize: 0.05, facetAngle: 25, facetSize: 0.1, facetDistance: 0.01, cellRadiusEdgeRatio: 3, cellSize: 0.1 },
  // The perturber takes seconds on this coarse mesh: not what is tested here.
  optimize: { perturb: false },
};

/** Runs the release CLI with `--order 2 --out FILE.ext --stats`: the file's bytes and the stats. */
function native(opts, ext) {
  const out = join(dir, `native${ext}`);
  const args = ['run', '--release', '--quiet', '--bin', 'delmesh', '--', 'mesh'];
  if (opts.domain.implicit) args.push('--implicit', opts.domain.implicit);
  else args.push('--input', opts.file);
  if (opts.features === true) args.push('--features');
  for (const [k, v] of Object.entries(opts.criteria || {})) args.push(FLAGS[k], String(v));
  if (opts.seed !== undefined) args.push('--seed', String(opts.seed));
  if (opts.optimize && opts.optimize.perturb === false) args.push('--no-perturb');
  args.push('--order', '2', '--out', out, '--stats');
  const r = spawnSync('cargo', args, { cwd: ROOT, encoding: 'utf8' });
  assert.equal(r.status, 0, `cargo ${args.join(' ')} exited with ${r.status}: ${r.stderr}`);
  return { bytes: readFileSync(out), stats: JSON.parse(r.stdout.trim().split('\n').pop()) };
}

/** Libmeshb's P2 tetrahedron order -> Gmsh's (edges 23 and 13 swap: src/io/medit.rs). */
const GMSH_FROM_MEDIT = [0, 1, 2, 3, 4, 5, 6, 7, 9, 8];

/**
 * A second-order Medit file read back: every node (vertices, then edge nodes), the
 * `TetrahedraP2` in Gmsh's order, 0-based, and the `TrianglesP2`.
 */
function readMeditP2(bytes) {
  const tok = bytes.toString().split(/\s+/).filter((t) => t.length > 0);
  let i = 0;
  const out = {};
  while (i < tok.length) {
    const key = tok[i++];
    if (key === 'MeshVersionFormatted' || key === 'Dimension') {
      i++;
    } else if (key === 'Vertices') {
      const n = Number(tok[i++]);
      out.nodes = new Float64Array(3 * n);
      for (let v = 0; v < n; v++, i += 4) for (let c = 0; c < 3; c++) out.nodes[3 * v + c] = Number(tok[i + c]);
    } else if (key === 'TetrahedraP2' || key === 'TrianglesP2' || key === 'EdgesP2') {
      const k = key === 'TetrahedraP2' ? 10 : key === 'TrianglesP2' ? 6 : 3;
      const n = Number(tok[i++]);
      const a = new Uint32Array(k * n);
      for (let e = 0; e < n; e++, i += k + 1) {
        for (let j = 0; j < k; j++) a[k * e + j] = Number(tok[i + (k === 10 ? GMSH_FROM_MEDIT[j] : j)]) - 1;
      }
      out[key] = a;
    } else if (key === 'Corners') {
      i += Number(tok[i]) + 1;
    } else if (key === 'End') {
      break;
    } else {
      throw new Error(`unexpected Medit keyword ${key}`);
    }
  }
  return out;
}

const bytesOf = (a) => Buffer.from(a.buffer, a.byteOffset, a.byteLength);

/** The first index where two typed arrays differ, for messages. */
function firstDiff(a, b) {
  const n = Math.min(a.length, b.length);
  for (let i = 0; i < n; i++) if (a[i] !== b[i] && !(Number.isNaN(a[i]) && Number.isNaN(b[i]))) return `index ${i}: ${a[i]} vs ${b[i]}`;
  return `lengths ${a.length} vs ${b.length}`;
}

/** Checks an order-2 result against the CLI's `.mesh` and `.msh` of the same options. */
function checkAgainstNative(r, opts, what) {
  const nv = r.positions.length / 3;
  const ne = r.edgeNodes.length / 3;
  assert.equal(r.order, 2, `${what}: result.order`);
  assert.ok(ne > 0, `${what}: edge nodes`);
  assert.ok(r.edgeNodes instanceof Float64Array && r.tetrahedra10 instanceof Uint32Array && r.triangles6 instanceof Uint32Array);
  assert.equal(r.tetrahedra10.length, (10 * r.tetrahedra.length) / 4, `${what}: one 10-node tetrahedron per tetrahedron`);
  assert.equal(r.triangles6.length, 2 * r.triangles.length, `${what}: one 6-node triangle per triangle`);
  assert.equal(r.lines3.length, (3 * r.featureEdges.length) / 2, `${what}: one 3-node line per feature edge`);
  const { bytes, stats } = native(opts, '.mesh');
  const m = readMeditP2(bytes);
  assert.equal(m.nodes.length, 3 * (nv + ne), `${what}: native nodes (vertices + edge nodes)`);
  assert.ok(bytesOf(r.positions).equals(bytesOf(m.nodes.subarray(0, 3 * nv))), `${what}: vertices differ from the CLI's: ${firstDiff(r.positions, m.nodes.subarray(0, 3 * nv))}`);
  const nativeEdgeNodes = m.nodes.slice(3 * nv);
  assert.ok(bytesOf(r.edgeNodes).equals(bytesOf(nativeEdgeNodes)), `${what}: edgeNodes differ from the CLI's: ${firstDiff(r.edgeNodes, nativeEdgeNodes)}`);
  assert.ok(bytesOf(r.tetrahedra10).equals(bytesOf(m.TetrahedraP2)), `${what}: tetrahedra10 differ from the CLI's: ${firstDiff(r.tetrahedra10, m.TetrahedraP2)}`);
  assert.ok(bytesOf(r.triangles6).equals(bytesOf(m.TrianglesP2)), `${what}: triangles6 differ from the CLI's: ${firstDiff(r.triangles6, m.TrianglesP2)}`);
  if (r.lines3.length > 0) assert.ok(bytesOf(r.lines3).equals(bytesOf(m.EdgesP2)), `${what}: lines3 differ from the CLI's`);
  // The corners of each 10-node tetrahedron are the tetrahedron's.
  for (let t = 0; t < r.tetrahedra.length / 4; t++) {
    for (let j = 0; j < 4; j++) assert.equal(r.tetrahedra10[10 * t + j], r.tetrahedra[4 * t + j]);
  }
  assert.equal(r.stats.order, 2);
  assert.equal(r.stats.edgeNodes, ne);
  assert.equal(r.stats.edgeNodes, stats.edge_nodes, `${what}: stats.edgeNodes vs the CLI's edge_nodes`);
  assert.equal(r.stats.straightEdges, stats.straight_edges, `${what}: stats.straightEdges vs the CLI's straight_edges`);
  assert.equal(typeof r.stats.timeS.elevate, 'number');
  // The package's writers write the CLI's second-order files, byte for byte.
  assert.ok(Buffer.from(r.toMedit()).equals(bytes), `${what}: toMedit() differs from the CLI's --order 2 .mesh`);
  const msh = native(opts, '.msh').bytes;
  assert.ok(Buffer.from(r.toMsh()).equals(msh), `${what}: toMsh() differs from the CLI's --order 2 .msh`);
  assert.ok(Buffer.from(r.toVtu()).equals(native(opts, '.vtu').bytes), `${what}: toVtu() differs from the CLI's --order 2 .vtu`);
  // Rebuilt from its arrays (a stored result), the same file.
  const again = new MeshResult({ ...r });
  assert.ok(Buffer.from(again.toMsh()).equals(msh), `${what}: a MeshResult rebuilt from the arrays writes another MSH`);
  return m;
}

test('order 2 on the implicit sphere: the CLI\'s edge nodes and 10-node tetrahedra, boundary edge nodes on the unit sphere', async () => {
  const r = await mesh({ ...SPHERE, order: 2 });
  checkAgainstNative(r, SPHERE, 'sphere');
  const nv = r.positions.length / 3;
  let worst = 0;
  let boundary = 0;
  for (let t = 0; t < r.triangles6.length; t += 6) {
    for (let j = 3; j < 6; j++) {
      const k = r.triangles6[t + j] - nv;
      assert.ok(k >= 0, 'a triangle\'s edge node is numbered after the vertices');
      const d = Math.abs(Math.hypot(r.edgeNodes[3 * k], r.edgeNodes[3 * k + 1], r.edgeNodes[3 * k + 2]) - 1);
      worst = Math.max(worst, d);
      boundary++;
    }
  }
  assert.ok(boundary > 0);
  assert.ok(worst <= 1e-12, `a boundary edge node is ${worst} off the unit sphere`);
  // Interior edge nodes are at their edge's midpoint (at least one is somewhere off the sphere).
  const onTriangle = new Set(r.triangles6.filter((_, i) => i % 6 >= 3));
  let interior = 0;
  for (let t = 0; t < r.tetrahedra10.length; t += 10) {
    const tet = r.tetrahedra10;
    const pairs = [[0, 1], [1, 2], [0, 2], [0, 3], [2, 3], [1, 3]];
    for (let j = 0; j < 6; j++) {
      const node = tet[t + 4 + j];
      if (onTriangle.has(node)) continue;
      const [a, b] = pairs[j].map((i) => tet[t + i]);
      const k = node - nv;
      for (let c = 0; c < 3; c++) {
        assert.equal(r.edgeNodes[3 * k + c], (r.positions[3 * a + c] + r.positions[3 * b + c]) * 0.5, `interior edge node ${node} not at the midpoint`);
      }
      interior++;
    }
  }
  assert.ok(interior > 0);
  // An order-1 run of the same options has the same first-order mesh, and no second-order arrays.
  const r1 = await mesh(SPHERE);
  assert.equal(r1.order, 1);
  assert.equal(r1.stats.order, 1);
  assert.equal(r1.edgeNodes.length + r1.tetrahedra10.length + r1.triangles6.length, 0);
  assert.ok(bytesOf(r1.tetrahedra).equals(bytesOf(r.tetrahedra)), 'order 2 changed the tetrahedra');
});

test('order 2 on fandisk with features: the CLI\'s edge nodes, 10-node tetrahedra and 3-node lines', async () => {
  const { file: _, ...opts } = FANDISK_OPTS;
  const r = await mesh({ ...opts, order: 2 });
  assert.ok(r.featureEdges.length > 0, 'fandisk has feature edges');
  checkAgainstNative(r, FANDISK_OPTS, 'fandisk');
});

test('order 2 in a worker: the same arrays as in the calling thread, transferred', async () => {
  const m = createMesher();
  try {
    const w = await m.mesh({ ...SPHERE, order: 2 });
    const here = await mesh({ ...SPHERE, order: 2 });
    assert.equal(w.order, 2);
    for (const k of ['positions', 'tetrahedra', 'edgeNodes', 'tetrahedra10', 'triangles6', 'lines3']) {
      assert.ok(bytesOf(w[k]).equals(bytesOf(here[k])), `worker ${k} differs: ${firstDiff(w[k], here[k])}`);
      assert.equal(w[k].constructor, here[k].constructor);
      // Each array owns its whole buffer (a transferred copy out of wasm memory, not a view).
      assert.equal(w[k].byteLength, w[k].buffer.byteLength, `${k} is a view into a larger buffer`);
    }
    assert.ok(Buffer.from(w.toMsh()).equals(Buffer.from(here.toMsh())));
    // A loaded domain meshes at order 2 the same.
    const h = await m.load(SPHERE.domain);
    const l = await m.mesh({ ...SPHERE, domain: h, order: 2 });
    h.dispose();
    assert.equal(l.order, 2);
    assert.ok(bytesOf(l.tetrahedra10).equals(bytesOf(here.tetrahedra10)) && bytesOf(l.edgeNodes).equals(bytesOf(here.edgeNodes)), 'a loaded domain at order 2');
    // Bad values are refused in the worker too.
    const e = await rejection(m.mesh({ ...SPHERE, order: 3 }));
    assert.equal(e.code, 'INVALID_OPTION');
    assert.match(e.message, /order must be 1 or 2/);
  } finally {
    m.terminate();
  }
});

test('the worker transfers the second-order arrays (protocol)', async () => {
  const { transferListOf } = await import('../../js/protocol.js');
  const data = {};
  for (const k of ['positions', 'vertexDimensions', 'tetrahedra', 'tetrahedronLabels', 'triangles', 'triangleSubdomains', 'triangleLabels', 'featureEdges', 'edgeLabels']) {
    data[k] = new Uint8Array(1);
  }
  for (const k of ['edgeNodes', 'tetrahedra10', 'triangles6', 'lines3']) data[k] = new Uint32Array(2);
  const list = transferListOf(data);
  for (const k of ['edgeNodes', 'tetrahedra10', 'triangles6', 'lines3']) assert.ok(list.includes(data[k].buffer), `${k} not transferred`);
});

test('bad order values are refused with INVALID_OPTION', async () => {
  for (const order of [0, 3, 1.5, -2, '2', true, null, NaN, [2], { order: 2 }]) {
    const e = await rejection(mesh({ ...SPHERE, order }));
    assert.equal(e.code, 'INVALID_OPTION', `order ${String(order)}: ${e.message}`);
    assert.match(e.message, /options\.order must be 1 or 2/, `order ${String(order)}`);
  }
  // 1 is the default, given or not.
  const r = await mesh({ domain: { implicit: 'sphere' }, criteria: { ...COARSE, facetSize: 0.3, cellSize: 0.3 }, order: 1 });
  assert.equal(r.order, 1);
});

test('order 2 stopped by a budget keeps the first-order mesh (order 1)', async () => {
  const e = await rejection(mesh({ ...SPHERE, order: 2, maxVertices: 200 }));
  assert.ok(e instanceof BudgetExceededError, String(e));
  assert.equal(e.result.order, 1);
  assert.equal(e.result.tetrahedra10.length, 0);
  assert.equal(e.result.stats.order, 1);
});

test('meshFile refuses second-order arrays that disagree with the mesh', async () => {
  const r = await mesh({ ...SPHERE, order: 2 });
  const t10 = r.tetrahedra10.slice();
  t10[4] = 0; // an edge node slot naming a vertex
  assert.throws(() => new MeshResult({ ...r, tetrahedra10: t10 }).toMsh(), /tetrahedra10\[4\] = 0 is not an edge node/);
  const t10b = r.tetrahedra10.slice();
  t10b[0] = t10b[1];
  assert.throws(() => new MeshResult({ ...r, tetrahedra10: t10b }).toMsh(), /does not start with the corners/);
  assert.throws(() => new MeshResult({ ...r, triangles6: r.triangles6.subarray(6) }).toMedit(), /triangles6: .* values for .* triangles/);
  assert.throws(() => new MeshResult({ ...r, edgeNodes: r.edgeNodes.subarray(3) }).toVtu(), /is not an edge node/);
  // OFF and STL write the corners only, at either order.
  assert.ok(Buffer.from(r.toOff()).equals(Buffer.from(new MeshResult({ ...r, order: 1 }).toOff())));
});
