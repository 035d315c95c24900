// examples/vite-app, built by Vite against the packed package (installed from the tarball),
// served as static files and run in Chromium: the bundle must carry the worker and the .wasm.

import test from 'node:test';
import assert from 'node:assert/strict';
import { execFileSync } from 'node:child_process';
import { copyFileSync, mkdirSync, readdirSync, writeFileSync } from 'node:fs';
import { join } from 'node:path';
import { serve } from '../../scripts/serve.mjs';
import { ROOT, launch, pack, tempDir } from './browser.mjs';

const dir = tempDir('delmesh-vite-');
const app = join(dir, 'app');

test('vite build of examples/vite-app with the packed package', () => {
  const tgz = pack(dir);
  mkdirSync(app);
  for (const f of ['index.html', 'main.js', 'vite.config.js']) copyFileSync(join(ROOT, 'examples/vite-app', f), join(app, f));
  // The example's own package.json points at the repository; here the tarball is installed.
  writeFileSync(join(app, 'package.json'), JSON.stringify({ name: 'vite-app-test', private: true, type: 'module' }));
  execFileSync('npm', ['install', '--no-audit', '--no-fund', '--offline', tgz], { cwd: app, encoding: 'utf8' });
  execFileSync(process.execPath, [join(ROOT, 'node_modules/vite/bin/vite.js'), 'build', '--logLevel', 'warn'], { cwd: app, encoding: 'utf8' });
  const assets = readdirSync(join(app, 'dist', 'assets'));
  assert.ok(assets.some((f) => f.endsWith('.wasm')), `a .wasm asset: ${assets}`);
  assert.ok(assets.some((f) => /^worker.*\.js$/.test(f)), `a worker chunk: ${assets}`);
});

test('the built app meshes a sphere in Chromium', async () => {
  const server = await serve(join(app, 'dist'));
  const browser = await launch();
  try {
    const page = await browser.newPage();
    await page.goto(server.url);
    await page.waitForFunction(() => document.getElementById('status').dataset.state !== 'running', null, { timeout: 120000 });
    const status = await page.$eval('#status', (e) => ({ state: e.dataset.state, text: e.textContent, vertices: Number(e.dataset.vertices) }));
    assert.equal(status.state, 'done', `${status.text}\n${browser.logs.join('\n')}`);
    assert.ok(status.vertices > 10000, status.text);
    assert.ok(!browser.logs.some((l) => l.startsWith('pageerror') || l.startsWith('requestfailed')), browser.logs.join('\n'));
    await page.screenshot({ path: join(dir, 'vite-app.png') });
  } finally {
    await browser.close();
    await server.close();
  }
});
