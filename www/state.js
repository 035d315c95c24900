// The demo page's shared state: its elements (`el`), the page object (`page`, also
// `window.__delmeshDemo`), `document.body.dataset.state`, number formatting, and the messages
// (errors, warnings) and clearing of the last result.

import * as S from './settings.js';

export const $ = (id) => document.getElementById(id);
export const el = {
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
  order2: $('order2'),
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
export const criteriaInput = Object.fromEntries(S.CRITERIA.map((k) => [k, $(k)]));

/** The page's state, also reachable as `window.__delmeshDemo` (tests, the console). */
export const page = {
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
};
window.__delmeshDemo = page;

export const setState = (s) => {
  document.body.dataset.state = s;
};
export const messageOf = (e) => (e instanceof Error ? e.message : String(e));
// One formatter, made at load: the first toLocaleString call of a page sets up ICU (tens of
// milliseconds), which must not happen in the first progress message of a run.
const NUMBER_FORMAT = new Intl.NumberFormat('en-US');
NUMBER_FORMAT.format(1234.5);
export const fmt = (n) => (typeof n === 'number' ? NUMBER_FORMAT.format(n) : '—');

// ---- messages ------------------------------------------------------------------------------

export function showError(message) {
  el.error.textContent = message;
  el.error.hidden = false;
}

export function clearError() {
  el.error.textContent = '';
  el.error.hidden = true;
}

/** Forgets the last result: statistics, histogram, downloads, the "done" line and the view. */
export function clearResult() {
  page.result = null;
  el.stats.hidden = true;
  el.statsList.replaceChildren();
  el.histogram.replaceChildren();
  page.viewer?.clear();
  el.viewerMessage.textContent = '';
}

/** An error before or during a run: shown, and nothing of an earlier run stays on screen. */
export function fail(message) {
  showError(message);
  clearResult();
  el.progress.dataset.outcome = 'error';
  el.progressText.textContent = 'failed';
  setState('error');
}

export function addWarning(message) {
  const li = document.createElement('li');
  li.textContent = message;
  el.warnings.append(li);
  el.warnings.hidden = false;
}

export function clearWarnings() {
  el.warnings.replaceChildren();
  el.warnings.hidden = true;
}
