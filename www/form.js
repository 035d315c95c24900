// The demo page's form: the domain selector and function editor (checked as you type; "Mesh
// it" stays disabled while the function does not work), the criteria and their defaults, the
// sharp-features toggle, the settings in the URL, files (input, drop, samples) and the gallery.

import * as S from './settings.js';
import { $, clearError, criteriaInput, el, fail, messageOf, page } from './state.js';
import { startRun } from './runs.js';

// ---- the form ------------------------------------------------------------------------------

export function fillDomainSelect() {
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
export function readForm() {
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
  const settings = { domain, criteria, features, surfaceOnly: el.surfaceOnly.checked, order: el.order2.checked ? 2 : 1, seed: seed || 0, maxVertices, timeLimit, optimize, optimizeTimeLimit };
  return { settings, problems };
}

function writeCriteria(criteria) {
  for (const k of S.CRITERIA) criteriaInput[k].value = criteria[k] === null || criteria[k] === undefined ? '' : String(criteria[k]);
}

export function writeForm(settings) {
  const d = settings.domain;
  el.kind.value = d.kind === 'implicit' ? d.name : d.kind;
  if (d.kind === S.FUNCTION) {
    el.source.value = d.source;
    el.boundingRadius.value = String(d.boundingRadius);
  }
  writeCriteria(settings.criteria);
  setFeatures(settings.features);
  el.surfaceOnly.checked = settings.surfaceOnly;
  el.order2.checked = settings.order === 2;
  // A link with second order shows its toggle.
  if (settings.order === 2) el.order2.closest('details').open = true;
  for (const [stage, on] of S.STAGES) el.stages[stage].checked = settings.optimize ? settings.optimize[stage] : on;
  el.seed.value = String(settings.seed || 0);
  el.maxVertices.value = settings.maxVertices ? String(settings.maxVertices) : '';
  el.timeLimit.value = settings.timeLimit ? String(settings.timeLimit) : '';
  el.optimizeTimeLimit.value = settings.optimizeTimeLimit ? String(settings.optimizeTimeLimit) : '';
  showDomainBox();
  checkSourceNow();
}

export function showDomainBox() {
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
export function updateFeaturesUi() {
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
export function applyDefaults() {
  const { settings } = readForm();
  writeCriteria(S.defaultCriteria(S.domainRadius(settings.domain)));
  page.criteriaEdited = false;
  updateUrl();
}

/** The page URL (and the share link) follow the form. */
export function updateUrl() {
  const { settings } = readForm();
  const q = S.toQuery(settings);
  history.replaceState(null, '', q ? `?${q}` : location.pathname);
  el.share.href = `?${S.toQuery(settings, { run: true })}`;
}

let sourceTimer = 0;
/** Checks the function a moment after the last keystroke. */
export function scheduleSourceCheck() {
  clearTimeout(sourceTimer);
  sourceTimer = setTimeout(checkSourceNow, 250);
}

/** Shows what is wrong with the function, inline; returns the message or null. */
export function checkSourceNow() {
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
export function updateStartButton() {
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

export function readFileOptions(problems) {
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
export async function loadFile(file, preset = null) {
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

export async function loadSample(name, preset = null) {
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

export function fillGallery() {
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
