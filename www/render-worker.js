// The demo viewer's render worker: owns the WebGL2 context of the page's canvas (an
// OffscreenCanvas, see www/viewer.js), draws at its own animation frames, and computes the
// per-tetrahedron quality. Messages:
//
// page -> worker
//   { type: 'init', canvas }                        the OffscreenCanvas (transferred)
//   { type: 'mesh', id, mesh, center, radius }      arrays to draw (see Renderer.setMesh)
//   { type: 'clear' }
//   { type: 'state', state }                        camera, size, view options, plane, busy
//   { type: 'sample', id }                          draw now and count the drawn pixels
// worker -> page
//   { type: 'ready', software }                     the context exists
//   { type: 'frame', ms, drawn, featureEdges, corners, meshId, seq, frames }
//                                                   after each frame: its cost, the surface
//                                                   triangles, feature edges and corners
//                                                   drawn, what it showed
//   { type: 'quality', meshId, quality }            minimum dihedral angle per tetrahedron
//   { type: 'sample', id, result }
//   { type: 'error', message }                      no WebGL2 here, or a shader failed

import { Renderer } from './render.js';
import { computeMinDihedral } from './quality.js';

let renderer = null;
let pending = false;
let qualityFor = 0;

const post = (m, transfer) => self.postMessage(m, transfer || []);
const nextFrame = typeof self.requestAnimationFrame === 'function' ? (f) => self.requestAnimationFrame(f) : (f) => setTimeout(f, 16);

// A message to ourselves arrives after the current task, which for a frame includes the
// commit of the drawing: its time measures the frame.
const channel = new MessageChannel();
const afterTask = [];
channel.port1.onmessage = () => afterTask.shift()();

function requestFrame() {
  if (pending || renderer === null || renderer.state === null) return;
  pending = true;
  nextFrame(frame);
}

function frame() {
  pending = false;
  const r = renderer;
  const t0 = performance.now();
  r.render();
  const drawn = r.drawnCount;
  const { drawnFeatureEdges: featureEdges, drawnCorners: corners } = r;
  const meshId = r.meshId;
  const seq = r.state.seq;
  afterTask.push(() => {
    const ms = performance.now() - t0;
    post({ type: 'frame', ms, drawn, featureEdges, corners, meshId, seq, frames: r.frames });
  });
  channel.port2.postMessage(null);
}

/** Computes the quality of the current mesh when the view needs it (in chunks). */
function updateQuality() {
  const r = renderer;
  const s = r.state;
  if (!r.mesh || r.counts.tetrahedra === 0 || r.quality !== null || qualityFor === r.meshId) return;
  if (!(s.wantQuality || s.colorBy === 'quality' || s.slivers)) return;
  const id = r.meshId;
  const mesh = r.mesh;
  qualityFor = id;
  computeMinDihedral(mesh.positions, mesh.tetrahedra, () => r.meshId !== id).then((q) => {
    if (qualityFor === id) qualityFor = 0;
    if (q === null || r.meshId !== id) return;
    r.setQuality(q);
    const copy = q.slice();
    post({ type: 'quality', meshId: id, quality: copy }, [copy.buffer]);
    requestFrame();
  });
}

self.onmessage = (e) => {
  const m = e.data;
  try {
    if (m.type === 'init') {
      renderer = new Renderer(m.canvas);
      post({ type: 'ready', software: renderer.software });
    } else if (renderer === null) {
      return;
    } else if (m.type === 'mesh') {
      renderer.setMesh(m.mesh, m.id, m.center, m.radius);
      if (renderer.state) updateQuality();
      requestFrame();
    } else if (m.type === 'clear') {
      renderer.clear();
      requestFrame();
    } else if (m.type === 'state') {
      renderer.setState(m.state);
      updateQuality();
      requestFrame();
    } else if (m.type === 'sample') {
      post({ type: 'sample', id: m.id, result: renderer.sample() });
    }
  } catch (err) {
    post({ type: 'error', message: err && err.message ? err.message : String(err) });
  }
};
