// examples/vite-app, built by Vite against the packed package (installed from the tarball),
// served as static files and run in Chromium: the bundle must carry the worker and the .wasm.
// The same app from Vite's dev server (no configuration needed with Vite 8), and its ssr.js
// built for the server and run in Node (delmesh kept external, even with noExternal: true).

import test from 'node:test';
import assert from 'node:assert/strict';
import { execFileSync, spawn } from 'node:child_process';
import { copyFileSync, mkdirSync, readdirSync, writeFileSync } from 'node:fs';
import { join } from 'node:path';
import { serve } from '../../scripts/serve.mjs';
import { ROOT, launch, pack, tempDir } from './browser.mjs';

const dir = tempDir('delmesh-vite-');
const app = join(dir, 'app');

test('vite build of examples/vite-app with the packed package', () => {
  const tgz = pack(dir);
  mkdirSync(app);
  for (const f of ['index.html', 'main.js', 'ssr.js', 'vite.config.js']) copyFileSync(join(ROOT, 'examples/vite-app', f), join(app, f));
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

const VITE = join(ROOT, 'node_modules/vite/bin/vite.js');

/** Opens `url` and waits for the app's status; asserts it meshed without page errors. */
async function assertAppMeshes(url) {
  const browser = await launch();
  try {
    const page = await browser.newPage();
    await page.goto(url);
    await page.waitForFunction(() => document.getElementById('status').dataset.state !== 'running', null, { timeout: 120000 });
    const status = await page.$eval('#status', (e) => ({ state: e.dataset.state, text: e.textContent, vertices: Number(e.dataset.vertices) }));
    assert.equal(status.state, 'done', `${status.text}\n${browser.logs.join('\n')}`);
    assert.ok(status.vertices > 10000, status.text);
    assert.ok(!browser.logs.some((l) => l.startsWith('pageerror')), browser.logs.join('\n'));
  } finally {
    await browser.close();
  }
}

test("the app from Vite's dev server meshes a sphere in Chromium (no optimizeDeps setting)", async () => {
  const dev = spawn(process.execPath, [VITE, '--port', '0', '--strictPort', 'false', '--host', '127.0.0.1', '--clearScreen', 'false'], { cwd: app, stdio: ['ignore', 'pipe', 'pipe'] });
  try {
    let out = '';
    const url = await new Promise((resolve, reject) => {
      const timer = setTimeout(() => reject(new Error(`the dev server did not start: ${out}`)), 30000);
      const onData = (d) => {
        out += d;
        const m = out.replace(/\x1b\[[0-9;]*m/g, '').match(/Local:\s+(http:\/\/127\.0\.0\.1:\d+\/)/);
        if (m) {
          clearTimeout(timer);
          resolve(m[1]);
        }
      };
      dev.stdout.on('data', onData);
      dev.stderr.on('data', onData);
    });
    await assertAppMeshes(url);
  } finally {
    dev.kill();
  }
});

test('ssr.js built for the server (delmesh external, also with noExternal: true) renders in Node', () => {
  for (const [config, outDir] of [['vite.config.js', 'dist-ssr'], ['vite.noexternal.config.js', 'dist-ssr2']]) {
    if (config !== 'vite.config.js') {
      writeFileSync(join(app, config), "export default { ssr: { noExternal: true, external: ['delmesh'] } };\n");
    }
    execFileSync(process.execPath, [VITE, 'build', '--ssr', 'ssr.js', '--outDir', outDir, '--config', config, '--logLevel', 'warn'], { cwd: app, encoding: 'utf8' });
    const html = execFileSync(process.execPath, [join(outDir, 'ssr.js')], { cwd: app, encoding: 'utf8', timeout: 60000 });
    assert.match(html, /<p data-vertices="\d+">delmesh \d+\.\d+\.\d+: \d+ vertices/, `${config}: ${html}`);
  }
});
