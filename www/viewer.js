// The demo's 3D viewer, on the page's side: the canvas's controls (orbit, pan, zoom with mouse
// and touch), the camera and view options, and a render worker (www/render-worker.js) that
// owns the canvas (`transferControlToOffscreen`) and draws it with WebGL2 (www/render.js).
// Drawing in a worker keeps the page responsive whatever a frame costs: with a software
// renderer and compositor (SwiftShader, as in CI) the thread that draws a large mesh waits
// for it, and that is not the page's thread.
//
// `setMesh` takes any object with delmesh's arrays (a result or a snapshot; a snapshot's
// buffers may be transferred); `set` changes view options; `sample` (async) counts the drawn
// pixels; `quality` is the minimum dihedral angle per tetrahedron once the worker computed it.
// Sharp features (`featureEdges`, and the corners: `vertexDimensions` 0) are drawn as lines and
// points over the surface (option `featureEdges`).

import { boundingBox, countBelow } from './quality.js';
import { cameraMatrices } from './camera.js';

export { BACKGROUND, QUALITY_MAX_DEG } from './render.js';

const MESH_KEYS = ['positions', 'triangles', 'triangleLabels', 'triangleSubdomains', 'tetrahedra', 'tetrahedronLabels', 'featureEdges', 'vertexDimensions'];

export class Viewer {
  /**
   * @param {HTMLCanvasElement} canvas
   * @param {{ onChange?: (info: object) => void }} [hooks] called after a mesh or an option
   *   changed what is shown (sliver counts, ...)
   */
  constructor(canvas, hooks = {}) {
    if (typeof canvas.transferControlToOffscreen !== 'function' || typeof OffscreenCanvas !== 'function') {
      throw new Error('this browser cannot draw in a worker (no OffscreenCanvas): the mesh cannot be shown (meshing and downloads still work)');
    }
    this.canvas = canvas;
    this.hooks = hooks;
    this.software = false;
    this.failed = null;
    this.mesh = null;
    this.meshId = 0;
    this.shownMeshId = 0;
    this.seq = 0;
    this.waiting = [];
    this.samples = new Map();
    this.counts = { vertices: 0, triangles: 0, tetrahedra: 0, featureEdges: 0 };
    /** The feature edges and corners the last frame drew. */
    this.drawnFeatureEdges = 0;
    this.drawnCorners = 0;
    this.quality = null;
    this.qualityWanted = false;
    this.options = {
      colorBy: 'patch',
      edges: true,
      featureEdges: true,
      clip: false,
      clipAxis: 2,
      clipPos: 0.5,
      clipFlip: false,
      clipMode: 'crossing',
      slivers: false,
      sliverDeg: 10,
      up: 'z',
    };
    // Looking from +x, +y, +z: the default cuts (keep the low side) face the camera.
    this.camera = { yaw: 0.75, pitch: 0.45, dist: 5, target: [0, 0, 0], fov: (35 * Math.PI) / 180 };
    this.radius = 1;
    this.center = [0, 0, 0];
    this.bbox = null;
    this.busy = false;
    /** The last frame's cost in the worker (ms), and the surface triangles it drew. */
    this.frameCost = 0;
    this.drawnTriangles = 0;
    /** Frames of the current mesh that drew fewer surface triangles than it has (0 expected). */
    this.partialFrames = 0;
    this.frames = 0;
    const off = canvas.transferControlToOffscreen();
    this.worker = new Worker(new URL('./render-worker.js', import.meta.url), { type: 'module' });
    this.worker.onmessage = (e) => this.onMessage(e.data);
    this.worker.onerror = (e) => {
      e.preventDefault();
      this.fail(`the render worker failed: ${e.message || 'see the console'}`);
    };
    this.worker.postMessage({ type: 'init', canvas: off }, [off]);
    this.installControls();
    // The canvas's size, from the observer (reading clientWidth would force a layout whenever
    // the page changed something before a state is sent).
    this.size = [canvas.clientWidth, canvas.clientHeight];
    this.resizeObserver = new ResizeObserver((entries) => {
      const r = entries[entries.length - 1].contentRect;
      this.size = [r.width, r.height];
      this.sendState();
    });
    this.resizeObserver.observe(canvas);
    this.sendState();
  }

  onMessage(m) {
    if (m.type === 'ready') {
      this.software = m.software;
      this.changed();
    } else if (m.type === 'frame') {
      this.frameCost = m.ms;
      this.frames = m.frames;
      this.shownMeshId = m.meshId;
      // A frame of the current mesh draws all of its surface (tests: none drew part of it).
      if (m.meshId === this.meshId && m.drawn < this.counts.triangles) this.partialFrames++;
      if (m.drawn !== this.drawnTriangles || m.featureEdges !== this.drawnFeatureEdges || m.corners !== this.drawnCorners) {
        this.drawnTriangles = m.drawn;
        this.drawnFeatureEdges = m.featureEdges;
        this.drawnCorners = m.corners;
        this.changed();
      }
      this.waiting = this.waiting.filter((w) => {
        if (m.seq >= w.seq && m.meshId >= w.meshId) {
          w.resolve();
          return false;
        }
        return true;
      });
    } else if (m.type === 'quality') {
      if (m.meshId === this.meshId) {
        this.quality = m.quality;
        this.changed();
      }
    } else if (m.type === 'sample') {
      const s = this.samples.get(m.id);
      this.samples.delete(m.id);
      if (s) s(m.result);
    } else if (m.type === 'error') {
      this.fail(m.message);
    }
  }

  fail(message) {
    this.failed = message;
    for (const w of this.waiting) w.resolve();
    this.waiting = [];
    if (this.hooks.onError) this.hooks.onError(message);
  }

  /** What the render worker draws: camera, size, options, the cut plane, busy. */
  sendState() {
    const dpr = Math.min(2, window.devicePixelRatio || 1);
    const o = this.options;
    this.seq++;
    this.worker.postMessage({
      type: 'state',
      state: {
        seq: this.seq,
        camera: { ...this.camera, target: [...this.camera.target] },
        width: Math.max(1, Math.round(this.size[0] * dpr)),
        height: Math.max(1, Math.round(this.size[1] * dpr)),
        dpr,
        up: o.up,
        colorBy: o.colorBy,
        edges: o.edges,
        featureEdges: o.featureEdges,
        clip: o.clip,
        clipAxis: o.clipAxis,
        clipMode: o.clipMode,
        slivers: o.slivers,
        sliverDeg: o.sliverDeg,
        plane: this.plane(),
        busy: this.busy,
        wantQuality: this.qualityWanted,
      },
    });
  }

  /**
   * Shows a mesh: `{ positions, triangles, triangleLabels, triangleSubdomains, tetrahedra,
   * tetrahedronLabels, featureEdges?, vertexDimensions? }` (a MeshResult or a snapshot).
   * @param {object} mesh
   * @param {{ fit?: boolean, quality?: boolean, transfer?: boolean }} [opts] `fit`: frame the
   *   mesh; `quality`: compute per-tetrahedron quality even if nothing shows it yet;
   *   `transfer`: hand the arrays' buffers to the worker (they become unusable here)
   */
  setMesh(mesh, opts = {}) {
    const box = boundingBox(mesh.positions);
    if (opts.fit || this.bbox === null) {
      this.bbox = box;
      if (box) {
        this.center = [(box[0] + box[3]) / 2, (box[1] + box[4]) / 2, (box[2] + box[5]) / 2];
        this.radius = Math.max(1e-12, Math.hypot(box[3] - box[0], box[4] - box[1], box[5] - box[2]) / 2);
      }
    } else if (box) {
      // Keep the frame (the camera stays put while a mesh grows), widen the cut's range.
      const b = this.bbox;
      this.bbox = [Math.min(b[0], box[0]), Math.min(b[1], box[1]), Math.min(b[2], box[2]), Math.max(b[3], box[3]), Math.max(b[4], box[4]), Math.max(b[5], box[5])];
    }
    this.counts = {
      vertices: mesh.positions.length / 3,
      triangles: mesh.triangles.length / 3,
      tetrahedra: (mesh.tetrahedra?.length ?? 0) / 4,
      featureEdges: (mesh.featureEdges?.length ?? 0) / 2,
    };
    // The worker gets its own arrays: these (transferred), or copies made with slice (a plain
    // memory copy) and transferred, which costs the page less than posting them to be cloned.
    const arrays = {};
    for (const k of MESH_KEYS) if (mesh[k]) arrays[k] = opts.transfer ? mesh[k] : mesh[k].slice();
    const transfer = [...new Set(Object.values(arrays).map((a) => a.buffer))];
    this.mesh = opts.transfer ? null : mesh;
    this.meshId++;
    this.quality = null;
    this.qualityWanted = !!opts.quality;
    this.worker.postMessage({ type: 'mesh', id: this.meshId, mesh: arrays, center: this.center, radius: this.radius }, transfer);
    if (opts.fit) this.fit();
    this.sendState();
    this.changed();
  }

  /** Removes the mesh. */
  clear() {
    this.mesh = null;
    this.meshId++;
    this.counts = { vertices: 0, triangles: 0, tetrahedra: 0, featureEdges: 0 };
    this.quality = null;
    this.worker.postMessage({ type: 'clear' });
    this.sendState();
    this.changed();
  }

  /** Changes view options (see `this.options`). */
  set(changes) {
    Object.assign(this.options, changes);
    this.sendState();
    this.changed();
  }

  /** Whether the page is meshing (the page then paces snapshots by the frame cost). */
  setBusy(busy) {
    if (this.busy === busy) return;
    this.busy = busy;
    this.sendState();
  }

  /** True when the worker has drawn the last mesh set: a new one would be shown at once. */
  idle() {
    return this.shownMeshId === this.meshId;
  }

  /**
   * Draws now (in the worker) and counts the pixels that differ from the background (tests:
   * the canvas is not blank), and those of the feature edges' colour.
   * @returns {Promise<{ width: number, height: number, foreground: number, colors: number, featurePixels: number }>}
   */
  sample() {
    const id = this.seq * 1000 + this.samples.size + 1;
    return new Promise((resolve) => {
      this.samples.set(id, resolve);
      this.worker.postMessage({ type: 'sample', id });
    });
  }

  /** What is shown, for the page: counts, and slivers below the threshold when known. */
  info() {
    const q = this.quality;
    return {
      ...this.counts,
      qualityKnown: q !== null,
      slivers: q === null ? null : countBelow(q, this.options.sliverDeg),
      frames: this.frames,
      software: this.software,
      drawnTriangles: this.drawnTriangles,
      drawnFeatureEdges: this.drawnFeatureEdges,
      drawnCorners: this.drawnCorners,
    };
  }

  changed() {
    if (this.hooks.onChange) this.hooks.onChange(this.info());
  }

  /** Frames the whole mesh. */
  fit() {
    const c = this.camera;
    c.target = [0, 0, 0];
    c.dist = (this.radius / Math.sin(c.fov / 2)) * 1.08;
    this.sendState();
  }

  /** The initial view direction, framing the whole mesh (e.g. after the up axis changed). */
  resetView() {
    this.camera.yaw = 0.75;
    this.camera.pitch = 0.45;
    this.fit();
  }

  /** The cut plane in the viewer's (centred) coordinates: [nx, ny, nz, c]. */
  plane() {
    const o = this.options;
    const a = o.clipAxis;
    const b = this.bbox || [-1, -1, -1, 1, 1, 1];
    const lo = b[a] - this.center[a];
    const hi = b[a + 3] - this.center[a];
    // A little beyond the box at both ends, so that the slider can show everything or nothing.
    const pad = (hi - lo) * 0.01 + 1e-12;
    const c = lo - pad + (hi - lo + 2 * pad) * o.clipPos;
    const n = [0, 0, 0];
    n[a] = o.clipFlip ? -1 : 1;
    return [n[0], n[1], n[2], o.clipFlip ? -c : c];
  }

  // ---- controls ----------------------------------------------------------------------------

  installControls() {
    const cv = this.canvas;
    const pointers = new Map();
    let last = null; // previous gesture state
    const gesture = () => {
      const ps = [...pointers.values()];
      if (ps.length === 1) return { n: 1, x: ps[0].x, y: ps[0].y, pan: ps[0].pan };
      const [a, b] = ps;
      return { n: 2, x: (a.x + b.x) / 2, y: (a.y + b.y) / 2, d: Math.hypot(a.x - b.x, a.y - b.y) };
    };
    cv.addEventListener('pointerdown', (e) => {
      try {
        cv.setPointerCapture(e.pointerId);
      } catch {
        // A pointer that is already gone (or a synthetic one): no capture, the gesture still works.
      }
      pointers.set(e.pointerId, { x: e.clientX, y: e.clientY, pan: e.button === 1 || e.button === 2 || e.shiftKey || e.ctrlKey || e.metaKey });
      last = pointers.size <= 2 ? gesture() : null;
    });
    const end = (e) => {
      pointers.delete(e.pointerId);
      last = pointers.size > 0 && pointers.size <= 2 ? gesture() : null;
    };
    cv.addEventListener('pointerup', end);
    cv.addEventListener('pointercancel', end);
    cv.addEventListener('pointermove', (e) => {
      const p = pointers.get(e.pointerId);
      if (!p) return;
      p.x = e.clientX;
      p.y = e.clientY;
      if (pointers.size > 2 || last === null) return;
      const g = gesture();
      const dx = g.x - last.x;
      const dy = g.y - last.y;
      if (g.n === 1 && last.n === 1 && !g.pan) {
        this.orbit(dx, dy);
      } else if (g.n === 1 && last.n === 1) {
        this.pan(dx, dy);
      } else if (g.n === 2 && last.n === 2) {
        this.pan(dx, dy);
        if (g.d > 0 && last.d > 0) this.zoom(last.d / g.d);
      }
      last = g;
    });
    cv.addEventListener('contextmenu', (e) => e.preventDefault());
    cv.addEventListener(
      'wheel',
      (e) => {
        e.preventDefault();
        const unit = e.deltaMode === 1 ? 16 : e.deltaMode === 2 ? 400 : 1;
        this.zoom(Math.exp((e.deltaY * unit) / 600));
      },
      { passive: false },
    );
    cv.addEventListener('dblclick', () => this.fit());
  }

  orbit(dx, dy) {
    const c = this.camera;
    c.yaw -= dx * 0.008;
    c.pitch = Math.max(-1.55, Math.min(1.55, c.pitch + dy * 0.008));
    this.sendState();
  }

  pan(dx, dy) {
    const c = this.camera;
    const h = Math.max(1, this.canvas.clientHeight);
    const s = (2 * c.dist * Math.tan(c.fov / 2)) / h;
    // The camera's right and up vectors: the first two rows of the view matrix.
    const m = cameraMatrices(c, this.options.up, this.radius, 1).view;
    for (let i = 0; i < 3; i++) c.target[i] += s * (-dx * m[4 * i] + dy * m[4 * i + 1]);
    this.sendState();
  }

  zoom(factor) {
    const c = this.camera;
    c.dist = Math.max(this.radius * 0.02, Math.min(this.radius * 100, c.dist * factor));
    this.sendState();
  }

  /** Resolves when the render worker has drawn everything set so far (mesh, view). */
  drawn() {
    const seq = this.seq;
    const meshId = this.meshId;
    if (this.failed) return Promise.resolve();
    return new Promise((resolve) => this.waiting.push({ seq, meshId, resolve }));
  }
}
