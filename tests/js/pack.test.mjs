// The npm tarball works when installed into an empty folder: `npm pack`, `npm install` of the
// tarball (no registry access needed: the package has no dependencies), then a script that
// imports 'delmesh' meshes a sphere in-thread and in a worker, and the declarations type-check
// (tsc --strict --noEmit on tests/js/types/*.ts and on the TypeScript examples of README.md and docs/).

import test from 'node:test';
import assert from 'node:assert/strict';
import { execFileSync, spawnSync } from 'node:child_process';
import { copyFileSync, existsSync, readdirSync, readFileSync, writeFileSync } from 'node:fs';
import { join } from 'node:path';
import { ROOT, tempDir } from './helpers.mjs';

const npm = process.platform === 'win32' ? 'npm.cmd' : 'npm';
const dir = tempDir('delmesh-pack-');
const app = join(dir, 'app');

test('npm pack, then npm install of the tarball into an empty folder', () => {
  const out = execFileSync(npm, ['pack', '--silent', '--pack-destination', dir], { cwd: ROOT, encoding: 'utf8' });
  const tgz = join(dir, out.trim().split('\n').pop());
  assert.ok(existsSync(tgz), tgz);
  const list = execFileSync('tar', ['-tzf', tgz], { encoding: 'utf8' }).split('\n');
  for (const f of ['package/js/index.js', 'package/js/worker.js', 'package/js/index.d.ts', 'package/pkg/delmesh.js', 'package/pkg/delmesh_bg.wasm', 'package/pkg/delmesh.d.ts', 'package/README.md', 'package/LICENSE-MIT', 'package/LICENSE-APACHE']) {
    assert.ok(list.includes(f), `${f} in the tarball`);
  }
  assert.ok(!list.some((f) => f.startsWith('package/src/') || f.startsWith('package/tests/') || f.startsWith('package/target/')), 'no sources or tests');
  const once = list.filter((f) => /(^|\/)(README|LICENSE)/i.test(f));
  assert.deepEqual(once.sort(), ['package/LICENSE-APACHE', 'package/LICENSE-MIT', 'package/README.md'], 'README and licences once, at the root');
  execFileSync('mkdir', ['-p', app]);
  writeFileSync(join(app, 'package.json'), JSON.stringify({ name: 'app', private: true, type: 'module' }));
  execFileSync(npm, ['install', '--no-audit', '--no-fund', '--offline', tgz], { cwd: app, encoding: 'utf8' });
  assert.ok(readdirSync(join(app, 'node_modules', 'delmesh', 'pkg')).includes('delmesh_bg.wasm'));
});

test("the installed package meshes a sphere (import 'delmesh'), in-thread and in a worker", () => {
  writeFileSync(
    join(app, 'main.js'),
    `import { mesh, createMesher, version, implicitShapes } from 'delmesh';
import * as low from 'delmesh/wasm';
const criteria = { facetAngle: 30, facetSize: 0.05, facetDistance: 0.025, cellRadiusEdgeRatio: 2, cellSize: 0.05 };
const a = await mesh({ domain: { implicit: 'sphere' }, criteria, seed: 0 });
const b = await mesh({ domain: { implicit: 'sphere' }, criteria, seed: 0 }, { worker: true });
const m = createMesher();
const c = await m.mesh({ domain: { source: 'return x*x + y*y + z*z - 1', boundingRadius: 2 }, criteria });
m.terminate();
const same = a.positions.length === b.positions.length && a.positions.every((x, i) => x === b.positions[i]);
console.log(JSON.stringify({ version: await version(), shapes: (await implicitShapes()).length, vertices: a.stats.vertices,
  cells: a.tetrahedra.length / 4, same, source: c.stats.vertices, medit: a.toMedit().length, low: typeof low.Mesher }));
`,
  );
  const r = spawnSync(process.execPath, ['main.js'], { cwd: app, encoding: 'utf8', timeout: 60000 });
  assert.equal(r.status, 0, r.stderr);
  const out = JSON.parse(r.stdout.trim().split('\n').pop());
  assert.match(out.version, /^\d+\.\d+\.\d+/);
  assert.ok(out.shapes >= 8);
  assert.ok(out.vertices > 10000 && out.cells > 50000, r.stdout);
  assert.equal(out.same, true);
  assert.ok(out.source > 10000);
  assert.ok(out.medit > 1e6);
  assert.equal(out.low, 'function');
});

/** The ```ts blocks of README.md and docs/*.md (docs/pending/, notes not folded in yet, aside). */
function readmeExamples() {
  const docs = readdirSync(join(ROOT, 'docs')).filter((f) => f.endsWith('.md')).sort().map((f) => join('docs', f));
  return ['README.md', ...docs].flatMap((f) => {
    const text = readFileSync(join(ROOT, f), 'utf8');
    return [...text.matchAll(/^```ts\n([\s\S]*?)^```$/gm)].map((m) => m[1]);
  });
}

test('the declarations type-check (tsc --strict --noEmit) against the installed package: every option, the examples of README.md and docs/', () => {
  for (const f of ['example.ts', 'options.ts', 'three.d.ts', 'tsconfig.json']) copyFileSync(join(ROOT, 'tests/js/types', f), join(app, f));
  const examples = readmeExamples();
  assert.ok(examples.length >= 3, `${examples.length} TypeScript examples in README.md and docs/`);
  examples.forEach((code, i) => writeFileSync(join(app, `readme-${i + 1}.ts`), code));
  const tsc = join(ROOT, 'node_modules/typescript/bin/tsc');
  const r = spawnSync(process.execPath, [tsc, '-p', join(app, 'tsconfig.json')], { cwd: app, encoding: 'utf8' });
  assert.equal(r.status, 0, r.stdout + r.stderr);
  // And a mistake is caught: the check can fail.
  writeFileSync(join(app, 'readme-bad.ts'), "import { mesh } from 'delmesh';\nawait mesh({ domain: { implicit: 'sphere' }, criteria: { facetSize: 'fine' } });\n");
  const bad = spawnSync(process.execPath, [tsc, '-p', join(app, 'tsconfig.json')], { cwd: app, encoding: 'utf8' });
  assert.notEqual(bad.status, 0, 'a wrong option must not type-check');
  assert.match(bad.stdout, /readme-bad\.ts/);
});
