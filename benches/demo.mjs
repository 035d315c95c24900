#!/usr/bin/env node
// Responsiveness of the demo page (www/) in headless Chromium with SwiftShader (no GPU, as in
// CI): meshes a torus until more than 500,000 tetrahedra, clicks Cancel (a real click), and
// reports the worst main-thread task during the run (a `longtask` PerformanceObserver: tasks
// of 50 ms and more) and how long after the click the page said "cancelled".
//
//   node benches/demo.mjs [--runs N] [--old DIR]
//
// `--old DIR` measures another version's page too, interleaved with this one: DIR holds its
// `www/` and `js/` (e.g. `git archive COMMIT www js | tar -x -C DIR`), served with this
// checkout's pkg/ (build it first: npm run build). tests/browser/demo.spec.mjs asserts the
// bounds (under 100 ms, under 200 ms); benches/README.md has measured numbers.

import { DEMO, serve } from '../scripts/serve.mjs';
import { launch } from '../tests/browser/browser.mjs';
import { join } from 'node:path';

const args = process.argv.slice(2);
const opt = (name, dflt) => {
  const i = args.indexOf(name);
  return i < 0 ? dflt : args[i + 1];
};
const runs = Number(opt('--runs', 3));
const old = opt('--old', null);
const CRITERIA = { facetSize: 0.02, facetDistance: 0.004, cellSize: 0.02 };

async function once(site) {
  const server = await serve(site.root, { mounts: site.mounts });
  const browser = await launch();
  try {
    const page = await browser.newPage();
    await page.setViewportSize({ width: 1400, height: 900 });
    await page.goto(server.url);
    await page.waitForFunction(() => document.body.dataset.state === 'ready', null, { timeout: 60000 });
    await page.selectOption('#domain-kind', 'torus');
    for (const [k, v] of Object.entries(CRITERIA)) await page.fill(`#${k}`, String(v));
    await page.evaluate(() => {
      const w = { long: [], t0: performance.now() };
      window.__bench = w;
      new PerformanceObserver((l) => {
        for (const e of l.getEntries()) if (w.cancelled === undefined) w.long.push(Math.round(e.duration));
      }).observe({ type: 'longtask' });
      document.addEventListener('click', (e) => {
        if (e.target.id === 'cancel') w.click = e.timeStamp;
      }, true);
      new MutationObserver(() => {
        if (document.body.dataset.state === 'cancelled' && w.cancelled === undefined) w.cancelled = performance.now();
      }).observe(document.body, { attributes: true });
    });
    await page.click('[data-testid=start]');
    // Tetrahedra so far: the progress line's cell count (both versions print it).
    const cells = () => page.evaluate(() => Number(((document.getElementById('progress-text').textContent || '').match(/([\d,]+) cells/) || [0, '0'])[1].replace(/,/g, '')));
    let n = 0;
    const t0 = Date.now();
    while ((n = await cells()) < 500000) {
      if (Date.now() - t0 > 300000) throw new Error('no 500,000 tetrahedra in 5 minutes');
      await new Promise((r) => setTimeout(r, 100));
    }
    await page.click('[data-testid=cancel]');
    await page.waitForFunction(() => document.body.dataset.state !== 'running', null, { timeout: 60000, polling: 20 });
    const w = await page.evaluate(() => window.__bench);
    return { tetrahedra: n, worstTaskMs: Math.max(0, ...w.long), longTasks: w.long.length, cancelMs: Math.round(w.cancelled - w.click) };
  } finally {
    await browser.close();
    await server.close();
  }
}

const sites = [['this', { root: DEMO.root, mounts: DEMO.mounts }]];
if (old) sites.unshift(['old', { root: join(old, 'www'), mounts: { ...DEMO.mounts, '/js/': join(old, 'js') } }]);
for (let i = 0; i < runs; i++) {
  for (const [name, site] of sites) console.log(JSON.stringify({ page: name, ...(await once(site)) }));
}
