// The demo page's viewer toolbar: view options (colouring, edges, feature edges, the cut,
// slivers, the up axis) and the information line under the view.

import { $, el, fmt, page } from './state.js';
import { drawHistogram } from './runs.js';

// ---- the viewer's toolbar ------------------------------------------------------------------

export function viewOptions() {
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

export function onViewChange(info) {
  const o = page.viewer.options;
  el.viewInfo.textContent =
    info.vertices === 0 && info.triangles === 0
      ? ''
      : `${fmt(info.vertices)} vertices · ${fmt(info.triangles)} triangles · ${fmt(info.tetrahedra)} tetrahedra` +
        (info.software ? ' · software rendering' : '');
  if (info.featureEdges > 0) el.viewInfo.textContent += ` · ${fmt(info.featureEdges)} feature edges`;
  // While meshing, a large surface may be previewed with a subset of its triangles.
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

export function installToolbar() {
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
