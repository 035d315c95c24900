// Runs the code blocks of README.md and docs/*.md that are marked runnable (the `docs` stage of
// scripts/test.sh): a block whose info string is `js runnable` runs as an ES module with Node
// against the package in this repository (`import ... from 'delmesh'` resolves to it; pkg/
// must be built: npm run build), a block marked `sh runnable` with bash (-e -u -o pipefail)
// and target/release/delmesh on PATH as `delmesh` (cargo build --release --bin delmesh). Each
// block runs in a scratch folder of its own under target/doc-blocks/, where `tests` links to
// the repository's tests/ (so `tests/data/fandisk.off` is found). docs/pending/ (notes not yet
// folded in) is left out. Also checked: the README stays under 150 lines and has a runnable
// block of each kind.

import test from 'node:test';
import assert from 'node:assert/strict';
import { spawnSync } from 'node:child_process';
import { existsSync, mkdirSync, readdirSync, readFileSync, rmSync, symlinkSync, writeFileSync } from 'node:fs';
import { join } from 'node:path';
import { fileURLToPath } from 'node:url';

const ROOT = fileURLToPath(new URL('../../', import.meta.url));
const SCRATCH = join(ROOT, 'target', 'doc-blocks');
const DELMESH = join(ROOT, 'target', 'release', 'delmesh');
const TIMEOUT_MS = 180000;

/** The markdown files whose blocks are run: README.md and docs/*.md. */
function files() {
  const docs = readdirSync(join(ROOT, 'docs')).filter((f) => f.endsWith('.md')).sort();
  return ['README.md', ...docs.map((f) => `docs/${f}`)];
}

/** The fenced blocks of `text` with their info string and first line (1-based). */
export function blocks(text) {
  const out = [];
  const lines = text.split('\n');
  for (let i = 0; i < lines.length; i++) {
    const m = /^```(\S*)(?:\s+(.*))?$/.exec(lines[i]);
    if (!m || m[1] === '') continue;
    const start = i;
    const body = [];
    for (i++; i < lines.length && lines[i] !== '```'; i++) body.push(lines[i]);
    out.push({ lang: m[1], flags: (m[2] || '').trim().split(/\s+/), line: start + 1, code: body.join('\n') + '\n' });
  }
  return out;
}

/** Runs one block in a fresh scratch folder; returns spawnSync's result. */
function runBlock(b, name) {
  const dir = join(SCRATCH, name);
  rmSync(dir, { recursive: true, force: true });
  mkdirSync(dir, { recursive: true });
  symlinkSync(join(ROOT, 'tests'), join(dir, 'tests'));
  const env = { ...process.env, PATH: `${join(ROOT, 'target', 'release')}:${process.env.PATH}` };
  if (b.lang === 'js') {
    writeFileSync(join(dir, 'block.mjs'), b.code);
    return spawnSync(process.execPath, ['block.mjs'], { cwd: dir, env, encoding: 'utf8', timeout: TIMEOUT_MS });
  }
  writeFileSync(join(dir, 'block.sh'), b.code);
  return spawnSync('bash', ['-euo', 'pipefail', 'block.sh'], { cwd: dir, env, encoding: 'utf8', timeout: TIMEOUT_MS });
}

const runnable = [];
for (const f of files()) {
  for (const b of blocks(readFileSync(join(ROOT, f), 'utf8'))) {
    if (b.flags.includes('runnable')) runnable.push({ file: f, ...b });
  }
}

test('the tools the blocks need are built', () => {
  assert.ok(existsSync(DELMESH), `${DELMESH} is missing: cargo build --release --bin delmesh`);
  assert.ok(existsSync(join(ROOT, 'pkg', 'delmesh_bg.wasm')), 'pkg/ is missing: npm run build');
});

test('README.md is under 150 lines and has a runnable JavaScript and shell block; runnable blocks are js or sh', () => {
  const readme = readFileSync(join(ROOT, 'README.md'), 'utf8');
  const n = readme.split('\n').length - (readme.endsWith('\n') ? 1 : 0);
  assert.ok(n < 150, `README.md has ${n} lines`);
  const mine = runnable.filter((b) => b.file === 'README.md').map((b) => b.lang);
  assert.ok(mine.includes('js') && mine.includes('sh'), `README's runnable blocks: ${mine}`);
  for (const b of runnable) assert.ok(b.lang === 'js' || b.lang === 'sh', `${b.file}:${b.line}: runnable ${b.lang} (only js and sh run)`);
  assert.ok(runnable.length >= 6, `${runnable.length} runnable blocks`);
});

test('a failing block fails (the runner can fail)', () => {
  const sh = runBlock({ lang: 'sh', code: 'delmesh mesh --no-such-flag\n' }, 'self-check-sh');
  assert.notEqual(sh.status, 0);
  const js = runBlock({ lang: 'js', code: "import { mesh } from 'delmesh';\nawait mesh({ domain: { implicit: 'no-such-shape' } });\n" }, 'self-check-js');
  assert.notEqual(js.status, 0);
  assert.match(js.stderr, /no-such-shape/);
});

for (const b of runnable) {
  const name = `${b.file.replace(/[/.]/g, '_')}-${b.line}`;
  test(`${b.file}:${b.line} (${b.lang}) runs`, () => {
    const r = runBlock(b, name);
    assert.equal(r.status, 0, `${b.file}:${b.line} exited with ${r.status}${r.signal ? ` (${r.signal})` : ''}\n--- code\n${b.code}--- stdout\n${r.stdout}--- stderr\n${r.stderr}`);
  });
}
