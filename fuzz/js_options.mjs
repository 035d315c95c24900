// Fuzz target for the JavaScript options parser: `node fuzz/js_options.mjs SECONDS [SEED]`
// (the wasm package must be built: npm run build).
//
// Mutates option objects (a corpus of valid ones below and in fuzz/corpus/js_options/*.json)
// and runs what `mesh()` runs on them before meshing: js/domain.js's checkOptions and
// optionsForBinding, then the wasm binding's Mesher constructor (its serde parsing, the
// criteria and budget checks, the domain's set-up) and one small step. Every outcome must be
// a result or an Error with a message; a crash is a wasm trap (WebAssembly.RuntimeError), a
// thrown non-Error, an empty message, or an internal JS error (TypeError, RangeError,
// ReferenceError) that no check produced. Crashing inputs are written to
// fuzz/artifacts/js_options/ (JSON, with special numbers spelled out) and the exit code is 1.

import { readdirSync, readFileSync, mkdirSync, writeFileSync } from 'node:fs';
import { dirname, join } from 'node:path';
import { fileURLToPath } from 'node:url';
import { checkOptions, optionsForBinding } from '../js/domain.js';
import { loadWasm } from '../js/wasm.js';

const HERE = dirname(fileURLToPath(import.meta.url));
const seconds = Number(process.argv[2] ?? 10);
let state = BigInt(process.argv[3] ?? 0x5eed) | 1n;

function rnd() {
  state ^= (state << 13n) & 0xffffffffffffffffn;
  state ^= state >> 7n;
  state ^= (state << 17n) & 0xffffffffffffffffn;
  return Number(state & 0xffffffn) / 0x1000000;
}
const pick = (a) => a[Math.floor(rnd() * a.length)];

const KEYS = ['domain', 'criteria', 'seed', 'surfaceOnly', 'maxVertices', 'timeLimit', 'maxMemoryMb', 'relativeErrorBound', 'facetAngle',
  'facetSize', 'facetDistance', 'cellRadiusEdgeRatio', 'cellSize', 'default', 'bySubdomain', 'implicit', 'boundingRadius',
  'center', 'source', 'surface', 'image', 'format', 'name', 'acceptDefects', 'weld', 'iso', 'inside', 'labelInterpolation',
  'oracle', 'bbox', 'isInDomainBatch', 'bipolar', '__proto__', 'constructor', 'toString', '1', '-1', ''];
const NUMBERS = [0, -0, 1, -1, 0.5, 2, 30, 89.9, 90, 1e-300, 5e-324, 1e300, 1.7976931348623157e308, NaN, Infinity, -Infinity,
  2 ** 31, 2 ** 32, 2 ** 32 + 5, 2 ** 53, 2 ** 53 + 2, 2 ** 64, 2 ** 64 + 4096, -(2 ** 63), 0.1, 1e-7, 3];
const STRINGS = ['sphere', 'torus', 'nested_spheres', 'heart', 'nosuch', '', 'return x*x+y*y+z*z-1', 'return NaN', 'off', 'stl',
  'inr', 'nrrd', 'above', 'below', 'nearest', 'smooth', '2', 'x'.repeat(300)];

function randomValue(depth = 0) {
  switch (Math.floor(rnd() * (depth > 2 ? 6 : 9))) {
    case 0:
    case 1:
      return pick(NUMBERS);
    case 2:
      return pick(STRINGS);
    case 3:
      return rnd() < 0.5;
    case 4:
      return pick([null, undefined]);
    case 5:
      return new Uint8Array(Math.floor(rnd() * 64)).map(() => Math.floor(rnd() * 256));
    case 6:
      return [randomValue(depth + 1), randomValue(depth + 1), randomValue(depth + 1)].slice(0, Math.floor(rnd() * 4));
    default: {
      const o = {};
      const n = Math.floor(rnd() * 3);
      for (let i = 0; i < n; i++) o[pick(KEYS)] = randomValue(depth + 1);
      return o;
    }
  }
}

const isPlain = (x) => x !== null && typeof x === 'object' && !ArrayBuffer.isView(x);

/** A copy of `o` with a few random changes: a value replaced, a key added or removed. */
function mutate(o) {
  const copy = structuredClone(o);
  const n = 1 + Math.floor(rnd() * 3);
  for (let i = 0; i < n; i++) {
    // Walk to a random object inside.
    let target = copy;
    for (let d = 0; d < 3; d++) {
      const kids = Object.keys(target).filter((k) => isPlain(target[k]));
      if (kids.length === 0 || rnd() < 0.4) break;
      target = target[pick(kids)];
    }
    const keys = Object.keys(target);
    const r = rnd();
    if (r < 0.5 && keys.length > 0) target[pick(keys)] = randomValue();
    else if (r < 0.8) target[pick(KEYS)] = randomValue();
    else if (keys.length > 0) delete target[pick(keys)];
  }
  return copy;
}

const CORPUS = [
  { domain: { implicit: 'sphere' }, criteria: { facetAngle: 30, facetSize: 0.3, facetDistance: 0.05, cellRadiusEdgeRatio: 2, cellSize: 0.3 } },
  { domain: { implicit: 'nested_spheres' }, criteria: { facetSize: { default: 0.3, bySubdomain: { 2: 0.2 } }, cellSize: 0.3 }, seed: 7 },
  { domain: { source: 'return x*x + y*y + z*z - 1', boundingRadius: 2 }, criteria: { facetSize: 0.4, facetDistance: 0.1 }, surfaceOnly: true },
  { domain: { implicit: 'torus' }, maxVertices: 50, timeLimit: 1, relativeErrorBound: 1e-3 },
  { domain: { implicit: 'sphere' }, criteria: { facetSize: 0.3, cellSize: 0.3 }, maxMemoryMb: 64 },
  { domain: { surface: new Uint8Array(0), format: 'off' } },
  { domain: { image: new Uint8Array(16), format: 'inr', iso: 0.5, inside: 'below' } },
];
try {
  for (const f of readdirSync(join(HERE, 'corpus', 'js_options'))) {
    CORPUS.push(JSON.parse(readFileSync(join(HERE, 'corpus', 'js_options', f), 'utf8')));
  }
} catch {
  // No extra corpus.
}

const binding = await loadWasm();

/** Runs one input; returns null, or the description of a crash. */
async function run(options) {
  let m = null;
  try {
    checkOptions(options);
    const { options: bo } = await optionsForBinding(options);
    // Small budgets: the constructor and one step, not a whole mesh.
    if (isPlain(bo)) {
      bo.maxVertices = Math.min(typeof bo.maxVertices === 'number' && bo.maxVertices >= 0 ? bo.maxVertices : 200, 200);
    }
    m = new binding.Mesher(bo);
    m.step(16);
    m.stats();
    return null;
  } catch (e) {
    if (typeof WebAssembly !== 'undefined' && e instanceof WebAssembly.RuntimeError) return `wasm trap: ${e.message}`;
    if (!(e instanceof Error)) return `threw a non-Error: ${String(e)}`;
    if (!e.message) return 'an Error without a message';
    if (e instanceof TypeError || e instanceof RangeError || e instanceof ReferenceError) {
      // The JS layer's own checks throw plain Errors; these come from a missed check.
      return `${e.name}: ${e.message}`;
    }
    return null;
  } finally {
    if (m) {
      try {
        m.free();
      } catch {
        // freed already
      }
    }
  }
}

const encode = (o) =>
  JSON.stringify(o, (k, v) => {
    if (typeof v === 'number' && !Number.isFinite(v)) return `<${v}>`;
    if (Object.is(v, -0)) return '<-0>';
    if (v === undefined) return '<undefined>';
    if (ArrayBuffer.isView(v)) return { Uint8Array: Array.from(v) };
    return v;
  });

const start = performance.now();
let execs = 0;
let crashes = 0;
const sites = new Set();
let cur = CORPUS[0];
while (performance.now() - start < seconds * 1000) {
  if (rnd() < 0.5) cur = pick(CORPUS);
  const o = mutate(cur);
  execs++;
  const crash = await run(o);
  if (crash === null) {
    cur = o;
    continue;
  }
  crashes++;
  const site = crash.replace(/\d+/g, '#').slice(0, 120);
  if (!sites.has(site)) {
    sites.add(site);
    const dir = join(HERE, 'artifacts', 'js_options');
    mkdirSync(dir, { recursive: true });
    const file = join(dir, `crash-${sites.size}.json`);
    writeFileSync(file, encode(o));
    console.error(`js_options: CRASH (${crash}): input saved to ${file}`);
  }
}
const dt = (performance.now() - start) / 1000;
console.log(`js_options: ${execs} execs (${Math.round(execs / dt)}/s), ${crashes} crashes (${sites.size} distinct)`);
process.exit(crashes > 0 ? 1 : 0);
