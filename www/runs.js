// The demo page's runs: starting one with the form's settings, progress (the package's
// `fraction`) and snapshots of the growing mesh, the result or a cancel (during optimization
// the mesh is kept, with its statistics and downloads), the statistics, the histogram and the
// downloads.

import { BudgetExceededError } from 'delmesh';
import * as S from './settings.js';
import { histogramSvg } from './histogram.js';
import { secondOrderView } from './order2.js';
import { $, addWarning, clearError, clearResult, clearWarnings, el, fail, fmt, messageOf, page, setState } from './state.js';
import { checkSourceNow, readFileOptions, readForm, updateStartButton, updateUrl } from './form.js';

/** Milliseconds between snapshots of the growing mesh (at least one a second). */
const SNAPSHOT_EVERY_MS = 500;
/** A snapshot is shown at most every this many times the last frame's cost (ms). */
const SNAPSHOT_FRAME_FACTOR = 8;

const PHASE = {
  init: 'initialising',
  surface: 'refining the surface',
  cellScan: 'scanning cells',
  volume: 'refining the volume',
  optimize: 'optimizing',
  done: 'done',
};

const percent = (f) => `${Math.floor(100 * f)}%`;

function onProgress(run, p) {
  run.last = p;
  const name = PHASE[p.phase] || p.phase;
  // The package's overall fraction (0 to 1, never decreasing).
  run.fraction = p.fraction;
  page.fractions.push(p.fraction);
  // The text at most ten times a second (progress comes about twenty times): less layout.
  const now = performance.now();
  if (now - run.shownProgress >= 100 || p.phase !== el.progress.dataset.phase) {
    run.shownProgress = now;
    el.progressBar.value = run.fraction;
    el.progressText.textContent =
      p.phase === 'optimize'
        ? `${name}: ${p.stage} (stage ${p.stageIndex + 1} of ${p.stages}) · ${fmt(p.vertices)} vertices · ${fmt(p.cells)} cells\n` +
          `${percent(p.fraction)} · ${p.elapsedS.toFixed(1)} s`
        : `${name} · ${fmt(p.vertices)} vertices · ${fmt(p.facets)} facets · ${fmt(p.cells)} cells\n` +
          `${percent(p.fraction)} · queues ${fmt(p.queueFacets)} facets, ${fmt(p.queueCells)} cells · ${p.elapsedS.toFixed(1)} s`;
  }
  el.progress.dataset.phase = p.phase;
  if (p.stage) el.progress.dataset.stage = p.stage;
  el.progress.dataset.vertices = String(p.vertices);
  el.progress.dataset.cells = String(p.cells);
  el.progress.dataset.fraction = String(p.fraction);
}

/**
 * A snapshot of the growing mesh: shown when the viewer is idle and the last frame's cost
 * allows (a frame that took 20 ms allows a snapshot every 500 ms, one that took 100 ms every
 * 800 ms); otherwise dropped, as the next one will be newer. `page.snapshots` records each
 * one received, with whether it was shown.
 */
function onSnapshot(run, s) {
  const now = performance.now();
  const entry = { t: now - run.t0, phase: s.phase, triangles: s.triangles.length / 3, tetrahedra: s.tetrahedra.length / 4, shown: false };
  page.snapshots.push(entry);
  if (s.triangles.length === 0 && s.tetrahedra.length === 0) return;
  if (!page.viewer) return;
  const gap = Math.max(SNAPSHOT_EVERY_MS * 0.9, SNAPSHOT_FRAME_FACTOR * page.viewer.frameCost);
  if (run.fitted && (!page.viewer.idle() || now - run.lastShown < gap)) return;
  run.lastShown = now;
  entry.shown = true;
  // The page keeps nothing of a snapshot: its buffers go to the render worker as they are.
  page.viewer.setMesh(s, { fit: !run.fitted, transfer: true });
  run.fitted = true;
  el.viewerMessage.textContent = '';
}

function setRunning(running) {
  updateStartButton();
  el.cancel.disabled = !running;
  for (const b of el.gallery.querySelectorAll('button')) b.disabled = running;
  el.progress.hidden = false;
  page.viewer?.setBusy(running);
}

function runName(settings) {
  const d = settings.domain;
  if (d.kind === 'implicit') return d.name;
  if (d.kind === S.FUNCTION) return 'function';
  return (page.file?.name || 'mesh').replace(/(\.gz)?$/i, '').replace(/\.[^.]*$/, '');
}

/** Starts a run with the form's settings. */
export async function startRun() {
  if (page.run !== null) return;
  clearError();
  clearWarnings();
  const { settings, problems } = readForm();
  if (settings.domain.kind === S.FUNCTION) {
    const problem = checkSourceNow();
    if (problem !== null) problems.unshift(`The function does not work: ${problem}`);
  }
  if (settings.domain.kind === S.FILE && page.file === null) {
    problems.push('Choose a surface or image file first (or drop one on the page).');
  }
  if (settings.domain.kind === S.FILE) readFileOptions(problems);
  if (problems.length > 0) {
    fail(problems.join('\n'));
    return;
  }
  updateUrl();
  let options;
  try {
    options = S.meshOptions(settings, page.file);
  } catch (e) {
    fail(messageOf(e));
    return;
  }
  const controller = new AbortController();
  const run = { controller, t0: performance.now(), fitted: false, lastShown: -Infinity, shownProgress: -Infinity, fraction: 0, surfaceOnly: settings.surfaceOnly, name: runName(settings), last: null };
  page.run = run;
  page.runs++;
  page.snapshots = [];
  page.fractions = [];
  el.intro.hidden = true;
  clearResult();
  el.progressBar.value = 0;
  el.progressText.textContent = 'starting…';
  delete el.progress.dataset.phase;
  delete el.progress.dataset.outcome;
  el.progress.dataset.cells = '0';
  el.progress.dataset.fraction = '0';
  setRunning(true);
  setState('running');
  let outcome;
  try {
    const r = await page.mesher.mesh(options, {
      onProgress: (p) => onProgress(run, p),
      onWarning: (m) => addWarning(m),
      onSnapshot: (s) => onSnapshot(run, s),
      snapshotEveryMs: SNAPSHOT_EVERY_MS,
      signal: controller.signal,
    });
    // The result is drawn whole: the viewer is no longer busy with a run.
    page.viewer?.setBusy(false);
    await showResult(r, run);
    outcome = 'done';
  } catch (e) {
    if (e && e.name === 'AbortError') {
      await showCancelled(e.result, run);
      outcome = 'cancelled';
    } else if (e instanceof BudgetExceededError || (e && e.name === 'BudgetExceededError' && e.result)) {
      addWarning(`Stopped early, this is a partial mesh: ${e.message}`);
      page.viewer?.setBusy(false);
      await showResult(e.result, run);
      outcome = 'done';
    } else {
      fail(messageOf(e));
      outcome = 'error';
    }
  } finally {
    page.run = null;
    setRunning(false);
  }
  setState(outcome);
}

/**
 * A cancelled run. Cancelled during optimization, the package hands back the mesh as it was
 * (complete and valid): it is drawn, with its statistics and downloads. Cancelled during
 * refinement there is no mesh to keep: the view keeps the last snapshot, and the progress
 * line gives that snapshot's counts (what one sees), not the mesher's last ones.
 */
async function showCancelled(result, run) {
  const after = `after ${((performance.now() - run.t0) / 1000).toFixed(1)} s`;
  el.progress.dataset.outcome = 'cancelled';
  if (result) {
    page.viewer?.setBusy(false);
    await showResult(result, run);
    const s = result.stats;
    const stage = run.last && run.last.stage ? ` (${run.last.stage})` : '';
    el.progressText.textContent =
      `cancelled during optimization${stage} ${after}: the mesh as it was then, complete and valid · ` +
      `${fmt(s.vertices)} vertices, ${fmt(s.cells)} tetrahedra (statistics and downloads below)`;
  } else {
    const c = page.viewer ? page.viewer.counts : { vertices: 0, triangles: 0, tetrahedra: 0 };
    const shown = c.vertices > 0 ? `the view shows the last snapshot: ${fmt(c.vertices)} vertices, ${fmt(c.triangles)} triangles, ${fmt(c.tetrahedra)} tetrahedra` : 'nothing was drawn yet';
    el.progressText.textContent = `cancelled during ${PHASE[run.last?.phase] || 'start-up'} ${after} · ${shown}; a refinement cut short leaves no mesh to download`;
    el.progress.dataset.vertices = String(c.vertices);
    el.progress.dataset.cells = String(c.tetrahedra);
  }
}

async function showResult(r, run) {
  page.result = r;
  page.resultName = run.name;
  el.progressBar.value = 1;
  const s = r.stats;
  el.progressText.textContent = `done · ${fmt(s.vertices)} vertices, ${fmt(s.cells)} tetrahedra in ${s.totalS.toFixed(2)} s`;
  el.progress.dataset.vertices = String(s.vertices);
  el.progress.dataset.cells = String(s.cells);
  if (page.viewer) {
    // Second order: the boundary triangles drawn through their edge nodes (www/order2.js).
    page.viewer.setMesh(secondOrderView(r), { fit: !run.fitted, quality: true });
    el.viewerMessage.textContent = r.triangles.length === 0 && r.tetrahedra.length === 0 ? 'The mesh is empty.' : '';
    await page.viewer.drawn();
  }
  showStats(s, r);
}

const deg = (v) => (v === null ? '—' : `${v.toFixed(2)}°`);
/** The statistics shown: key (the API's name, shown small), label, format, tooltip. */
const STAT_ROWS = [
  ['vertices', 'Vertices', fmt],
  ['boundaryFacets', 'Surface triangles', fmt, 'boundary and interface triangles'],
  ['cells', 'Tetrahedra', fmt],
  ['subdomains', 'Subdomains', fmt],
  // Sharp features: shown when the mesh has any (FEATURE_STATS).
  ['corners', 'Corners', fmt, 'vertices at the corners of the sharp features (vertexDimensions 0)'],
  ['featureEdges', 'Feature edges', fmt, 'mesh edges along the sharp features (featureEdges)'],
  ['polylines', 'Feature curves', fmt, 'the curves of the sharp features: between corners, or closed loops'],
  ['minFacetAngleDeg', 'Smallest triangle angle', deg, 'the smallest angle of the surface triangles'],
  ['minDihedralDeg', 'Smallest dihedral angle', deg, 'over the 6 dihedral angles of every tetrahedron'],
  ['maxDihedralDeg', 'Largest dihedral angle', deg, 'over the 6 dihedral angles of every tetrahedron'],
  ['dihedralLt5', 'Dihedral angles < 5°', fmt, 'counts angles, 6 per tetrahedron (a sliver has several): compare with the histogram, not with the tetrahedra highlighted in the view'],
  ['dihedralLt10', 'Dihedral angles < 10°', fmt, 'counts angles, 6 per tetrahedron (a sliver has several): compare with the histogram, not with the tetrahedra highlighted in the view'],
  ['refineS', 'Meshing time', (v) => `${v.toFixed(3)} s`, 'refinement, all phases'],
  ['optimizeS', 'Optimization time', (v) => `${v.toFixed(3)} s`, 'every optimization stage'],
  ['totalS', 'Total time', (v) => `${v.toFixed(3)} s`, 'reading the domain, refinement and optimization'],
  ['verticesPerS', 'Vertices per second', (v) => fmt(Math.round(v))],
  ['wasmMemoryMb', 'WebAssembly memory', (v) => `${v.toFixed(1)} MiB`],
  ['order', 'Element order', (v) => (v === 2 ? '2 (10-node tetrahedra, 6-node triangles)' : '1'), 'order: 2 adds a node on every edge, on the surface for boundary edges'],
  ['edgeNodes', 'Edge nodes', fmt, 'order 2: the nodes added on the edges (edgeNodes)'],
  ['straightEdges', 'Straight boundary edges', fmt, 'order 2: boundary and feature edges left straight (curved, they would invert an element)'],
  ['complete', 'Complete', (v) => (v ? 'yes' : 'no (partial mesh)'), 'false when a budget stopped the run'],
];

/** A statistics label: readable text, the key under it, and a tooltip. */
function statLabel(label, key, tip) {
  const dt = document.createElement('dt');
  dt.textContent = label;
  const code = document.createElement('code');
  code.textContent = key;
  dt.append(code);
  if (tip) dt.title = tip;
  return dt;
}

const FEATURE_STATS = ['corners', 'featureEdges', 'polylines'];

function showStats(s, r) {
  const rows = [];
  const features = FEATURE_STATS.some((k) => s[k] > 0);
  for (const [key, label, show, tip] of STAT_ROWS) {
    if (!(key in s) || (!features && FEATURE_STATS.includes(key)) || (key === 'order' && s.order !== 2)) continue;
    const dd = document.createElement('dd');
    dd.dataset.stat = key;
    dd.dataset.value = String(s[key]);
    dd.textContent = show(s[key]);
    if (tip) dd.title = tip;
    rows.push(statLabel(label, key, tip), dd);
  }
  // The input's face names (surface.patchNames, OBJ groups, STL solids): per patch id.
  const names = r && r.patchNames ? r.patchNames : {};
  if (Object.keys(names).length > 0 && Array.isArray(s.patches)) {
    const dd = document.createElement('dd');
    dd.dataset.stat = 'patches';
    dd.dataset.value = String(s.patches.length);
    dd.dataset.names = JSON.stringify(s.patches.map((p) => p.name));
    dd.textContent = s.patches.map((p) => `${p.name ?? `patch ${p.id}`} (${p.id}): ${fmt(p.triangles)}`).join(', ');
    rows.push(statLabel('Patches', 'patchNames', 'the named faces of the input and their triangles in the mesh (patch id in brackets)'), dd);
  }
  if (s.timeS) {
    const dd = document.createElement('dd');
    dd.textContent = Object.entries(s.timeS)
      .map(([k, v]) => `${k} ${v.toFixed(2)}`)
      .join(', ');
    dd.title = 'seconds per phase';
    rows.push(statLabel('Time per phase, s', 'timeS', 'seconds per phase'), dd);
  }
  if (Array.isArray(s.stages) && s.stages.length > 0) {
    const dd = document.createElement('dd');
    dd.dataset.stat = 'stages';
    dd.textContent = s.stages
      .map((x) => `${x.stage} ${deg(x.minDihedralBefore)} → ${deg(x.minDihedralAfter)} (${fmt(x.verticesMoved)} vertices moved)`)
      .join(', ');
    rows.push(statLabel('Optimization stages', 'stages', 'smallest dihedral angle before and after each stage'), dd);
  }
  el.statsList.replaceChildren(...rows);
  drawHistogram();
  el.stats.hidden = false;
}

export function drawHistogram() {
  const s = page.result?.stats;
  if (!s) return;
  const h = s.dihedralHistogram;
  if (!Array.isArray(h) || s.cells === 0) {
    el.histogram.textContent = s.cells === 0 ? 'No tetrahedra (surface only).' : 'No histogram in these statistics.';
    return;
  }
  const before = Array.isArray(s.dihedralHistogramBefore) ? s.dihedralHistogramBefore : undefined;
  el.histogram.replaceChildren(histogramSvg(h, Number($('sliverAngle').value) || 0, before));
}

export function download(kind) {
  const r = page.result;
  if (!r) return;
  const write = { mesh: () => r.toMedit(), vtu: () => r.toVtu(), msh: () => r.toMsh(), off: () => r.toOff(), stl: () => r.toStl() }[kind];
  const type = kind === 'stl' ? 'model/stl' : kind === 'vtu' ? 'application/xml' : 'text/plain';
  const url = URL.createObjectURL(new Blob([write()], { type }));
  const a = document.createElement('a');
  a.href = url;
  a.download = `${page.resultName}.${kind}`;
  document.body.append(a);
  a.click();
  a.remove();
  setTimeout(() => URL.revokeObjectURL(url), 10000);
}
