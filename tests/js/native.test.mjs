// The same options and seed give the same mesh natively and in wasm: the native CLI's files
// (`delmesh mesh ... --out FILE`) against the wasm result's writers, byte for byte, and on a
// mismatch the first differing number.

import test from 'node:test';
import assert from 'node:assert/strict';
import { spawnSync } from 'node:child_process';
import { readFileSync } from 'node:fs';
import { join } from 'node:path';
import { mesh } from '../../js/index.js';
import { REFERENCE, COARSE, ROOT, tempDir } from './helpers.mjs';

const dir = tempDir();

const FLAGS = {
  facetAngle: '--facet-angle',
  facetSize: '--facet-size',
  facetDistance: '--facet-distance',
  cellRadiusEdgeRatio: '--cell-radius-edge-ratio',
  cellSize: '--cell-size',
  edgeSize: '--edge-size',
};

/** Runs the release CLI (built by cargo if needed) and returns the bytes of its --out file. */
function native(opts, ext, extra = []) {
  const out = join(dir, `native${ext}`);
  const args = ['run', '--release', '--quiet', '--bin', 'delmesh', '--', 'mesh'];
  if (opts.domain.implicit) args.push('--implicit', opts.domain.implicit);
  else args.push('--input', opts.file);
  if (opts.features === true) args.push('--features');
  for (const [k, v] of Object.entries(opts.criteria || {})) args.push(FLAGS[k], String(v));
  if (opts.seed !== undefined) args.push('--seed', String(opts.seed));
  if (opts.surfaceOnly) args.push('--surface-only');
  if (opts.maxVertices !== undefined) args.push('--max-vertices', String(opts.maxVertices));
  if (opts.maxMemoryMb !== undefined) args.push('--max-memory-mb', String(opts.maxMemoryMb));
  // The optimization stages: the CLI gives every stage the same parameters.
  const o = opts.optimize || {};
  if (o.lloyd) args.push('--lloyd');
  if (o.odt) args.push('--odt');
  if (o.perturb === false) args.push('--no-perturb');
  if (o.exude === false) args.push('--no-exude');
  const params = Object.values(o).find((s) => typeof s === 'object') || {};
  if (params.maxIterations !== undefined) args.push('--max-iterations', String(params.maxIterations));
  if (params.sliverBound !== undefined) args.push('--sliver-bound', String(params.sliverBound));
  args.push('--out', out, ...extra);
  const r = spawnSync('cargo', args, { cwd: ROOT, encoding: 'utf8' });
  const expected = opts.maxVertices !== undefined || opts.maxMemoryMb !== undefined ? 3 : 0;
  assert.equal(r.status, expected, `cargo ${args.join(' ')} exited with ${r.status}: ${r.stderr}`);
  return readFileSync(out);
}

/** Where two mesh files first differ: as numbers for text, as a byte offset for STL. */
function firstDifference(a, b, binary) {
  if (binary) {
    let i = 0;
    while (i < a.length && i < b.length && a[i] === b[i]) i++;
    return `byte ${i} differs (${a.length} vs ${b.length} bytes)`;
  }
  const ta = a.toString().split(/\s+/);
  const tb = b.toString().split(/\s+/);
  for (let i = 0; i < Math.max(ta.length, tb.length); i++) {
    if (ta[i] !== tb[i]) return `token ${i}: wasm ${ta[i]} vs native ${tb[i]} (of ${ta.length} vs ${tb.length} tokens)`;
  }
  return 'no token differs (whitespace only)';
}

async function compare(opts, writer, ext, { arg, flags = [] } = {}) {
  let r;
  try {
    const { file: _, ...meshOpts } = opts;
    r = await mesh(meshOpts);
  } catch (e) {
    if (!e.result) throw e;
    r = e.result; // a partial mesh (budget)
  }
  const ours = Buffer.from(r[writer](arg));
  const theirs = native(opts, ext, flags);
  const binary = ext === '.stl' || flags.includes('--msh-binary');
  assert.ok(ours.equals(theirs), `${JSON.stringify(opts)} ${writer}: ${firstDifference(ours, theirs, binary)}`);
}

const CASES = [
  { domain: { implicit: 'sphere' }, criteria: REFERENCE, seed: 0 },
  { domain: { implicit: 'sphere' }, criteria: COARSE, seed: 5 },
  // A seed of 2^32 or more is the same seed in wasm32 (no usize on the way).
  { domain: { implicit: 'sphere' }, criteria: COARSE, seed: 2 ** 32 + 5 },
  { domain: { implicit: 'torus' }, criteria: COARSE, seed: 0 },
  { domain: { implicit: 'nested_spheres' }, criteria: COARSE, seed: 2 },
  { domain: { implicit: 'tanglecube' }, criteria: COARSE, surfaceOnly: true },
  { domain: { implicit: 'chair' }, criteria: COARSE, maxVertices: 1500 },
  // The memory budget counts capacities with the same element sizes on both targets: it
  // stops at the same insertion.
  { domain: { implicit: 'sphere' }, criteria: REFERENCE, maxMemoryMb: 4 },
  // Every optimization stage (Lloyd, ODT, perturb, exude), and some off.
  { domain: { implicit: 'sphere' }, criteria: COARSE, seed: 1, optimize: { lloyd: { maxIterations: 2 }, odt: { maxIterations: 2 } } },
  { domain: { implicit: 'torus' }, criteria: COARSE, seed: 3, optimize: { perturb: false } },
  { domain: { implicit: 'nested_spheres' }, criteria: COARSE, optimize: { perturb: { sliverBound: 14 }, exude: { sliverBound: 14 } } },
];

for (const opts of CASES) {
  test(`native .mesh equals wasm: ${JSON.stringify(opts)}`, () => compare(opts, 'toMedit', '.mesh'));
}

test('native .mesh equals wasm with sharp features (fandisk, --features)', () => {
  const file = join(ROOT, 'tests', 'data', 'fandisk.off');
  const opts = {
    domain: { surface: readFileSync(file), format: 'off' },
    file,
    features: true,
    criteria: { edgeSize: 0.025, facetAngle: 25, facetSize: 0.05, facetDistance: 0.005, cellRadiusEdgeRatio: 3, cellSize: 0.05 },
  };
  return compare(opts, 'toMedit', '.mesh');
});

test('native .vtu and .off equal wasm (torus)', async () => {
  const opts = { domain: { implicit: 'torus' }, criteria: COARSE };
  await compare(opts, 'toVtu', '.vtu');
  await compare(opts, 'toOff', '.off');
});

test('native .stl equals wasm (heart)', () => compare({ domain: { implicit: 'heart' }, criteria: COARSE }, 'toStl', '.stl'));

test('native .msh equals wasm, ASCII and binary (nested spheres: two subdomains)', async () => {
  const opts = { domain: { implicit: 'nested_spheres' }, criteria: COARSE, seed: 1 };
  await compare(opts, 'toMsh', '.msh');
  await compare(opts, 'toMsh', '.msh', { arg: { binary: true }, flags: ['--msh-binary'] });
});
