// The demo page: settings form (kept in the URL), a gallery, runs in the package's module
// worker with live progress and snapshots of the growing mesh, statistics, histogram,
// downloads, file upload and drag & drop, sharp features of surfaces (drawn as lines).
// `document.body.dataset.state` is `loading`, then `ready`, and `running`, `done`, `error` or
// `cancelled` (tests and embedding pages wait for it); `document.body.dataset.featureEdges`
// the number of feature edges the viewer draws (0 when hidden or none).
//
// Responsiveness while meshing: the viewer keeps each frame within a budget (js: viewer.js,
// `setBusy`), and a snapshot is only shown when the viewer is idle and the last frame's cost
// allows (SNAPSHOT_FRAME_FACTOR), so that neither uploads nor frames pile up on the main
// thread; Cancel settles the run at once (the package rejects on abort).

import { BudgetExceededError, createMesher, implicitShapes, version } from 'delmesh';
import { Viewer } from './viewer.js';
import { histogramSvg } from './histogram.js';
import * as S from './settings.js';

/** Milliseconds between snapshots of the growing mesh (at least one a second). */
const SNAPSHOT_EVERY_MS = 500;
/** A snapshot is shown at most every this many times the last frame's cost (ms). */
const SNAPSHOT_FRAME_FACTOR = 8;

const $ = (id) => document.getElementById(id);
const el = {
  form: $('settings'),
  kind: $('domain-kind'),
  preset: $('preset'),
  sourceBox: $('source-box'),
  source: $('source'),
  sourceError: $('source-error'),
  boundingRadius: $('boundingRadius'),
  fileBox: $('file-box'),
  file: $('file'),
  fileName: $('file-name'),
  features: $('features'),
  featureAngle: $('featureAngle'),
  featuresRow: $('features-row'),
  surfaceOnly: $('surfaceOnly'),
  /** The optimization stages' checkboxes, by stage. */
  stages: Object.fromEntries(S.STAGES.map(([stage]) => [stage, $(`opt-${stage}`)])),
  seed: $('seed'),
  maxVertices: $('maxVertices'),
  timeLimit: $('timeLimit'),
  optimizeTimeLimit: $('optimizeTimeLimit'),
  intro: $('results-intro'),
  start: $('start'),
  cancel: $('cancel'),
  share: $('share'),
  progress: $('progress'),
  progressBar: $('progress-bar'),
  progressText: $('progress-text'),
  error: $('error'),
  warnings: $('warnings'),
  stats: $('stats'),
  statsList: $('stats-list'),
  histogram: $('histogram'),
  canvas: $('viewer'),
  viewerMessage: $('viewer-message'),
  legend: $('legend'),
  sliverCount: $('sliver-count'),
  viewInfo: $('view-info'),
  drop: $('drop'),
  version: $('version'),
  gallery: $('gallery-items'),
};
const criteriaInput = Object.fromEntries(S.CRITERIA.map((k) => [k, $(k)]));

/** The page's state, also reachable as `window.__delmeshDemo` (tests, the console). */
const page = {
  shapes: Object.keys(S.SHAPE_RADIUS),
  mesher: null,
  viewer: null,
  run: null,
  result: null,
  resultName: 'mesh',
  file: null,
  criteriaEdited: false,
  /** One entry per snapshot received: `{ t, phase, triangles, tetrahedra, shown }` (ms since the run started). */
  snapshots: [],
  /** Runs started so far. */
  runs: 0,
  /** The progress events' `fraction`s of the last run, in order. */
  fractions: [],
  /** Frames that drew fewer surface triangles than the mesh shown has (none expected). */
  partialFrames: 0,
};
window.__delmeshDemo = page;

const setState = (s) => {
  document.body.dataset.state = s;
};
const messageOf = (e) => (e instanceof Error ? e.message : String(e));
// One formatter, made at load: the first toLocaleString call of a page sets up ICU (tens of
// milliseconds), which must not happen in the first progress message of a run.
const NUMBER_FORMAT = new Intl.NumberFormat('en-US');
NUMBER_FORMAT.format(1234.5);
const fmt = (n) => (typeof n === 'number' ? NUMBER_FORMAT.format(n) : '—');

// ---- messages ------------------------------------------------------------------------------

function showError(message) {
  el.error.textContent = message;
  el.error.hidden = false;
}

function clearError() {
  el.error.textContent = '';
  el.error.hidden = true;
}

/** Forgets the last result: statistics, histogram, downloads, the "done" line and the view. */
function clearResult() {
  page.result = null;
  el.stats.hidden = true;
  el.statsList.replaceChildren();
  el.histogram.replaceChildren();
  page.viewer?.clear();
  el.viewerMessage.textContent = '';
}

/** An error before or during a run: shown, and nothing of an earlier run stays on screen. */
function fail(message) {
  showError(message);
  clearResult();
  el.progress.dataset.outcome = 'error';
  el.progressText.textContent = 'failed';
  setState('error');
}

function addWarning(message) {
  const li = document.createElement('li');
  li.textContent = message;
  el.warnings.append(li);
  el.warnings.hidden = false;
}

function clearWarnings() {
  el.warnings.replaceChildren();
  el.warnings.hidden = true;
}

// ---- the form ------------------------------------------------------------------------------

function fillDomainSelect() {
  const group = document.createElement('optgroup');
  group.label = 'Built-in shapes';
  for (const name of page.shapes) group.append(new Option(name.replace(/_/g, ' '), name));
  const other = document.createElement('optgroup');
  other.label = 'Your own';
  other.append(new Option('JavaScript function…', S.FUNCTION), new Option('Surface or image file…', S.FILE));
  el.kind.replaceChildren(group, other);
  el.preset.replaceChildren(new Option('— pick one —', ''), ...S.PRESETS.map((p, i) => new Option(p.name, String(i))));
}

function readNumber(input, problems) {
  const v = input.value.trim();
  if (input.validity.badInput) {
    problems.push(`${input.name} is not a number`);
    return null;
  }
  if (v === '') return null;
  const x = Number(v);
  if (!Number.isFinite(x) || x < 0) problems.push(`${input.name} must be a non-negative number, got ${v}`);
  return x;
}

/** The settings in the form, and what is wrong with them. */
function readForm() {
  const problems = [];
  const kind = el.kind.value;
  let domain;
  if (kind === S.FUNCTION) {
    const br = readNumber(el.boundingRadius, problems);
    if (!(br > 0)) problems.push('boundingRadius must be a positive number: the radius of a ball around the origin that contains the object');
    domain = { kind: S.FUNCTION, source: el.source.value, boundingRadius: br };
  } else if (kind === S.FILE) {
    domain = { kind: S.FILE };
  } else {
    domain = { kind: 'implicit', name: kind };
  }
  const criteria = {};
  for (const k of S.CRITERIA) criteria[k] = readNumber(criteriaInput[k], problems);
  // The toggle's angle, when checked; checked where features do not apply, it is kept in
  // the URL but not used (meshOptions).
  let features = null;
  if (el.features.checked) {
    const raw = el.featureAngle.value.trim();
    const a = raw === '' ? NaN : Number(raw);
    if (S.validFeatureAngle(a)) features = a;
    else if (S.featuresApply(domain, page.file)) problems.push(`the sharp features' angle must be in (0, 180) degrees, got ${raw || 'nothing'}`);
  }
  const seed = readNumber(el.seed, problems);
  if (seed !== null && !Number.isInteger(seed)) problems.push('seed must be a non-negative integer');
  const maxVertices = readNumber(el.maxVertices, problems);
  if (maxVertices !== null && !(Number.isInteger(maxVertices) && maxVertices > 0)) problems.push('maxVertices must be a positive integer');
  const timeLimit = readNumber(el.timeLimit, problems);
  if (timeLimit !== null && !(timeLimit > 0)) problems.push('timeLimit must be a positive number of seconds');
  const optimize = Object.fromEntries(S.STAGES.map(([stage]) => [stage, el.stages[stage].checked]));
  const optimizeTimeLimit = readNumber(el.optimizeTimeLimit, problems);
  if (optimizeTimeLimit !== null && !(optimizeTimeLimit > 0)) problems.push('the time per optimization stage must be a positive number of seconds');
  const settings = { domain, criteria, features, surfaceOnly: el.surfaceOnly.checked, seed: seed || 0, maxVertices, timeLimit, optimize, optimizeTimeLimit };
  return { settings, problems };
}

function writeCriteria(criteria) {
  for (const k of S.CRITERIA) criteriaInput[k].value = criteria[k] === null || criteria[k] === undefined ? '' : String(criteria[k]);
}

function writeForm(settings) {
  const d = settings.domain;
  el.kind.value = d.kind === 'implicit' ? d.name : d.kind;
  if (d.kind === S.FUNCTION) {
    el.source.value = d.source;
    el.boundingRadius.value = String(d.boundingRadius);
  }
  writeCriteria(settings.criteria);
  setFeatures(settings.features);
  el.surfaceOnly.checked = settings.surfaceOnly;
  for (const [stage, on] of S.STAGES) el.stages[stage].checked = settings.optimize ? settings.optimize[stage] : on;
  el.seed.value = String(settings.seed || 0);
  el.maxVertices.value = settings.maxVertices ? String(settings.maxVertices) : '';
  el.timeLimit.value = settings.timeLimit ? String(settings.timeLimit) : '';
  el.optimizeTimeLimit.value = settings.optimizeTimeLimit ? String(settings.optimizeTimeLimit) : '';
  showDomainBox();
  checkSourceNow();
}

function showDomainBox() {
  el.sourceBox.hidden = el.kind.value !== S.FUNCTION;
  el.fileBox.hidden = el.kind.value !== S.FILE;
  updateFeaturesUi();
}

/** The sharp-features toggle: checked with this angle, or unchecked (null). */
function setFeatures(angle) {
  el.features.checked = typeof angle === 'number';
  if (typeof angle === 'number') el.featureAngle.value = String(angle);
  updateFeaturesUi();
}

/**
 * The sharp-features toggle is enabled for surface files (and a file not chosen yet), and
 * disabled elsewhere with a tooltip saying why; the edge size only with features on.
 */
function updateFeaturesUi() {
  const kind = el.kind.value;
  const applies = S.featuresApply({ kind }, page.file);
  el.features.disabled = !applies;
  el.featureAngle.disabled = !applies || !el.features.checked;
  criteriaInput.edgeSize.disabled = !applies || !el.features.checked;
  el.featuresRow.classList.toggle('disabled', !applies);
  const tip = applies
    ? null
    : kind === S.FILE
      ? 'Sharp features are detected on surfaces (OFF, STL, OBJ, PLY), not on images'
      : 'Sharp features are detected on surfaces: choose “Surface or image file…” and an OFF, STL, OBJ or PLY file';
  el.featuresRow.title = tip ?? '';
  for (const label of el.featuresRow.querySelectorAll('label')) {
    if (label.dataset.tip === undefined) label.dataset.tip = label.title;
    label.title = tip ?? label.dataset.tip;
  }
}

/** Criteria scaled to the domain in the form. */
function applyDefaults() {
  const { settings } = readForm();
  writeCriteria(S.defaultCriteria(S.domainRadius(settings.domain)));
  page.criteriaEdited = false;
  updateUrl();
}

/** The page URL (and the share link) follow the form. */
function updateUrl() {
  const { settings } = readForm();
  const q = S.toQuery(settings);
  history.replaceState(null, '', q ? `?${q}` : location.pathname);
  el.share.href = `?${S.toQuery(settings, { run: true })}`;
}

let sourceTimer = 0;
/** Shows what is wrong with the function, inline; returns the message or null. */
function checkSourceNow() {
  clearTimeout(sourceTimer);
  const problem = el.kind.value === S.FUNCTION ? S.checkSource(el.source.value) : null;
  el.sourceError.textContent = problem || '';
  el.sourceError.hidden = problem === null;
  el.source.classList.toggle('invalid', problem !== null);
  page.sourceProblem = problem;
  updateStartButton();
  return problem;
}

/** "Mesh it" is enabled unless a run is going on or the function does not compile or run. */
function updateStartButton() {
  el.start.disabled = page.run !== null || Boolean(page.sourceProblem);
  el.start.title = page.sourceProblem ? `Fix the function first: ${page.sourceProblem}` : '';
}

// ---- files ---------------------------------------------------------------------------------

/** The options of the loaded file's kind: acceptDefects for surfaces, iso and inside for images. */
function showFileOptions() {
  $('surface-options').hidden = page.file?.kind !== 'surface';
  $('image-options').hidden = page.file?.kind !== 'image';
  updateFeaturesUi();
}

function readFileOptions(problems) {
  const f = page.file;
  if (!f) return;
  f.acceptDefects = $('acceptDefects').checked;
  const iso = $('iso').value.trim();
  f.iso = iso === '' ? null : Number(iso);
  if (f.kind === 'image' && iso !== '' && !Number.isFinite(f.iso)) problems.push(`iso must be a number, got ${iso}`);
  f.inside = $('inside').value;
}

function describeBytes(n) {
  return n < 1024 ? `${n} bytes` : n < 1 << 20 ? `${(n / 1024).toFixed(1)} KiB` : `${(n / (1 << 20)).toFixed(1)} MiB`;
}

/**
 * Loads a File (input, drop, sample) as the domain, and meshes it unless a run is going on.
 * `preset`: a gallery entry's criteria and domain options, instead of the defaults.
 */
async function loadFile(file, preset = null) {
  el.kind.value = S.FILE;
  showDomainBox();
  clearError();
  page.file = null;
  showFileOptions();
  const kind = S.fileKind(file.name);
  if (kind === null) {
    el.fileName.textContent = `${file.name}: not loaded`;
    fail(
      `${file.name}: the page cannot tell from its name what this file is. Surfaces: .off, .stl, .obj, .ply; ` +
        'images: .inr, .nrrd (optionally .gz).',
    );
    return;
  }
  let bytes;
  try {
    bytes = new Uint8Array(await file.arrayBuffer());
  } catch (e) {
    el.fileName.textContent = `${file.name}: not loaded`;
    fail(`${file.name} could not be read: ${messageOf(e)}`);
    return;
  }
  page.file = { name: file.name, bytes, ...kind, domainOptions: preset?.domainOptions };
  showFileOptions();
  el.fileName.textContent = `${file.name} (${kind.kind}, ${kind.format.toUpperCase()}, ${describeBytes(bytes.length)})`;
  if (preset) {
    setFeatures(preset.features ?? null);
    writeCriteria({ ...S.defaultCriteria(null), ...preset.criteria });
    setGalleryOptimize(preset);
    page.criteriaEdited = true;
    updateUrl();
  } else {
    applyDefaults();
  }
  if (page.run === null) startRun();
}

async function loadSample(name, preset = null) {
  let blob;
  try {
    const r = await fetch(`./data/${name}`);
    if (!r.ok) throw new Error(`HTTP ${r.status}`);
    blob = await r.blob();
  } catch (e) {
    fail(`The sample ${name} could not be fetched (${messageOf(e)}); the page's server (scripts/serve.mjs --demo) serves tests/data/ at ./data/.`);
    return;
  }
  await loadFile(new File([blob], name), preset);
}

// ---- the gallery ---------------------------------------------------------------------------

function fillGallery() {
  el.gallery.replaceChildren(
    ...S.GALLERY.map((g) => {
      const b = document.createElement('button');
      b.type = 'button';
      b.dataset.gallery = g.id;
      b.title = `Mesh ${g.subtitle} with the criteria shown below`;
      const t = document.createElement('strong');
      t.textContent = g.title;
      const sub = document.createElement('span');
      sub.textContent = g.subtitle;
      b.append(t, sub);
      b.addEventListener('click', () => runGallery(g));
      return b;
    }),
  );
}

/** One click: the entry's domain and criteria in the form, then a run. */
function runGallery(g) {
  if (page.run !== null) return;
  if (g.sample) {
    loadSample(g.sample, g);
    return;
  }
  el.kind.value = S.FUNCTION;
  el.source.value = g.source;
  el.boundingRadius.value = String(g.boundingRadius);
  showDomainBox();
  checkSourceNow();
  writeCriteria({ ...S.defaultCriteria(null), ...g.criteria });
  setGalleryOptimize(g);
  page.criteriaEdited = true;
  updateUrl();
  startRun();
}

/** A gallery entry's optimization: the default stages, with its time per stage. */
function setGalleryOptimize(g) {
  for (const [stage, on] of S.STAGES) el.stages[stage].checked = on;
  el.optimizeTimeLimit.value = g.optimizeTimeLimit ? String(g.optimizeTimeLimit) : '';
}

// ---- runs ----------------------------------------------------------------------------------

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
        ? `${percent(p.fraction)} · ${name}: ${p.stage} (stage ${p.stageIndex + 1} of ${p.stages}) · ${fmt(p.vertices)} vertices · ${fmt(p.cells)} cells\n` +
          `${p.elapsedS.toFixed(1)} s`
        : `${percent(p.fraction)} · ${name} · ${fmt(p.vertices)} vertices · ${fmt(p.facets)} facets · ${fmt(p.cells)} cells\n` +
          `queues ${fmt(p.queueFacets)} facets, ${fmt(p.queueCells)} cells · ${p.elapsedS.toFixed(1)} s`;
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
async function startRun() {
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
    page.viewer.setMesh(r, { fit: !run.fitted, quality: true });
    el.viewerMessage.textContent = r.triangles.length === 0 && r.tetrahedra.length === 0 ? 'The mesh is empty.' : '';
    await page.viewer.drawn();
  }
  showStats(s);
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

function showStats(s) {
  const rows = [];
  const features = FEATURE_STATS.some((k) => s[k] > 0);
  for (const [key, label, show, tip] of STAT_ROWS) {
    if (!(key in s) || (!features && FEATURE_STATS.includes(key))) continue;
    const dd = document.createElement('dd');
    dd.dataset.stat = key;
    dd.dataset.value = String(s[key]);
    dd.textContent = show(s[key]);
    if (tip) dd.title = tip;
    rows.push(statLabel(label, key, tip), dd);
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

function drawHistogram() {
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

function download(kind) {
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

// ---- the viewer's toolbar ------------------------------------------------------------------

function viewOptions() {
  return {
    colorBy: $('colorBy').value,
    edges: $('edges').checked,
    featureEdges: $('featureEdges').checked,
    clip: $('clip').checked,
    clipAxis: Number($('clipAxis').value),
    clipPos: Number($('clipPos').value) / 1000,
    clipFlip: $('clipFlip').checked,
    clipMode: $('clipMode').value,
    slivers: $('slivers').checked,
    sliverDeg: Math.max(0, Number($('sliverAngle').value) || 0),
    up: $('up').value,
  };
}

function onViewChange(info) {
  const o = page.viewer.options;
  el.viewInfo.textContent =
    info.vertices === 0 && info.triangles === 0
      ? ''
      : `${fmt(info.vertices)} vertices · ${fmt(info.triangles)} triangles · ${fmt(info.tetrahedra)} tetrahedra` +
        (info.software ? ' · software rendering' : '');
  if (info.featureEdges > 0) el.viewInfo.textContent += ` · ${fmt(info.featureEdges)} feature edges`;
  // While meshing, a large surface may be previewed with a subset of its triangles.
  // Every frame draws the whole surface (www/render.js); counted, for the tests.
  if (info.drawnTriangles > 0 && info.drawnTriangles < info.triangles) page.partialFrames++;
  // The test hook: the feature edges drawn at the last frame.
  const fe = String(info.drawnFeatureEdges);
  if (document.body.dataset.featureEdges !== fe) document.body.dataset.featureEdges = fe;
  el.legend.hidden = !(o.colorBy === 'quality' || o.slivers);
  el.sliverCount.textContent =
    info.tetrahedra === 0
      ? 'no tetrahedra'
      : info.slivers === null
        ? 'computing the angles…'
        : `${fmt(info.slivers)} of ${fmt(info.tetrahedra)} tetrahedra have a dihedral angle below ${o.sliverDeg}°` + (o.slivers ? ' (magenta)' : '') +
          ' (counted per tetrahedron: its smallest angle)';
}

function installToolbar() {
  for (const id of ['colorBy', 'edges', 'featureEdges', 'clip', 'clipAxis', 'clipPos', 'clipFlip', 'clipMode', 'slivers', 'sliverAngle', 'up']) {
    $(id).addEventListener('input', () => {
      page.viewer?.set(viewOptions());
      if (id === 'sliverAngle') drawHistogram();
      // Another up axis is another view of the object: frame it again.
      if (id === 'up') page.viewer?.resetView();
    });
  }
  // Moving the slider means "show me the cut".
  $('clipPos').addEventListener('input', () => {
    if (!$('clip').checked) {
      $('clip').checked = true;
      page.viewer?.set(viewOptions());
    }
  });
  $('fit').addEventListener('click', () => page.viewer?.fit());
}

// ---- events --------------------------------------------------------------------------------

function installForm() {
  el.form.addEventListener('submit', (e) => {
    e.preventDefault();
    startRun();
  });
  el.cancel.addEventListener('click', () => {
    if (page.run === null) return;
    el.cancel.disabled = true;
    el.progressText.textContent = 'cancelling…';
    page.run.controller.abort();
  });
  el.kind.addEventListener('change', () => {
    showDomainBox();
    if (el.kind.value === S.FUNCTION && el.source.value.trim() === '') {
      el.source.value = S.PRESETS[0].source;
      el.boundingRadius.value = String(S.PRESETS[0].boundingRadius);
    }
    checkSourceNow();
    applyDefaults();
  });
  el.preset.addEventListener('change', () => {
    const p = S.PRESETS[Number(el.preset.value)];
    if (!p) return;
    el.source.value = p.source;
    el.boundingRadius.value = String(p.boundingRadius);
    el.preset.value = '';
    checkSourceNow();
    applyDefaults();
  });
  el.source.addEventListener('input', () => {
    clearTimeout(sourceTimer);
    sourceTimer = setTimeout(checkSourceNow, 250);
    updateUrl();
  });
  el.boundingRadius.addEventListener('input', () => {
    if (!page.criteriaEdited && Number(el.boundingRadius.value) > 0) applyDefaults();
    else updateUrl();
  });
  for (const k of S.CRITERIA) {
    criteriaInput[k].addEventListener('input', () => {
      page.criteriaEdited = true;
      updateUrl();
    });
  }
  for (const input of [el.surfaceOnly, el.seed, el.maxVertices, el.timeLimit, el.optimizeTimeLimit, el.featureAngle, ...Object.values(el.stages)]) input.addEventListener('input', updateUrl);
  el.features.addEventListener('input', () => {
    updateFeaturesUi();
    updateUrl();
  });
  $('defaults').addEventListener('click', applyDefaults);
  el.file.addEventListener('change', () => {
    const f = el.file.files && el.file.files[0];
    el.file.value = '';
    if (f) loadFile(f);
  });
  for (const a of document.querySelectorAll('[data-sample]')) {
    a.addEventListener('click', (e) => {
      e.preventDefault();
      loadSample(a.dataset.sample);
    });
  }
  for (const b of document.querySelectorAll('[data-download]')) {
    b.addEventListener('click', () => download(b.dataset.download));
  }
  // Drag & drop of a file anywhere on the page.
  const hasFiles = (e) => e.dataTransfer && [...e.dataTransfer.types].includes('Files');
  let depth = 0;
  window.addEventListener('dragenter', (e) => {
    if (!hasFiles(e)) return;
    e.preventDefault();
    depth++;
    el.drop.hidden = false;
  });
  window.addEventListener('dragover', (e) => {
    if (!hasFiles(e)) return;
    e.preventDefault();
    e.dataTransfer.dropEffect = 'copy';
  });
  window.addEventListener('dragleave', () => {
    depth = Math.max(0, depth - 1);
    if (depth === 0) el.drop.hidden = true;
  });
  window.addEventListener('drop', (e) => {
    if (!hasFiles(e)) return;
    e.preventDefault();
    depth = 0;
    el.drop.hidden = true;
    const f = e.dataTransfer.files[0];
    if (f) loadFile(f);
  });
}

// ---- start-up ------------------------------------------------------------------------------

async function main() {
  try {
    page.viewer = new Viewer(el.canvas, {
      onChange: onViewChange,
      onError: (m) => {
        page.viewerError = m;
        el.viewerMessage.textContent = m;
      },
    });
    page.viewer.set(viewOptions());
  } catch (e) {
    console.error(e);
    page.viewer = null;
    page.viewerError = messageOf(e);
    el.viewerMessage.textContent = page.viewerError;
  }
  installToolbar();
  installForm();
  fillGallery();
  let loaded = true;
  try {
    page.shapes = await implicitShapes();
    el.version.textContent = `Version ${await version()}.`;
  } catch (e) {
    loaded = false;
    showError(`The delmesh package could not be loaded: ${messageOf(e)}. Build it with \`npm run build\` (bash scripts/main.sh does this).`);
  }
  fillDomainSelect();
  const { settings, run, problems } = S.fromQuery(location.search, page.shapes);
  writeForm(settings);
  page.criteriaEdited = location.search.length > 1;
  for (const p of problems) addWarning(p);
  updateUrl();
  if (!loaded) {
    setState('error');
    return;
  }
  page.mesher = createMesher();
  setState('ready');
  if (run) startRun();
}

main();
