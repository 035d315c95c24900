// The demo page: settings form (kept in the URL), a gallery, runs in the package's module
// worker with live progress and snapshots of the growing mesh, statistics, histogram,
// downloads, file upload and drag & drop, sharp features of surfaces (drawn as lines).
// `document.body.dataset.state` is `loading`, then `ready`, and `running`, `done`, `error` or
// `cancelled` (tests and embedding pages wait for it); `document.body.dataset.featureEdges`
// the number of feature edges the viewer draws (0 when hidden or none).
//
// Responsiveness while meshing: the viewer draws in a worker (www/viewer.js), and a snapshot
// is only shown when the viewer is idle and the last frame's cost allows
// (SNAPSHOT_FRAME_FACTOR in www/runs.js), so that neither uploads nor frames pile up; Cancel
// settles the run at once (the package rejects on abort).
//
// The page is split by concern: www/state.js (elements, state, messages), www/form.js (the
// form, files, gallery), www/runs.js (runs, results, downloads), www/toolbar.js (the viewer
// toolbar); this file installs the events and starts the page.

import { createMesher, implicitShapes, version } from 'delmesh';
import * as S from './settings.js';
import { Viewer } from './viewer.js';
import { $, addWarning, criteriaInput, el, messageOf, page, setState, showError } from './state.js';
import { applyDefaults, checkSourceNow, fillDomainSelect, fillGallery, loadFile, loadSample, scheduleSourceCheck, showDomainBox, updateFeaturesUi, updateUrl, writeForm } from './form.js';
import { download, startRun } from './runs.js';
import { installToolbar, onViewChange, viewOptions } from './toolbar.js';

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
    scheduleSourceCheck();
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
  for (const input of [el.surfaceOnly, el.order2, el.seed, el.maxVertices, el.timeLimit, el.optimizeTimeLimit, el.featureAngle, ...Object.values(el.stages)]) input.addEventListener('input', updateUrl);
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
