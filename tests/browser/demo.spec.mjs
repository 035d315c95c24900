// End-to-end tests of the demo page (www/) in Debian's Chromium, served as `bash
// scripts/main.sh` serves it (scripts/serve.mjs's DEMO site): mesh the sphere and check the
// statistics, the drawn canvas (pixel read-back) and the downloads; the cut view; a long run
// of more than 500,000 tetrahedra that grows on screen with no main-thread task over 100 ms
// (a `longtask` PerformanceObserver) and is cancelled by a real click, acknowledged within
// 200 ms; no stale state after a new run, a cancel or an error; the layout at 1400x900; the
// gallery (each entry under 10 s, the downloads inside the 1400x900 viewport); a function
// with a syntax error ("Mesh it" disabled); a broken file (input and drag & drop); settings
// from the URL, `run` on load, no empty parameter; sharp features (the fandisk gallery entry:
// corners, feature edges drawn over the surface and through the cut; the toggle and the edge
// size in the URL); a cancel during optimization that keeps the mesh (statistics, downloads,
// the .msh read back by meshio); after a cancel in refinement, the progress line and the
// viewer agree; every frame draws the whole surface; the progress `fraction` runs from 0 to 1;
// a time per optimization stage; second order (`order=2`: 4 drawn triangles per 6-node
// triangle, a tetra10 .msh) and an OBJ's group names in the statistics. With
// DEMO_SCREENSHOT=1 the gallery test writes docs/demo.png.
// Chromium renders with SwiftShader (no GPU), as in CI.
//
// Run by `bash scripts/test.sh demo` (node --test tests/browser/demo.spec.mjs). Not named
// *.test.mjs, so that the `browser` stage (node --test tests/browser/) does not run it again.
// Screenshots go to target/demo-screenshots/.

import { after, before, test } from 'node:test';
import assert from 'node:assert/strict';
import { copyFileSync, mkdirSync, readFileSync } from 'node:fs';
import { spawnSync } from 'node:child_process';
import { join } from 'node:path';
import { DEMO, serve } from '../../scripts/serve.mjs';
import { ROOT, launch } from './browser.mjs';
import * as S from '../../www/settings.js';

const SHOTS = join(ROOT, 'target', 'demo-screenshots');
const RUN_MS = 120000;
/** With DEMO_SCREENSHOT=1 the gallery test writes the README's picture, docs/demo.png. */
const README_SHOT = process.env.DEMO_SCREENSHOT === '1' ? join(ROOT, 'docs', 'demo.png') : null;
/** The most a gallery entry may take, click to drawn result (ms). */
const GALLERY_MS = 10000;

let server;
let browser;

before(async () => {
  mkdirSync(SHOTS, { recursive: true });
  server = await serve(DEMO.root, { mounts: DEMO.mounts });
  browser = await launch();
});

after(async () => {
  await browser?.close();
  await server?.close();
});

/** A fresh page at `path`, idle (`ready`, or what `until` names). */
async function open(path = '', until = ['ready']) {
  // A persistent context's pages take no options: downloads are accepted by default.
  const page = await browser.newPage();
  await page.setViewportSize({ width: 1280, height: 800 });
  page.setDefaultTimeout(30000);
  await page.goto(server.url + path);
  await waitState(page, until, 60000);
  return page;
}

const state = (page) => page.evaluate(() => document.body.dataset.state);

async function waitState(page, states, timeout = RUN_MS) {
  try {
    await page.waitForFunction((s) => s.includes(document.body.dataset.state), states, { timeout, polling: 50 });
  } catch (e) {
    const now = await state(page).catch(() => '?');
    const err = await page.textContent('[data-testid=error]').catch(() => '');
    throw new Error(`state ${now}, waiting for ${states.join(' or ')}; error panel: ${err}\n${browser.logs.join('\n')}`, { cause: e });
  }
  return state(page);
}

/** The statistics panel's values, by key (numbers; null when shown as none). */
function stats(page) {
  return page.evaluate(() => {
    const o = {};
    for (const dd of document.querySelectorAll('[data-testid=stats] [data-stat]')) {
      const v = dd.dataset.value;
      o[dd.dataset.stat] = v === 'null' ? null : v === 'true' ? true : v === 'false' ? false : Number(v);
    }
    return o;
  });
}

/** Draws and counts the canvas's non-background pixels (WebGL read-back). */
const sample = (page) => page.evaluate(() => window.__delmeshDemo.viewer.sample());

async function assertDrawn(page, what) {
  const s = await sample(page);
  const share = s.foreground / (s.width * s.height);
  assert.ok(share > 0.03, `${what}: ${(100 * share).toFixed(1)}% of the canvas is not background`);
  assert.ok(s.colors > 8, `${what}: ${s.colors} distinct colours (shading and edges expected)`);
  return s;
}

const errorText = (page) => page.textContent('[data-testid=error]');
const errorVisible = (page) => page.isVisible('[data-testid=error]');

async function setCriteria(page, c) {
  for (const [k, v] of Object.entries(c)) await page.fill(`#${k}`, String(v));
}

/** The page works after whatever came before: the sphere meshes. */
async function assertStillWorks(page) {
  await page.selectOption('#domain-kind', 'sphere');
  await page.click('[data-testid=start]');
  assert.equal(await waitState(page, ['done', 'error']), 'done', await errorText(page));
  assert.equal(await errorVisible(page), false, 'no error shown after a good run');
  assert.ok((await stats(page)).vertices > 0);
}

/** Every parameter of a URL's query has a value, or is a bare flag: no `key=` with nothing after. */
function assertNoEmptyParameters(search) {
  const empty = search.replace(/^\?/, '').split('&').filter((kv) => /=$/.test(kv));
  assert.deepEqual(empty, [], `empty parameters in ${search}`);
}

/** The progress fractions of the page's last run: numbers from 0 to 1, never decreasing, 1 at the end. */
async function assertFractions(page) {
  const f = await page.evaluate(() => window.__delmeshDemo.fractions);
  assert.ok(f.length >= 2, `${f.length} progress events`);
  for (let i = 0; i < f.length; i++) {
    assert.ok(typeof f[i] === 'number' && f[i] >= 0 && f[i] <= 1, `fraction ${i}: ${f[i]}`);
    if (i > 0) assert.ok(f[i] >= f[i - 1], `fraction ${i}: ${f[i]} after ${f[i - 1]}`);
  }
  assert.ok(f[0] < 0.5, `the first fraction ${f[0]}`);
  assert.equal(f.at(-1), 1, 'the last fraction is 1');
  assert.equal(await page.getAttribute('[data-testid=progress]', 'data-fraction'), '1');
  assert.equal(await page.evaluate(() => document.getElementById('progress-bar').value), 1);
}

/** The download buttons are inside the viewport (no scrolling), every one of them. */
async function assertDownloadsVisible(page, what) {
  const r = await page.evaluate(() => ({
    buttons: [...document.querySelectorAll('[data-download]')].map((b) => {
      const x = b.getBoundingClientRect();
      return { kind: b.dataset.download, top: x.top, bottom: x.bottom, left: x.left, right: x.right, height: x.height };
    }),
    w: innerWidth,
    h: innerHeight,
    scrolled: [...document.querySelectorAll('*')].filter((e) => e.scrollTop > 0).length,
  }));
  assert.deepEqual(r.buttons.map((b) => b.kind), ['mesh', 'vtu', 'msh', 'off', 'stl']);
  for (const b of r.buttons) assert.ok(b.height > 0 && b.top >= 0 && b.bottom <= r.h && b.left >= 0 && b.right <= r.w, `${what}: .${b.kind} inside the ${r.w}x${r.h} viewport: ${JSON.stringify(b)}`);
  assert.equal(r.scrolled, 0, `${what}: nothing was scrolled`);
}

/** Downloads the .msh and reads it back with meshio: its tetrahedra and nodes. */
async function readMshDownload(page) {
  const [dl] = await Promise.all([page.waitForEvent('download'), page.click('[data-download=msh]')]);
  assert.match(dl.suggestedFilename(), /\.msh$/);
  const path = await dl.path();
  const head = readFileSync(path, 'utf8').slice(0, 40);
  assert.match(head, /^\$MeshFormat\n4\.1 0 8/, head);
  const py = 'import sys, json, meshio\nm = meshio.read(sys.argv[1], file_format="gmsh")\n' +
    'print(json.dumps({"points": len(m.points), "tetra": sum(len(c.data) for c in m.cells if c.type == "tetra")}))';
  const r = spawnSync('python3', ['-c', py, path], { encoding: 'utf8' });
  assert.equal(r.status, 0, `meshio could not read the .msh download: ${r.stderr}`);
  return JSON.parse(r.stdout);
}

function assertNoPageErrors() {
  const bad = browser.logs.filter((l) => l.startsWith('pageerror') || l.startsWith('requestfailed'));
  assert.deepEqual(bad, [], 'no uncaught errors or failed requests in the page');
}

test('the sphere: statistics, histogram, a drawn canvas, downloads', async () => {
  const page = await open();
  assert.equal(await page.inputValue('#domain-kind'), 'sphere');
  // Defaults scaled to the sphere's bounding radius 2: CGAL's sphere example.
  assert.equal(await page.inputValue('#facetSize'), '0.1');
  assert.equal(await page.inputValue('#facetAngle'), '30');
  // Before the first run the results column says what it will show.
  assert.equal(await page.isVisible('[data-testid=results-intro]'), true);
  assert.match(await page.textContent('[data-testid=results-intro]'), /Mesh it[\s\S]*\.msh[\s\S]*statistics[\s\S]*histogram/);
  assertNoEmptyParameters(await page.evaluate(() => location.search));
  const t0 = Date.now();
  await page.click('[data-testid=start]');
  assert.equal(await waitState(page, ['done', 'error']), 'done', await errorText(page));
  const s = await stats(page);
  console.log(`# sphere meshed and shown in ${Date.now() - t0} ms: ${s.vertices} vertices, ${s.cells} cells, min facet angle ${s.minFacetAngleDeg}`);
  assert.ok(s.vertices > 0 && s.cells > 0 && s.boundaryFacets > 0, JSON.stringify(s));
  assert.ok(s.minFacetAngleDeg >= 30, `min facet angle ${s.minFacetAngleDeg}`);
  assert.equal(s.complete, true);
  assert.equal(await page.locator('#histogram svg rect[data-bin]').count(), 18, 'a bar per 10 degrees');
  // Optimized by default (perturb, then exude): the histogram before it beside, the stages listed.
  assert.equal(await page.locator('#histogram svg rect[data-before]').count(), 18, 'the histogram before optimization');
  assert.ok(s.optimizeS > 0, `optimizeS ${s.optimizeS}`);
  assert.match(await page.textContent('[data-stat=stages]'), /perturb .* → .*exude/);
  assert.ok(s.minDihedralDeg > 10, `min dihedral ${s.minDihedralDeg}`);
  assert.match(await page.textContent('[data-testid=progress]'), /done/);
  assert.equal(await page.isVisible('[data-testid=results-intro]'), false, 'the results replace the explanation');
  await assertFractions(page);
  const snaps = await page.evaluate(() => window.__delmeshDemo.snapshots.length);
  assert.ok(snaps >= 1, `${snaps} snapshots shown during the run`);
  await assertDrawn(page, 'the sphere');
  await page.screenshot({ path: join(SHOTS, 'sphere.png') });
  await page.locator('[data-testid=stats]').screenshot({ path: join(SHOTS, 'sphere-stats.png') });

  for (const [kind, head] of [['mesh', 'MeshVersionFormatted'], ['vtu', '<?xml'], ['off', 'OFF']]) {
    const [dl] = await Promise.all([page.waitForEvent('download'), page.click(`[data-download=${kind}]`)]);
    assert.equal(dl.suggestedFilename(), `sphere.${kind}`);
    const text = readFileSync(await dl.path(), 'utf8');
    assert.ok(text.startsWith(head), `${kind} starts with ${head}: ${text.slice(0, 40)}`);
    if (kind === 'vtu') assert.match(text, /<VTKFile/);
  }
  const msh = await readMshDownload(page);
  assert.deepEqual(msh, { points: s.vertices, tetra: s.cells }, 'the .msh download holds the mesh of the statistics');
  assertNoPageErrors();
  await page.close();
});

test('cut view: tetrahedra at the plane, by quality with a legend; all tetrahedra behind it; slivers', async () => {
  const page = await open('?implicit=nested_spheres&run', ['done', 'error']);
  assert.equal(await state(page), 'done', await errorText(page));
  assert.equal((await stats(page)).subdomains, 2);
  await page.selectOption('#colorBy', 'subdomain');
  const whole = await assertDrawn(page, 'nested spheres by subdomain');
  await page.check('#clip');
  await page.selectOption('#clipAxis', '1');
  await page.fill('#clipPos', '550');
  await page.dispatchEvent('#clipPos', 'input');
  const cut = await assertDrawn(page, 'the cut by subdomain');
  assert.notEqual(cut.foreground, whole.foreground, 'the cut changes the picture');
  await page.screenshot({ path: join(SHOTS, 'cut-subdomains.png') });

  await page.selectOption('#colorBy', 'quality');
  assert.equal(await page.isVisible('#legend'), true, 'the quality legend is shown');
  await page.waitForFunction(() => window.__delmeshDemo.viewer.quality !== null);
  await assertDrawn(page, 'the cut by quality');
  assert.match(await page.textContent('#sliver-count'), /of [\d,]+ tetrahedra have a dihedral angle below 10°/);
  await page.screenshot({ path: join(SHOTS, 'cut-quality.png') });

  await page.selectOption('#clipMode', 'behind');
  await page.check('#clipFlip');
  await assertDrawn(page, 'all tetrahedra behind the plane');
  await page.screenshot({ path: join(SHOTS, 'cut-behind.png') });

  await page.uncheck('#clip');
  await page.check('#slivers');
  await page.fill('#sliverAngle', '15');
  await page.dispatchEvent('#sliverAngle', 'input');
  await assertDrawn(page, 'slivers in a ghost surface');
  const note = await page.textContent('#sliver-count');
  const n = Number(note.replace(/,/g, '').match(/^(\d+) of/)[1]);
  const q = await page.evaluate(() => Array.from(window.__delmeshDemo.viewer.quality).filter((x) => x < 15).length);
  assert.equal(n, q, note);
  await page.screenshot({ path: join(SHOTS, 'slivers.png') });
  assertNoPageErrors();
  await page.close();
});

/** Long tasks (PerformanceObserver 'longtask') from now on, and the time of Cancel's click and of the cancelled state. */
function watchMainThread(page) {
  return page.evaluate(() => {
    const w = { long: [], t0: performance.now(), stopped: false };
    window.__watch = w;
    new PerformanceObserver((l) => {
      for (const e of l.getEntries()) if (!w.stopped) w.long.push({ t: Math.round(e.startTime - w.t0), ms: Math.round(e.duration) });
    }).observe({ type: 'longtask' });
    document.addEventListener('click', (e) => {
      if (e.target.closest('[data-testid=cancel]')) w.click = e.timeStamp;
    }, true);
    new MutationObserver(() => {
      if (document.body.dataset.state === 'cancelled' && w.cancelled === undefined) {
        w.cancelled = performance.now();
        w.stopped = true;
      }
    }).observe(document.body, { attributes: true, attributeFilter: ['data-state'] });
  });
}

test('a long run (over 500,000 tetrahedra): it grows on screen, no main-thread task over 100 ms, Cancel acknowledged within 200 ms', async () => {
  const page = await open();
  await page.setViewportSize({ width: 1400, height: 900 });
  await page.selectOption('#domain-kind', 'torus');
  // About 700k vertices (4 million tetrahedra) when complete: far longer than the run takes
  // to pass 500k tetrahedra, when it is cancelled (DEVELOPERS.md: cancel tests must not
  // depend on meshing speed).
  await setCriteria(page, { facetSize: 0.015, facetDistance: 0.003, cellSize: 0.015 });
  await watchMainThread(page);
  await page.click('[data-testid=start]');
  assert.equal(await waitState(page, ['running']), 'running');
  // While it runs: timer gaps on the main thread, and an orbit with the mouse.
  const gap = page.evaluate(
    () =>
      new Promise((resolve) => {
        let last = performance.now();
        let worst = 0;
        const id = setInterval(() => {
          const t = performance.now();
          worst = Math.max(worst, t - last);
          last = t;
        }, 10);
        setTimeout(() => {
          clearInterval(id);
          resolve(worst);
        }, 3000);
      }),
  );
  await page.waitForFunction(() => window.__delmeshDemo.snapshots.length >= 1, null, { timeout: 20000 });
  const yaw0 = await page.evaluate(() => window.__delmeshDemo.viewer.camera.yaw);
  const box = await page.locator('[data-testid=viewer]').boundingBox();
  await page.mouse.move(box.x + box.width / 2, box.y + box.height / 2);
  await page.mouse.down();
  for (let i = 1; i <= 10; i++) await page.mouse.move(box.x + box.width / 2 + 15 * i, box.y + box.height / 2 + 3 * i);
  await page.mouse.up();
  const yaw1 = await page.evaluate(() => window.__delmeshDemo.viewer.camera.yaw);
  assert.notEqual(yaw1, yaw0, 'the view orbits while meshing');
  const worst = await gap;
  console.log(`# longest main-thread timer gap while meshing and orbiting: ${worst.toFixed(0)} ms`);
  assert.ok(worst < 250, `the page stayed responsive (longest gap ${worst.toFixed(0)} ms)`);
  await page.waitForFunction(() => window.__delmeshDemo.snapshots.length >= 3, null, { timeout: 30000 });
  assert.equal(await state(page), 'running', 'still running: a long run');
  const snaps = await page.evaluate(() => window.__delmeshDemo.snapshots);
  const shown = snaps.filter((s) => s.triangles > 0);
  assert.ok(shown.length >= 2, JSON.stringify(snaps));
  for (let i = 1; i < snaps.length; i++) {
    assert.ok(snaps[i].t - snaps[i - 1].t < 1500, `snapshots at least about once a second: ${JSON.stringify(snaps)}`);
  }
  const grew = snaps.at(-1).triangles + snaps.at(-1).tetrahedra > snaps[0].triangles + snaps[0].tetrahedra;
  assert.ok(grew, `the mesh grows: ${JSON.stringify(snaps)}`);
  const progress = await page.textContent('[data-testid=progress]');
  assert.match(progress, /vertices/);
  await assertDrawn(page, 'a partial mesh');
  await page.screenshot({ path: join(SHOTS, 'growing.png') });

  // On to more than 500,000 tetrahedra (the progress counts the restricted cells).
  await page.waitForFunction(() => Number(document.querySelector('[data-testid=progress]').dataset.cells) >= 500000, null, { timeout: 120000, polling: 100 });
  assert.equal(await state(page), 'running', 'still running past 500,000 tetrahedra');
  const cells = await page.evaluate(() => Number(document.querySelector('[data-testid=progress]').dataset.cells));
  await page.click('[data-testid=cancel]');
  assert.equal(await waitState(page, ['cancelled', 'done', 'error'], 10000), 'cancelled');
  const w = await page.evaluate(() => window.__watch);
  const longest = Math.max(0, ...w.long.map((l) => l.ms));
  const ack = w.cancelled - w.click;
  console.log(`# ${cells} tetrahedra at Cancel; main-thread long tasks during the run: ${JSON.stringify(w.long)}; worst ${longest} ms; Cancel acknowledged ${ack.toFixed(0)} ms after the click`);
  // Checked first, as they do not depend on the machine's load: the progress line gives the
  // counts of the mesh the viewer shows (the last snapshot).
  const agree = await page.evaluate(() => ({ text: document.getElementById('progress-text').textContent, counts: window.__delmeshDemo.viewer.counts }));
  const fmt = (n) => n.toLocaleString('en-US');
  assert.ok(agree.counts.vertices > 0, JSON.stringify(agree));
  assert.ok(agree.text.includes(`${fmt(agree.counts.vertices)} vertices`) && agree.text.includes(`${fmt(agree.counts.tetrahedra)} tetrahedra`), `the progress line agrees with the viewer: ${JSON.stringify(agree)}`);
  // Every frame drew the whole surface of what it showed (no subset: no speckle).
  assert.equal(await page.evaluate(() => window.__delmeshDemo.viewer.partialFrames), 0, 'frames that drew part of the surface');
  assert.ok(longest < 100, `no main-thread task over 100 ms during the run: ${JSON.stringify(w.long)}`);
  assert.ok(w.click !== undefined && ack >= 0 && ack < 200, `Cancel acknowledged ${ack.toFixed(0)} ms after the click`);
  assert.match(await page.textContent('[data-testid=progress]'), /cancelled/);
  assert.equal(await page.getAttribute('[data-testid=progress]', 'data-outcome'), 'cancelled');
  assert.equal(await page.isEnabled('[data-testid=start]'), true);
  assert.equal(await page.isEnabled('[data-testid=cancel]'), false);
  assert.equal(await errorVisible(page), false);
  await page.click('#defaults');
  await assertStillWorks(page);
  assertNoPageErrors();
  await page.close();
});

test('cancel during optimization keeps the mesh: drawn, statistics, downloads (.msh read back by meshio), "cancelled" said plainly', async () => {
  const page = await open();
  await page.setViewportSize({ width: 1400, height: 900 });
  // About 25,000 vertices: the default perturbation runs for seconds, far longer than the
  // click takes once the optimization has started.
  await setCriteria(page, { facetSize: 0.05, facetDistance: 0.0125, cellSize: 0.05 });
  await page.click('[data-testid=start]');
  await page.waitForFunction(() => document.querySelector('[data-testid=progress]').dataset.phase === 'optimize', null, { timeout: RUN_MS, polling: 20 });
  await page.click('[data-testid=cancel]');
  assert.equal(await waitState(page, ['cancelled', 'done', 'error']), 'cancelled', await errorText(page));
  const text = await page.textContent('#progress-text');
  assert.match(text, /^cancelled during optimization \((perturb|exude)\)/, text);
  assert.match(text, /complete and valid/);
  assert.equal(await page.isVisible('[data-testid=stats]'), true, 'the statistics of the mesh kept');
  const s = await stats(page);
  assert.ok(s.vertices > 10000 && s.cells > 50000, JSON.stringify(s));
  // The progress line, the statistics and the viewer speak of the same mesh.
  const counts = await page.evaluate(() => window.__delmeshDemo.viewer.counts);
  assert.equal(counts.vertices, s.vertices);
  assert.equal(counts.tetrahedra, s.cells);
  assert.ok(text.includes(`${s.vertices.toLocaleString('en-US')} vertices`), text);
  await assertDrawn(page, 'the mesh kept after a cancel');
  await assertDownloadsVisible(page, 'after a cancel');
  const msh = await readMshDownload(page);
  assert.deepEqual(msh, { points: s.vertices, tetra: s.cells });
  const [dl] = await Promise.all([page.waitForEvent('download'), page.click('[data-download=mesh]')]);
  assert.ok(readFileSync(await dl.path(), 'utf8').startsWith('MeshVersionFormatted'));
  await page.screenshot({ path: join(SHOTS, 'cancelled-during-optimization.png') });
  assertNoPageErrors();
  await page.close();
});

test('a time per optimization stage: in the form, the URL and the options; the stages stop there', async () => {
  const settings = { ...S.defaultSettings(), optimizeTimeLimit: 0.5 };
  const o = S.meshOptions(settings, null);
  assert.deepEqual(o.optimize, { lloyd: false, odt: false, perturb: { timeLimit: 0.5 }, exude: { timeLimit: 0.5 } });
  const back = S.fromQuery(`?${S.toQuery(settings)}`, ['sphere']);
  assert.deepEqual(back.settings, settings);
  const page = await open('?implicit=sphere&facetSize=0.05&facetDistance=0.0125&cellSize=0.05&optimizeTimeLimit=0.3');
  assert.equal(await page.inputValue('#optimizeTimeLimit'), '0.3');
  await page.fill('#optimizeTimeLimit', '0.25');
  assert.match(await page.evaluate(() => location.search), /(\?|&)optimizeTimeLimit=0\.25(&|$)/);
  await page.click('[data-testid=start]');
  assert.equal(await waitState(page, ['done', 'error']), 'done', await errorText(page));
  const stages = await page.evaluate(() => window.__delmeshDemo.result.stats.stages);
  assert.deepEqual(stages.map((x) => x.stage), ['perturb', 'exude']);
  for (const x of stages) assert.ok(x.seconds < 0.25 + 0.5, `${x.stage} ran ${x.seconds} s with a limit of 0.25 s`);
  assert.ok(stages.some((x) => x.stop === 'time_limit'), JSON.stringify(stages));
  await page.close();
});

test('a function with a syntax error: shown inline and on Start; a throwing one: the error names it; then the page works', async () => {
  const page = await open();
  await page.selectOption('#domain-kind', 'function');
  assert.equal(await page.isVisible('#source'), true);
  await page.fill('#source', 'return x*x + y*y +* z*z - 1;');
  await page.waitForSelector('#source-error:not([hidden])');
  assert.match(await page.textContent('#source-error'), /SyntaxError/);
  // "Mesh it" is disabled while the function has a syntax error, and says why.
  assert.equal(await page.isDisabled('[data-testid=start]'), true);
  assert.match(await page.getAttribute('[data-testid=start]', 'title'), /SyntaxError/);
  // Another domain: enabled again; back to the function: disabled again.
  await page.selectOption('#domain-kind', 'torus');
  assert.equal(await page.isEnabled('[data-testid=start]'), true);
  await page.selectOption('#domain-kind', 'function');
  await page.fill('#source', 'return x*x + y*y +* z*z - 1;');
  await page.waitForSelector('#source-error:not([hidden])');
  assert.equal(await page.isDisabled('[data-testid=start]'), true);
  // Submitting anyway (Enter in a field) is refused with the error.
  await page.evaluate(() => document.getElementById('settings').requestSubmit());
  assert.equal(await waitState(page, ['error']), 'error');
  assert.equal(await errorVisible(page), true);
  assert.match(await errorText(page), /SyntaxError/);

  // Fine at the probe point, throws elsewhere: the worker's error comes back, named.
  await page.fill('#source', 'if (x > 0.5) throw new Error("boom"); return x*x + y*y + z*z - 1;');
  await page.waitForSelector('#source-error', { state: 'hidden' });
  await page.click('[data-testid=start]');
  assert.equal(await waitState(page, ['done', 'error']), 'error');
  assert.match(await errorText(page), /boom/);
  assert.match(await errorText(page), /source/);

  await page.fill('#source', 'return x*x + y*y + z*z - 1;');
  await page.click('[data-testid=start]');
  assert.equal(await waitState(page, ['done', 'error']), 'done', await errorText(page));
  assert.equal(await errorVisible(page), false);
  assert.ok((await stats(page)).vertices > 0);
  assert.match(await page.evaluate(() => location.search), /source=return/);
  assertNoPageErrors();
  await page.close();
});

test('a broken file (input, unknown type, drag & drop) shows an error and leaves the page usable', async () => {
  const page = await open();
  await page.selectOption('#domain-kind', 'file');
  await page.setInputFiles('#file', { name: 'broken.off', mimeType: 'text/plain', buffer: Buffer.from('OFF\n3 1 0\n0 0 0\n1 0 nonsense\n') });
  assert.equal(await waitState(page, ['done', 'error']), 'error');
  assert.equal(await errorVisible(page), true);
  const msg = await errorText(page);
  console.log(`# error for broken.off: ${msg}`);
  assert.ok(msg.length > 10, msg);
  assert.match(await page.textContent('#file-name'), /broken\.off/);

  await page.setInputFiles('#file', { name: 'notes.txt', mimeType: 'text/plain', buffer: Buffer.from('hello') });
  assert.equal(await waitState(page, ['error']), 'error');
  assert.match(await errorText(page), /cannot tell/);

  // A drop anywhere on the page loads the file (and meshes it).
  await page.evaluate(() => {
    const dt = new DataTransfer();
    dt.items.add(new File(['solid broken\n  facet normal 0 0 1\n'], 'broken.stl'));
    for (const type of ['dragenter', 'dragover', 'drop']) {
      document.getElementById('stage').dispatchEvent(new DragEvent(type, { dataTransfer: dt, bubbles: true, cancelable: true }));
    }
  });
  await page.waitForFunction(() => document.getElementById('file-name').textContent.includes('broken.stl'));
  assert.equal(await waitState(page, ['done', 'error']), 'error');
  assert.equal(await errorVisible(page), true);
  assert.equal(await page.isHidden('#drop'), true, 'the drop overlay is gone');
  await page.screenshot({ path: join(SHOTS, 'broken-file.png') });
  await assertStillWorks(page);
  assertNoPageErrors();
  await page.close();
});

test('optimization toggles: the stages from the URL and the form, the stage in the progress bar', async () => {
  // No stage: no histogram before optimization, no optimization time.
  let page = await open('?implicit=sphere&perturb=0&exude=0&run', ['done', 'error']);
  assert.equal(await state(page), 'done', await errorText(page));
  assert.equal(await page.isChecked('#opt-perturb'), false);
  assert.equal(await page.locator('#histogram svg rect[data-before]').count(), 0);
  assert.equal((await stats(page)).optimizeS, 0);
  await page.close();
  // ODT checked in the form: its stage shows in the progress bar while it runs, and in the stages.
  page = await open('?implicit=torus&facetSize=0.2&cellSize=0.2');
  await page.check('#opt-odt');
  assert.match(await page.getAttribute('#share', 'href'), /odt=1/);
  const seen = page.evaluate(
    () =>
      new Promise((resolve) => {
        const p = document.querySelector('[data-testid=progress]');
        const stages = new Set();
        new MutationObserver(() => {
          if (p.dataset.phase === 'optimize' && p.dataset.stage) stages.add(p.dataset.stage + ': ' + p.textContent.trim().split('\n')[0]);
          if (document.body.dataset.state === 'done') resolve([...stages]);
        }).observe(document.body, { attributes: true, subtree: true, childList: true, characterData: true });
      }),
  );
  await page.click('[data-testid=start]');
  const stages = await seen;
  assert.ok(stages.some((x) => /^odt: optimizing: odt \(stage 1 of 3\)/.test(x)), stages.join(' | '));
  assert.equal(await waitState(page, ['done', 'error']), 'done', await errorText(page));
  assert.match(await page.textContent('[data-stat=stages]'), /^odt .*perturb .*exude/);
  assertNoPageErrors();
  await page.close();
});

test('the URL holds the settings: ?implicit=torus&facetSize=0.1&run meshes on load', async () => {
  const page = await open('?implicit=torus&facetSize=0.1&run', ['done', 'error']);
  assert.equal(await state(page), 'done', await errorText(page));
  assert.equal(await page.inputValue('#domain-kind'), 'torus');
  assert.equal(await page.inputValue('#facetSize'), '0.1');
  const s = await stats(page);
  assert.ok(s.vertices > 0 && s.cells > 0, JSON.stringify(s));
  assert.ok(s.minFacetAngleDeg >= 30, `min facet angle ${s.minFacetAngleDeg}`);
  const search = await page.evaluate(() => location.search);
  assert.match(search, /implicit=torus/);
  assert.match(search, /facetSize=0\.1(&|$)/);
  assertNoEmptyParameters(search);
  assertNoEmptyParameters(await page.getAttribute('#share', 'href'));
  // An unused criterion is written `none`, never empty.
  await page.fill('#cellSize', '');
  assert.match(await page.evaluate(() => location.search), /(\?|&)cellSize=none(&|$)/);
  assertNoEmptyParameters(await page.evaluate(() => location.search));
  assert.match(await page.getAttribute('#share', 'href'), /&run$/);
  await assertDrawn(page, 'the torus');
  await page.screenshot({ path: join(SHOTS, 'torus-from-url.png') });
  await page.close();

  // A function from the URL, surface only.
  const src = encodeURIComponent('return x**4 + y**4 + z**4 - 1;');
  const p2 = await open(`?source=${src}&boundingRadius=1.5&surfaceOnly&seed=3&run`, ['done', 'error']);
  assert.equal(await state(p2), 'done', await errorText(p2));
  assert.equal(await p2.inputValue('#domain-kind'), 'function');
  assert.equal(await p2.inputValue('#source'), 'return x**4 + y**4 + z**4 - 1;');
  assert.equal(await p2.isChecked('#surfaceOnly'), true);
  assert.equal(await p2.inputValue('#seed'), '3');
  const s2 = await stats(p2);
  assert.ok(s2.boundaryFacets > 0 && s2.cells === 0, JSON.stringify(s2));
  await assertDrawn(p2, 'the rounded cube');
  assertNoPageErrors();
  await p2.close();
});

test('the viewer: touch orbit and pinch zoom; a million tetrahedra shown, cut and coloured without freezing', async () => {
  const page = await open('?run', ['done', 'error']);
  assert.equal(await state(page), 'done', await errorText(page));
  // Touch: one finger orbits, two fingers pinch (synthetic pointer events on the canvas).
  const cam = await page.evaluate(() => {
    const cv = document.querySelector('[data-testid=viewer]');
    const v = window.__delmeshDemo.viewer;
    const r = cv.getBoundingClientRect();
    const x = r.left + r.width / 2;
    const y = r.top + r.height / 2;
    const ev = (type, id, px, py) =>
      cv.dispatchEvent(new PointerEvent(type, { pointerId: id, pointerType: 'touch', clientX: px, clientY: py, bubbles: true, isPrimary: id === 1 }));
    const before = { ...v.camera };
    ev('pointerdown', 1, x, y);
    for (let i = 1; i <= 5; i++) ev('pointermove', 1, x + 20 * i, y);
    ev('pointerup', 1, x + 100, y);
    const orbited = { ...v.camera };
    ev('pointerdown', 1, x - 20, y);
    ev('pointerdown', 2, x + 20, y);
    for (let i = 1; i <= 5; i++) {
      ev('pointermove', 1, x - 20 - 20 * i, y);
      ev('pointermove', 2, x + 20 + 20 * i, y);
    }
    ev('pointerup', 1, x - 120, y);
    ev('pointerup', 2, x + 120, y);
    return { before, orbited, after: { ...v.camera } };
  });
  assert.notEqual(cam.orbited.yaw, cam.before.yaw, 'one finger orbits');
  assert.ok(cam.after.dist < cam.orbited.dist * 0.5, `spreading two fingers zooms in: ${cam.orbited.dist} -> ${cam.after.dist}`);
  await page.click('#fit');

  // A structured grid of 56^3 cubes, 6 tetrahedra each: 1,053,696 tetrahedra.
  const r = await page.evaluate(async () => {
    const long = [];
    new PerformanceObserver((l) => {
      for (const e of l.getEntries()) long.push(Math.round(e.duration));
    }).observe({ type: 'longtask' });
    const n = 56;
    const m = n + 1;
    const positions = new Float64Array(3 * m * m * m);
    for (let k = 0, i = 0; k < m; k++) {
      for (let j = 0; j < m; j++) {
        for (let h = 0; h < m; h++, i++) positions.set([h / n, j / n, k / n], 3 * i);
      }
    }
    const id = (c) => c[0] + m * (c[1] + m * c[2]);
    const tetrahedra = new Uint32Array(24 * n * n * n);
    const perms = [[0, 1, 2], [0, 2, 1], [1, 0, 2], [1, 2, 0], [2, 0, 1], [2, 1, 0]];
    let t = 0;
    for (let k = 0; k < n; k++) {
      for (let j = 0; j < n; j++) {
        for (let h = 0; h < n; h++) {
          for (const pr of perms) {
            const c = [h, j, k];
            tetrahedra[t++] = id(c);
            for (const a of pr) {
              c[a]++;
              tetrahedra[t++] = id(c);
            }
          }
        }
      }
    }
    const tris = [];
    for (let a = 0; a < n; a++) {
      for (let b = 0; b < n; b++) {
        for (const w of [0, n]) {
          for (const f of [(u, v) => [u, v, w], (u, v) => [u, w, v], (u, v) => [w, u, v]]) {
            tris.push(id(f(a, b)), id(f(a + 1, b)), id(f(a + 1, b + 1)), id(f(a, b)), id(f(a + 1, b + 1)), id(f(a, b + 1)));
          }
        }
      }
    }
    const triangles = new Uint32Array(tris);
    const nt = triangles.length / 3;
    const mesh = {
      positions,
      tetrahedra,
      tetrahedronLabels: new Int32Array(tetrahedra.length / 4).fill(1),
      triangles,
      triangleLabels: new Int32Array(nt),
      triangleSubdomains: new Int32Array(2 * nt).fill(1),
    };
    await new Promise((res) => setTimeout(res, 50));
    long.length = 0;
    const v = window.__delmeshDemo.viewer;
    const out = { tetrahedra: tetrahedra.length / 4 };
    let t0 = performance.now();
    v.setMesh(mesh, { fit: true });
    out.setMeshMs = performance.now() - t0;
    await v.drawn();
    out.shownMs = performance.now() - t0;
    t0 = performance.now();
    v.set({ colorBy: 'quality', clip: true, clipMode: 'crossing', clipPos: 0.5 });
    while (v.quality === null) await new Promise((res) => setTimeout(res, 10));
    out.qualityMs = performance.now() - t0;
    out.minQuality = Math.min(...v.quality.subarray(0, 1000));
    const s = await v.sample();
    out.foreground = s.foreground / (s.width * s.height);
    t0 = performance.now();
    for (let i = 0; i < 10; i++) v.set({ clipPos: 0.2 + i * 0.05 });
    out.sliderMs = (performance.now() - t0) / 10;
    await v.drawn();
    out.slidesDrawnMs = performance.now() - t0;
    out.longTasks = long;
    return out;
  });
  console.log(`# a million tetrahedra: ${JSON.stringify(r)}`);
  assert.equal(r.tetrahedra, 1053696);
  // The page hands the arrays to the render worker; the drawing happens there.
  assert.ok(r.setMeshMs < 150, `setMesh costs ${r.setMeshMs} ms of main thread`);
  assert.ok(r.shownMs < 10000, `shown ${r.shownMs} ms after setMesh`);
  assert.ok(Math.abs(r.minQuality - 45) < 0.01, `Kuhn tetrahedra have a 45 degree minimum dihedral angle, got ${r.minQuality}`);
  assert.ok(r.foreground > 0.05, `the cut grid is drawn (${r.foreground})`);
  assert.ok(r.sliderMs < 20, `a slider move costs ${r.sliderMs} ms of main thread`);
  // Building the grid itself takes a long task in the test; the viewer's own work does not.
  assert.ok(Math.max(0, ...r.longTasks) < 150, `no long freeze: long tasks ${r.longTasks}`);
  await page.screenshot({ path: join(SHOTS, 'million.png') });
  assertNoPageErrors();
  await page.close();
});

test('sample files: a surface (elephant.off) and a labelled image (liver.inr.gz) mesh', async () => {
  const page = await open();
  await page.selectOption('#domain-kind', 'file');
  for (const name of ['elephant.off', 'liver.inr.gz']) {
    await page.click(`[data-sample="${name}"]`);
    await page.waitForFunction((n) => document.getElementById('file-name').textContent.startsWith(n), name);
    assert.equal(await waitState(page, ['done', 'error']), 'done', await errorText(page));
    const s = await stats(page);
    assert.ok(s.vertices > 0 && s.cells > 0 && s.boundaryFacets > 0, `${name}: ${JSON.stringify(s)}`);
    await assertDrawn(page, name);
    await page.screenshot({ path: join(SHOTS, `${name.replace(/\..*/, '')}.png`) });
    // Sharp features are detected on surfaces: the toggle is off for the image, and says why.
    const image = name.endsWith('.inr.gz');
    assert.equal(await page.isDisabled('#features'), image, `${name}: the features toggle is ${image ? 'disabled' : 'enabled'}`);
    if (image) assert.match(await page.getAttribute('#features-row', 'title'), /detected on surfaces/);
  }
  assertNoPageErrors();
  await page.close();
});

test('no stale state: a new run, a cancel and an error clear the last result, its statistics and its done line', async () => {
  const page = await open();
  await page.click('[data-testid=start]');
  assert.equal(await waitState(page, ['done', 'error']), 'done', await errorText(page));
  assert.equal(await page.isVisible('[data-testid=stats]'), true);
  assert.match(await page.textContent('[data-testid=progress]'), /done/);
  // A new (long) run: the old statistics, histogram and "done" go at once.
  await page.selectOption('#domain-kind', 'torus');
  await setCriteria(page, { facetSize: 0.015, facetDistance: 0.003, cellSize: 0.015 });
  await page.click('[data-testid=start]');
  assert.equal(await state(page), 'running');
  const during = await page.evaluate(() => ({
    stats: !document.querySelector('[data-testid=stats]').hidden,
    rows: document.querySelectorAll('[data-testid=stats] [data-stat]').length,
    histogram: document.querySelectorAll('#histogram svg').length,
    progress: document.querySelector('[data-testid=progress]').textContent,
    result: window.__delmeshDemo.result !== null,
  }));
  assert.deepEqual({ ...during, progress: /done/.test(during.progress) }, { stats: false, rows: 0, histogram: 0, progress: false, result: false }, JSON.stringify(during));
  await page.waitForFunction(() => window.__delmeshDemo.snapshots.length >= 1, null, { timeout: 20000 });
  await page.click('[data-testid=cancel]');
  assert.equal(await waitState(page, ['cancelled']), 'cancelled');
  assert.equal(await page.getAttribute('[data-testid=progress]', 'data-outcome'), 'cancelled');
  assert.match((await page.textContent('#progress-text')).trim(), /^cancelled/);
  assert.equal(await page.isVisible('[data-testid=stats]'), false, 'a cancelled run has no statistics');
  // An error: nothing of an earlier run stays on screen.
  await page.selectOption('#domain-kind', 'sphere');
  await page.click('#defaults');
  await page.click('[data-testid=start]');
  assert.equal(await waitState(page, ['done', 'error']), 'done', await errorText(page));
  await page.selectOption('#domain-kind', 'function');
  await page.fill('#source', 'return 1;');
  await page.click('[data-testid=start]');
  assert.equal(await waitState(page, ['done', 'error']), 'error');
  assert.match(await errorText(page), /no surface found/);
  const after = await page.evaluate(() => ({
    stats: !document.querySelector('[data-testid=stats]').hidden,
    progress: document.querySelector('[data-testid=progress]').textContent,
    outcome: document.querySelector('[data-testid=progress]').dataset.outcome,
    result: window.__delmeshDemo.result !== null,
    triangles: window.__delmeshDemo.viewer.counts.triangles,
  }));
  assert.deepEqual({ ...after, progress: after.progress.trim() }, { stats: false, progress: 'failed', outcome: 'error', result: false, triangles: 0 }, JSON.stringify(after));
  // And a run after the error shows only its own result.
  await page.fill('#source', 'return x*x + y*y + z*z - 1;');
  await page.click('[data-testid=start]');
  assert.equal(await waitState(page, ['done', 'error']), 'done', await errorText(page));
  assert.equal(await errorVisible(page), false);
  assertNoPageErrors();
  await page.close();
});

test('layout at 1400x900: statistics, histogram and downloads visible without scrolling; readable labels; the domain selector not truncated; the up axis re-fits the view', async () => {
  const page = await open();
  await page.setViewportSize({ width: 1400, height: 900 });
  await page.click('[data-testid=start]');
  assert.equal(await waitState(page, ['done', 'error']), 'done', await errorText(page));
  const boxes = await page.evaluate(() => {
    const r = (sel) => {
      const b = document.querySelector(sel).getBoundingClientRect();
      return { top: b.top, bottom: b.bottom, left: b.left, right: b.right, height: b.height };
    };
    const scrollers = [...document.querySelectorAll('*')].filter((e) => e.scrollTop > 0).length;
    return { stats: r('[data-testid=stats]'), histogram: r('#histogram'), downloads: r('.downloads'), start: r('[data-testid=start]'), viewer: r('[data-testid=viewer]'), scrollers, w: innerWidth, h: innerHeight };
  });
  for (const k of ['histogram', 'downloads', 'start']) {
    assert.ok(boxes[k].height > 0 && boxes[k].top >= 0 && boxes[k].bottom <= boxes.h && boxes[k].right <= boxes.w, `${k} visible without scrolling: ${JSON.stringify(boxes[k])}`);
  }
  assert.equal(boxes.scrollers, 0, 'nothing was scrolled');
  assert.ok(boxes.viewer.right - boxes.viewer.left >= 600, `the viewer keeps room: ${JSON.stringify(boxes.viewer)}`);
  // Labels for people, the API's (CGAL's) names as secondary text.
  const labels = await page.evaluate(() => ({
    facetSize: document.querySelector('#facetSize').closest('label').innerText,
    dihedral: document.querySelector('[data-stat=dihedralLt10]').previousElementSibling.innerText,
    dihedralTip: document.querySelector('[data-stat=dihedralLt10]').title,
  }));
  assert.match(labels.facetSize, /Max\. surface triangle size\s+facetSize/);
  assert.match(labels.dihedral, /Dihedral angles < 10°\s+dihedralLt10/);
  assert.match(labels.dihedralTip, /6 per tetrahedron/, 'the statistics say what they count');
  // Every entry of the domain selector fits it.
  const fit = await page.evaluate(() => {
    const sel = document.getElementById('domain-kind');
    const ctx = document.createElement('canvas').getContext('2d');
    ctx.font = getComputedStyle(sel).font;
    const widest = Math.max(...[...sel.options].map((o) => ctx.measureText(o.text).width));
    return { widest, room: sel.clientWidth - 28 };
  });
  assert.ok(fit.widest <= fit.room, `the longest entry (${fit.widest.toFixed(0)} px) fits the selector (${fit.room} px)`);
  // Pan away, then change the up axis: the view is framed again.
  const cam = await page.evaluate(() => {
    const v = window.__delmeshDemo.viewer;
    v.camera.target = [3, 3, 3];
    v.camera.dist *= 4;
    return { ...v.camera };
  });
  await page.selectOption('#up', 'y');
  const cam2 = await page.evaluate(() => ({ ...window.__delmeshDemo.viewer.camera }));
  assert.deepEqual(cam2.target, [0, 0, 0], 'the target is the mesh centre again');
  assert.ok(cam2.dist < cam.dist / 2, `the distance fits the mesh again: ${cam.dist} -> ${cam2.dist}`);
  await assertDrawn(page, 'the sphere, y up');
  await page.screenshot({ path: join(SHOTS, 'layout-1400x900.png') });
  assertNoPageErrors();
  await page.close();
});

test('the gallery: a CAD part, a labelled image and a JavaScript function, one click each, under 10 s each, downloads in view at 1400x900', async () => {
  const page = await open();
  await page.setViewportSize({ width: 1400, height: 900 });
  const entries = await page.$$eval('[data-gallery]', (bs) => bs.map((b) => b.dataset.gallery));
  assert.deepEqual(entries, ['fandisk', 'liver', 'function']);
  for (const id of entries) {
    const t0 = Date.now();
    const runs = await page.evaluate(() => window.__delmeshDemo.runs);
    await page.click(`[data-gallery=${id}]`);
    await page.waitForFunction((n) => window.__delmeshDemo.runs > n, runs, { timeout: 30000 });
    assert.equal(await waitState(page, ['done', 'error']), 'done', `${id}: ${await errorText(page)}`);
    const ms = Date.now() - t0;
    const s = await stats(page);
    console.log(`# gallery ${id}: ${s.vertices} vertices, ${s.cells} tetrahedra, ${s.subdomains} subdomains, meshed and shown in ${ms} ms`);
    assert.ok(ms <= GALLERY_MS, `gallery ${id}: ${ms} ms from the click to the drawn result, more than ${GALLERY_MS}`);
    assert.ok(s.cells > 10000 && s.complete === true, `${id}: ${JSON.stringify(s)}`);
    await assertDownloadsVisible(page, `gallery ${id}`);
    if (id === 'liver') assert.ok(s.subdomains >= 2, `the liver image has several tissues: ${s.subdomains}`);
    if (id === 'fandisk') assert.match(await page.textContent('#file-name'), /fandisk\.off/);
    if (id === 'fandisk') assert.ok(s.corners > 0 && s.featureEdges > 0, `the CAD part keeps its corners and creases: ${JSON.stringify(s)}`);
    if (id === 'function') assert.equal(await page.inputValue('#domain-kind'), 'function');
    await assertDrawn(page, `gallery ${id}`);
    await page.screenshot({ path: join(SHOTS, `gallery-${id}.png`) });
    if (id === 'fandisk' && README_SHOT) copyFileSync(join(SHOTS, `gallery-${id}.png`), README_SHOT);
  }
  // Every frame of the three runs (snapshots included) drew the whole surface it had.
  assert.equal(await page.evaluate(() => window.__delmeshDemo.viewer.partialFrames), 0, 'frames that drew part of the surface');
  assertNoPageErrors();
  await page.close();
});

/** The page's result's feature arrays, counted: edges (pairs), corners (vertexDimensions 0). */
const resultFeatures = (page) =>
  page.evaluate(() => {
    const r = window.__delmeshDemo.result;
    return { edges: r.featureEdges.length / 2, labels: r.edgeLabels.length, corners: r.vertexDimensions.filter((d) => d === 0).length };
  });
const featureEdgesHook = (page) => page.evaluate(() => document.body.dataset.featureEdges);
/** Waits (up to 10 s) until the viewer reports `n` feature edges drawn. */
const waitFeatureEdges = (page, n) => page.waitForFunction((v) => document.body.dataset.featureEdges === v, n, { timeout: 10000 });

test('sharp features: the fandisk gallery entry keeps corners and creases, drawn over the surface and through the cut; the toggle is off for other domains', async () => {
  const page = await open();
  // The sphere is not a surface file: no features, and the toggle says why.
  assert.equal(await page.isDisabled('#features'), true);
  assert.equal(await page.isDisabled('#edgeSize'), true, 'the edge size goes with the features');
  assert.match(await page.getAttribute('#features-row', 'title'), /features are detected on surfaces/i);
  assert.match(await page.locator('#features').locator('xpath=..').innerText(), /Sharp features\s+features/);
  assert.match(await page.locator('#edgeSize').locator('xpath=..').innerText(), /edge size\s+edgeSize/i);
  assert.equal(await featureEdgesHook(page), '0');

  await page.click('[data-gallery=fandisk]');
  await page.waitForFunction(() => window.__delmeshDemo.runs > 0, null, { timeout: 30000 });
  assert.equal(await waitState(page, ['done', 'error']), 'done', await errorText(page));
  assert.equal(await page.isChecked('#features'), true, 'the gallery entry turns features on');
  assert.equal(await page.isEnabled('#features'), true);
  assert.equal(await page.inputValue('#featureAngle'), '60');
  assert.equal(await page.inputValue('#edgeSize'), '0.015');
  const s = await stats(page);
  console.log(`# fandisk with features: ${s.vertices} vertices, ${s.cells} tetrahedra, ${s.corners} corners, ${s.featureEdges} feature edges, ${s.polylines} polylines in ${s.totalS} s`);
  assert.ok(s.corners > 0 && s.featureEdges > 0 && s.polylines > 0, JSON.stringify(s));
  const f = await resultFeatures(page);
  assert.deepEqual(f, { edges: s.featureEdges, labels: s.featureEdges, corners: s.corners }, 'the statistics count the result arrays');
  // Drawn: every feature edge, in their colour.
  assert.equal(await featureEdgesHook(page), String(s.featureEdges));
  assert.equal(await page.evaluate(() => window.__delmeshDemo.viewer.info().drawnCorners), s.corners);
  const on = await assertDrawn(page, 'fandisk with feature edges');
  console.log(`# feature-edge pixels: ${on.featurePixels} of ${on.foreground} drawn`);
  assert.ok(on.featurePixels > 500, `the feature edges show: ${JSON.stringify(on)}`);
  assert.match(await page.textContent('#view-info'), new RegExp(`${s.featureEdges.toLocaleString('en-US')} feature edges`));
  await page.screenshot({ path: join(SHOTS, 'features.png') });
  // The viewer's checkbox hides them, and shows them again.
  await page.uncheck('#featureEdges');
  // The viewer redraws in its worker: wait for it to report the change (under heavy load the
  // hook was read before the redraw), then sample what it drew.
  await waitFeatureEdges(page, '0');
  const off = await sample(page);
  assert.equal(await featureEdgesHook(page), '0');
  assert.ok(off.featurePixels < on.featurePixels / 20, `hidden: ${off.featurePixels} pixels of their colour left (${on.featurePixels} shown)`);
  await page.check('#featureEdges');
  await waitFeatureEdges(page, String(s.featureEdges));
  assert.ok((await sample(page)).featurePixels > 500);
  assert.equal(await featureEdgesHook(page), String(s.featureEdges));
  // Through the cut: still drawn, the part cut away as faded lines.
  await page.check('#clip');
  await page.selectOption('#clipAxis', '0');
  await page.fill('#clipPos', '500');
  await page.dispatchEvent('#clipPos', 'input');
  const cut = await assertDrawn(page, 'fandisk cut, with feature edges');
  assert.ok(cut.featurePixels > 200, `the feature edges show with the cut: ${JSON.stringify(cut)}`);
  assert.equal(await featureEdgesHook(page), String(s.featureEdges));
  await page.screenshot({ path: join(SHOTS, 'features-cut.png') });
  await page.uncheck('#clip');
  // The link holds them: `features` bare (the default angle) and the edge size.
  const search = await page.evaluate(() => location.search);
  assert.match(search, /(\?|&)features(&|$)/);
  assert.match(search, /(\?|&)edgeSize=0\.015(&|$)/);
  // Without features the statistics have no feature rows and nothing is drawn.
  await page.uncheck('#features');
  assert.equal(await page.isDisabled('#edgeSize'), true);
  assert.doesNotMatch(await page.evaluate(() => location.search), /features/);
  await page.click('[data-testid=start]');
  assert.equal(await waitState(page, ['done', 'error']), 'done', await errorText(page));
  const plain = await stats(page);
  assert.equal(plain.corners, undefined, `no feature rows: ${JSON.stringify(plain)}`);
  assert.deepEqual(await resultFeatures(page), { edges: 0, labels: 0, corners: 0 });
  assert.equal(await featureEdgesHook(page), '0');
  assertNoPageErrors();
  await page.close();
});

test('the URL holds sharp features and the edge size: features=45 and edgeSize round-trip, features bare is 60, bad values are named', async () => {
  // The settings module alone: every way of writing them reads back the same.
  for (const features of [null, 60, 45, 120.5]) {
    for (const edgeSize of [null, 0.004]) {
      const settings = S.defaultSettings();
      settings.features = features;
      settings.criteria.edgeSize = edgeSize;
      const q = S.toQuery(settings);
      const back = S.fromQuery(`?${q}`, ['sphere']);
      assert.deepEqual(back.problems, [], q);
      assert.deepEqual(back.settings, settings, q);
    }
  }
  // Features go to a surface file's run only, the edge size with them.
  const settings = { ...S.defaultSettings(), features: 45, domain: { kind: S.FILE } };
  settings.criteria.edgeSize = 0.004;
  const surface = { name: 'a.off', bytes: new Uint8Array(1), kind: 'surface', format: 'off' };
  const o = S.meshOptions(settings, surface);
  assert.deepEqual([o.features, o.criteria.edgeSize], [{ angle: 45 }, 0.004]);
  assert.equal(S.meshOptions({ ...settings, features: 60 }, surface).features, true);
  const image = S.meshOptions(settings, { ...surface, kind: 'image', format: 'inr' });
  assert.deepEqual([image.features, image.criteria.edgeSize], [undefined, undefined]);
  const sphere = S.meshOptions({ ...settings, domain: { kind: 'implicit', name: 'sphere' } }, null);
  assert.deepEqual([sphere.features, sphere.criteria.edgeSize], [undefined, undefined]);

  // In the page: from the link into the form, and back into the link.
  const page = await open('?implicit=sphere&features=45&edgeSize=0.004');
  assert.equal(await page.isChecked('#features'), true);
  assert.equal(await page.inputValue('#featureAngle'), '45');
  assert.equal(await page.inputValue('#edgeSize'), '0.004');
  let search = await page.evaluate(() => location.search);
  assert.match(search, /(\?|&)features=45(&|$)/);
  assert.match(search, /(\?|&)edgeSize=0\.004(&|$)/);
  assert.match(await page.getAttribute('#share', 'href'), /features=45.*&run$/);
  // Kept while the sphere cannot use them; a surface file can.
  assert.equal(await page.isDisabled('#features'), true);
  await page.selectOption('#domain-kind', 'file');
  assert.equal(await page.isEnabled('#features'), true, 'a file not chosen yet may be a surface');
  assert.equal(await page.isEnabled('#featureAngle'), true);
  assert.equal(await page.isEnabled('#edgeSize'), true);
  await page.fill('#featureAngle', '50');
  search = await page.evaluate(() => location.search);
  assert.match(search, /(\?|&)features=50(&|$)/);
  // The sample meshes with features at that angle (a file gets the defaults: edge size empty,
  // which is the facet size).
  await page.click('[data-sample="fandisk.off"]');
  await page.waitForFunction(() => document.getElementById('file-name').textContent.startsWith('fandisk.off'));
  assert.equal(await waitState(page, ['done', 'error']), 'done', await errorText(page));
  assert.equal(await page.inputValue('#edgeSize'), '');
  const s = await stats(page);
  assert.ok(s.corners > 0 && s.featureEdges > 0, JSON.stringify(s));
  assert.match(await page.evaluate(() => location.search), /(\?|&)features=50(&|$)/);
  await page.close();

  // `features` bare: the default angle, written back bare.
  const p2 = await open('?implicit=torus&features&edgeSize=');
  assert.equal(await p2.isChecked('#features'), true);
  assert.equal(await p2.inputValue('#featureAngle'), '60');
  assert.equal(await p2.inputValue('#edgeSize'), '');
  search = await p2.evaluate(() => location.search);
  assert.match(search, /(\?|&)features(&|$)/);
  // The edge size's default (the facet size) is not written: no empty `edgeSize=`.
  assert.doesNotMatch(search, /edgeSize/);
  assertNoEmptyParameters(search);
  await p2.close();
  // Off, and a bad angle: named in a warning, not used.
  const p3 = await open('?features=false');
  assert.equal(await p3.isChecked('#features'), false);
  assert.doesNotMatch(await p3.evaluate(() => location.search), /features/);
  await p3.close();
  const p4 = await open('?features=500&edgeSize=-1');
  assert.equal(await p4.isChecked('#features'), false);
  const warnings = await p4.textContent('#warnings');
  assert.match(warnings, /features=500 is not true, false or an angle in \(0, 180\) degrees/);
  assert.match(warnings, /edgeSize=-1 is not a positive number/);
  await p4.close();
  assertNoPageErrors();
});

test('second order and patch names: order=2 from the URL meshes with order: 2, draws 4 triangles per 6-node triangle, downloads tetra10; an OBJ\'s groups are named in the statistics', async () => {
  const page = await open('?implicit=sphere&facetSize=0.3&cellSize=0.3&order=2&run', ['done', 'error']);
  assert.equal(await state(page), 'done', await errorText(page));
  assert.equal(await page.isChecked('#order2'), true, 'the toggle follows the URL');
  const s = await stats(page);
  assert.equal(s.order, 2, JSON.stringify(s));
  assert.ok(s.edgeNodes > 0 && s.straightEdges >= 0, JSON.stringify(s));
  const view = await page.evaluate(() => {
    const d = window.__delmeshDemo;
    return { counts: d.viewer.counts, nv: d.result.positions.length / 3, ne: d.result.edgeNodes.length / 3, nt: d.result.triangles.length / 3 };
  });
  assert.equal(view.counts.triangles, 4 * view.nt, 'each 6-node triangle drawn as 4');
  assert.equal(view.counts.vertices, view.nv + view.ne, 'the edge nodes are drawn');
  assert.equal(view.nt, s.boundaryFacets);
  await assertDrawn(page, 'the second-order sphere');
  await page.screenshot({ path: join(SHOTS, 'sphere-order2.png') });
  const [dl] = await Promise.all([page.waitForEvent('download'), page.click('[data-download=msh]')]);
  const py = 'import sys, json, meshio\nm = meshio.read(sys.argv[1], file_format="gmsh")\n' +
    'print(json.dumps({c.type: len(c.data) for c in m.cells}))';
  const r = spawnSync('python3', ['-c', py, await dl.path()], { encoding: 'utf8' });
  assert.equal(r.status, 0, r.stderr);
  const cells = JSON.parse(r.stdout);
  assert.equal(cells.tetra10, s.cells, `the .msh has 10-node tetrahedra: ${r.stdout}`);
  assert.equal(cells.triangle6, s.boundaryFacets, r.stdout);
  // Off again: the URL loses order, the next run is first order.
  await page.uncheck('#order2');
  assert.doesNotMatch(await page.evaluate(() => location.search), /order=/);
  await page.click('[data-testid=start]');
  assert.equal(await waitState(page, ['done', 'error']), 'done', await errorText(page));
  assert.equal((await stats(page)).order, undefined, 'no order row at order 1');

  // A cube whose faces are OBJ groups: the names are in the statistics.
  const v = [];
  for (const z of [0, 1]) for (const y of [0, 1]) for (const x of [0, 1]) v.push(`v ${x} ${y} ${z}`);
  const quads = { bottom: [[1, 3, 4, 2]], top: [[5, 6, 8, 7]], walls: [[1, 2, 6, 5], [2, 4, 8, 6], [4, 3, 7, 8], [3, 1, 5, 7]] };
  const lines = [...v];
  for (const [name, qs] of Object.entries(quads)) {
    lines.push(`g ${name}`);
    for (const [a, b, c, d] of qs) lines.push(`f ${a} ${b} ${c}`, `f ${a} ${c} ${d}`);
  }
  await page.selectOption('#domain-kind', 'file');
  await page.setInputFiles('#file', { name: 'cube.obj', mimeType: 'text/plain', buffer: Buffer.from(lines.join('\n') + '\n') });
  // The file starts a run of its own while the state still says 'done' from the last one:
  // wait for that run's patch names (the sphere before has none), then for its end.
  await page.waitForSelector('[data-stat=patches][data-names]', { timeout: RUN_MS }).catch(() => {});
  assert.equal(await waitState(page, ['done', 'error']), 'done', await errorText(page));
  const names = JSON.parse(await page.getAttribute('[data-stat=patches]', 'data-names'));
  assert.deepEqual(names, ['bottom', 'top', 'walls']);
  assert.match(await page.textContent('[data-stat=patches]'), /bottom \(1\): \d+.*top \(2\): \d+.*walls \(3\): \d+/);
  assertNoPageErrors();
  await page.close();
});
