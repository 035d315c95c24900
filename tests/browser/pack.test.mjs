// The packed package (npm pack, unpacked as npm install lays it out) served as static files,
// loaded in Chromium through an import map: tests/browser/page-tests.js, then the same under
// a strict Content-Security-Policy (tests/browser/csp-tests.js).

import test from 'node:test';
import assert from 'node:assert/strict';
import { copyFileSync } from 'node:fs';
import { join } from 'node:path';
import { serve } from '../../scripts/serve.mjs';
import { ROOT, launch, pack, tempDir, unpack } from './browser.mjs';

const site = tempDir('delmesh-site-');
unpack(pack(site), site);
for (const f of ['page.html', 'page-tests.js', 'checks.js', 'csp.html', 'csp-tests.js', 'sphere-module.js', 'panic-module.js', 'sizing-module.js']) {
  copyFileSync(join(ROOT, 'tests/browser', f), join(site, f));
}

/**
 * Loads `page` from a server of the site and returns the page's `window.__results`, with how
 * often the .wasm was fetched.
 */
async function runPage(page, headers) {
  const server = await serve(site, { headers });
  const browser = await launch();
  try {
    const p = await browser.newPage();
    await p.goto(server.url + page);
    await p.waitForFunction(() => window.__results, null, { timeout: 240000 });
    const results = await p.evaluate(() => window.__results);
    const fetches = server.hits.get('/node_modules/delmesh/pkg/delmesh_bg.wasm') || 0;
    return { results, logs: browser.logs, fetches };
  } finally {
    await browser.close();
    await server.close();
  }
}

async function report(t, { results, logs }) {
  assert.ok(results.length > 0, 'the page ran its checks');
  for (const r of results) {
    await t.test(r.name, () => assert.ok(r.ok, `${r.detail}\n--- browser log:\n${logs.join('\n')}`));
  }
}

test('the packed package in Chromium; the .wasm is fetched once for the whole page', async (t) => {
  const run = await runPage('page.html');
  await report(t, run);
  // version(), a dozen runs in workers (one-shot and createMesher), in the page, and workers
  // replaced after a crash, a hang and a panic: one fetch, one compile, handed to every worker.
  await t.test('one fetch of delmesh_bg.wasm', () => assert.equal(run.fetches, 1));
});

test('the packed package in Chromium under a strict CSP', async (t) =>
  report(t, await runPage('csp.html', { 'content-security-policy': "script-src 'self' 'wasm-unsafe-eval'" })));
