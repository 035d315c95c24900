// The WebGL2 renderer of the demo's viewer, run in a worker on an OffscreenCanvas
// (www/render-worker.js): the page's main thread never waits for the GPU. With a software
// renderer (SwiftShader, as in CI) and a software compositor, a frame of a large mesh takes
// long, and the thread that draws it waits for it; here that is this worker, so the page
// stays responsive (measured by tests/browser/demo.spec.mjs).
//
// Large meshes: the surface triangles are uploaded once as plain vertex attributes (three
// corners per triangle), which even a software renderer draws fast; the
// tetrahedra, needed only by the cut and the sliver views, are uploaded (when first needed) as
// textures that the shaders pull vertices from (`gl_VertexID` selects a tetrahedron's face and
// its corner). Nothing is rebuilt when the cut moves or the colouring changes: those are
// uniforms, and each tetrahedron decides in the vertex shader whether it is drawn. Flat
// normals come from screen-space derivatives (the surface) or the fetched corners (the
// tetrahedra); the edge overlay's barycentric coordinates from the corner number.
//
// Every frame draws the whole mesh, also while meshing: a preview is never a subset of the
// surface (a subset looked speckled under software rendering, and a cut through it like a
// sparse point cloud). The page keeps frames from piling up instead: it shows a snapshot only
// once the last one is drawn, at most every few frame costs (www/app.js).
//
// Sharp features: the feature edges are quads a few pixels wide (one instance per edge,
// widened in screen space) and the corners dots, drawn last over everything with a dark rim,
// pulled toward the eye by a few pixels' worth of depth so that they win against the
// triangles they lie on while the far side of the part still hides them. With a cut, the ones
// in front of the plane (on the part cut away) are drawn faded: the cut keeps the outline.
//
// This file holds the Renderer (its state and uploads, a frame's set-up); the shaders are in
// www/shaders.js, the GL helpers in www/gl.js, the drawing passes in www/passes.js.

import { cameraMatrices } from './camera.js';
import { BACKGROUND, FEATURE_COLOR, FEATURE_VS, FEATURE_FS, FS, SURFACE_VS, TETS_VS } from './shaders.js';
import { program, uploadTexture, softwareRenderer } from './gl.js';
import { drawFeatures, drawSurface, drawTetrahedra } from './passes.js';

export { BACKGROUND, QUALITY_MAX_DEG, FEATURE_COLOR } from './shaders.js';

/**
 * Draws delmesh's arrays on a canvas (an OffscreenCanvas in the render worker). `state` is
 * what the page's Viewer sends: camera, size, view options, the cut plane, `busy`.
 */
export class Renderer {
  /** @param {OffscreenCanvas | HTMLCanvasElement} canvas */
  constructor(canvas) {
    this.canvas = canvas;
    this.software = softwareRenderer();
    const gl = canvas.getContext('webgl2', { antialias: !this.software, alpha: false, premultipliedAlpha: false });
    if (!gl) throw new Error('this browser has no WebGL2 in workers: the mesh cannot be shown (meshing and downloads still work)');
    this.gl = gl;
    this.width = Math.min(4096, gl.getParameter(gl.MAX_TEXTURE_SIZE));
    this.initGl();
    this.mesh = null;
    this.meshId = 0;
    this.counts = { vertices: 0, triangles: 0, tetrahedra: 0 };
    this.quality = null;
    this.center = [0, 0, 0];
    this.radius = 1;
    this.state = null;
    this.frames = 0;
    /** Surface triangles drawn by the last frame. */
    this.drawnCount = 0;
    /** The feature edges and corners uploaded, and drawn by the last frame. */
    this.featureCount = { edges: 0, corners: 0 };
    this.drawnFeatureEdges = 0;
    this.drawnCorners = 0;
    this.warmUp();
  }

  initGl() {
    const gl = this.gl;
    this.surfaceProgram = program(gl, SURFACE_VS, FS);
    this.tetProgram = program(gl, TETS_VS, FS);
    this.featureProgram = program(gl, FEATURE_VS, FEATURE_FS);
    this.vao = gl.createVertexArray(); // no attributes: every tetrahedron vertex is pulled
    this.surface = this.createSurfaceBuffers();
    this.features = { edges: this.createFeatureBuffers(24, 12), corners: this.createFeatureBuffers(12, 0) };
    this.tex = {};
    this.uploaded = false;
    this.featuresUploaded = false;
    this.volumeUploaded = false;
    this.selection = null;
  }

  /**
   * The mesh to draw (arrays of a result or a snapshot), centred on `center`; its radius
   * sets the depth range. Uploaded at the next frame.
   */
  setMesh(mesh, id, center, radius) {
    this.mesh = mesh;
    this.meshId = id;
    this.center = center;
    this.radius = radius;
    this.counts = { vertices: mesh.positions.length / 3, triangles: mesh.triangles.length / 3, tetrahedra: (mesh.tetrahedra?.length ?? 0) / 4 };
    this.quality = null;
    this.uploaded = false;
    this.featuresUploaded = false;
    this.volumeUploaded = false;
    this.selection = null;
  }

  clear() {
    this.mesh = null;
    this.meshId = 0;
    this.counts = { vertices: 0, triangles: 0, tetrahedra: 0 };
    this.featureCount = { edges: 0, corners: 0 };
    this.quality = null;
    this.selection = null;
  }

  /** The per-tetrahedron quality (minimum dihedral angles), for colouring and slivers. */
  setQuality(q) {
    this.quality = q;
    if (this.volumeUploaded) {
      const gl = this.gl;
      this.tex.qual = uploadTexture(gl, this.tex.qual, gl.R32F, gl.RED, gl.FLOAT, 1, q, q.length, this.width);
    }
  }

  createSurfaceBuffers() {
    const gl = this.gl;
    const vao = gl.createVertexArray();
    const pos = gl.createBuffer();
    const ids = gl.createBuffer();
    gl.bindVertexArray(vao);
    gl.bindBuffer(gl.ARRAY_BUFFER, pos);
    gl.enableVertexAttribArray(0);
    gl.vertexAttribPointer(0, 3, gl.FLOAT, false, 0, 0);
    gl.bindBuffer(gl.ARRAY_BUFFER, ids);
    gl.enableVertexAttribArray(1);
    gl.vertexAttribIPointer(1, 2, gl.INT, 0, 0);
    gl.bindVertexArray(null);
    gl.bindBuffer(gl.ARRAY_BUFFER, null);
    return { vao, pos, ids };
  }

  /**
   * A vertex array of per-instance endpoints (attributes 0 and 1, `stride` bytes apart per
   * instance, the second `second` bytes into it): edges (24, 12), corners (12, 0: both the same).
   */
  createFeatureBuffers(stride, second) {
    const gl = this.gl;
    const vao = gl.createVertexArray();
    const buf = gl.createBuffer();
    gl.bindVertexArray(vao);
    gl.bindBuffer(gl.ARRAY_BUFFER, buf);
    for (const [loc, offset] of [[0, 0], [1, second]]) {
      gl.enableVertexAttribArray(loc);
      gl.vertexAttribPointer(loc, 3, gl.FLOAT, false, stride, offset);
      gl.vertexAttribDivisor(loc, 1);
    }
    gl.bindVertexArray(null);
    gl.bindBuffer(gl.ARRAY_BUFFER, null);
    return { vao, buf };
  }

  /** The feature edges (both ends of each) and the corners (vertexDimensions 0), centred. */
  uploadFeatures(mesh) {
    const gl = this.gl;
    const p = mesh.positions;
    const [cx, cy, cz] = this.center;
    const e = mesh.featureEdges || new Uint32Array(0);
    const ends = new Float32Array(3 * e.length);
    for (let k = 0; k < e.length; k++) {
      const v = 3 * e[k];
      ends[3 * k] = p[v] - cx;
      ends[3 * k + 1] = p[v + 1] - cy;
      ends[3 * k + 2] = p[v + 2] - cz;
    }
    const dims = mesh.vertexDimensions;
    let nc = 0;
    if (dims) for (let i = 0; i < dims.length; i++) if (dims[i] === 0) nc++;
    const corners = new Float32Array(3 * nc);
    if (nc > 0) {
      for (let i = 0, k = 0; i < dims.length; i++) {
        if (dims[i] !== 0) continue;
        corners[k++] = p[3 * i] - cx;
        corners[k++] = p[3 * i + 1] - cy;
        corners[k++] = p[3 * i + 2] - cz;
      }
    }
    gl.bindBuffer(gl.ARRAY_BUFFER, this.features.edges.buf);
    gl.bufferData(gl.ARRAY_BUFFER, ends, gl.STATIC_DRAW);
    gl.bindBuffer(gl.ARRAY_BUFFER, this.features.corners.buf);
    gl.bufferData(gl.ARRAY_BUFFER, corners, gl.STATIC_DRAW);
    gl.bindBuffer(gl.ARRAY_BUFFER, null);
    this.featureCount = { edges: e.length >> 1, corners: nc };
  }

  /** The surface triangles as corner attributes (three corners per triangle). */
  uploadSurface(mesh) {
    const gl = this.gl;
    const p = mesh.positions;
    const t = mesh.triangles;
    const nt = t.length / 3;
    const labels = mesh.triangleLabels;
    const sub = mesh.triangleSubdomains;
    const [cx, cy, cz] = this.center;
    const pos = new Float32Array(9 * nt);
    const ids = new Int32Array(6 * nt);
    for (let i = 0; i < nt; i++) {
      const k = i;
      const patch = labels ? labels[i] : 0;
      const s = sub ? (sub[2 * i] !== 0 ? sub[2 * i] : sub[2 * i + 1]) : 0;
      for (let j = 0; j < 3; j++) {
        const v = 3 * t[3 * i + j];
        const o = 9 * k + 3 * j;
        pos[o] = p[v] - cx;
        pos[o + 1] = p[v + 1] - cy;
        pos[o + 2] = p[v + 2] - cz;
        ids[6 * k + 2 * j] = patch;
        ids[6 * k + 2 * j + 1] = s;
      }
    }
    gl.bindBuffer(gl.ARRAY_BUFFER, this.surface.pos);
    gl.bufferData(gl.ARRAY_BUFFER, pos, gl.STATIC_DRAW);
    gl.bindBuffer(gl.ARRAY_BUFFER, this.surface.ids);
    gl.bufferData(gl.ARRAY_BUFFER, ids, gl.STATIC_DRAW);
    gl.bindBuffer(gl.ARRAY_BUFFER, null);
  }

  /** The positions and tetrahedra as textures, for the cut and sliver views. */
  uploadVolume(mesh) {
    const gl = this.gl;
    const W = this.width;
    const p = mesh.positions;
    const nv = p.length / 3;
    const f32 = new Float32Array(p.length);
    const [cx, cy, cz] = this.center;
    for (let i = 0; i < p.length; i += 3) {
      f32[i] = p[i] - cx;
      f32[i + 1] = p[i + 1] - cy;
      f32[i + 2] = p[i + 2] - cz;
    }
    this.tex.pos = uploadTexture(gl, this.tex.pos, gl.RGB32F, gl.RGB, gl.FLOAT, 3, f32, nv, W);
    const tets = mesh.tetrahedra || new Uint32Array(0);
    const nk = tets.length / 4;
    this.tex.tet = uploadTexture(gl, this.tex.tet, gl.RGBA32UI, gl.RGBA_INTEGER, gl.UNSIGNED_INT, 4, tets, nk, W);
    const tl = mesh.tetrahedronLabels || new Int32Array(nk);
    this.tex.tlab = uploadTexture(gl, this.tex.tlab, gl.R32I, gl.RED_INTEGER, gl.INT, 1, tl, nk, W);
    const q = this.quality && this.quality.length === nk ? this.quality : new Float32Array(nk).fill(-1);
    this.tex.qual = uploadTexture(gl, this.tex.qual, gl.R32F, gl.RED, gl.FLOAT, 1, q, nk, W);
  }

  /** The view changed (`state` from the page). */
  setState(state) {
    this.state = state;
  }

  /**
   * Draws each pipeline once (a triangle off-screen), so that a renderer that compiles them
   * on first use (SwiftShader does, for about 100 ms) does it now rather than during a run.
   */
  warmUp() {
    const gl = this.gl;
    const pr = this.surfaceProgram;
    gl.bindBuffer(gl.ARRAY_BUFFER, this.surface.pos);
    gl.bufferData(gl.ARRAY_BUFFER, new Float32Array([0, 0, 0, 1, 0, 0, 0, 1, 0]), gl.STATIC_DRAW);
    gl.bindBuffer(gl.ARRAY_BUFFER, this.surface.ids);
    gl.bufferData(gl.ARRAY_BUFFER, new Int32Array(6), gl.STATIC_DRAW);
    gl.bindBuffer(gl.ARRAY_BUFFER, null);
    gl.viewport(0, 0, 1, 1);
    gl.enable(gl.DEPTH_TEST);
    const off = new Float32Array([1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 5, 5, 5, 1]); // everything far outside the view
    for (const cull of [true, false]) {
      gl.useProgram(pr.p);
      gl.uniformMatrix4fv(pr.u.uView, false, off);
      gl.uniformMatrix4fv(pr.u.uProj, false, off);
      if (cull) gl.enable(gl.CULL_FACE);
      gl.bindVertexArray(this.surface.vao);
      gl.drawArrays(gl.TRIANGLES, 0, 3);
      gl.disable(gl.CULL_FACE);
      const tp = this.tetProgram;
      gl.useProgram(tp.p);
      gl.uniformMatrix4fv(tp.u.uView, false, off);
      gl.uniformMatrix4fv(tp.u.uProj, false, off);
      // Samplers of different types need different units (nothing is bound: zeros are read).
      ['uPos', 'uTet', 'uTLab', 'uQual', 'uVis'].forEach((name, unit) => gl.uniform1i(tp.u[name], unit));
      gl.bindVertexArray(this.vao);
      gl.drawArrays(gl.TRIANGLES, 0, 12);
    }
    const fp = this.featureProgram;
    gl.useProgram(fp.p);
    gl.uniformMatrix4fv(fp.u.uView, false, off);
    gl.uniformMatrix4fv(fp.u.uProj, false, off);
    gl.uniform2f(fp.u.uViewport, 1, 1);
    gl.bindBuffer(gl.ARRAY_BUFFER, this.features.edges.buf);
    gl.bufferData(gl.ARRAY_BUFFER, new Float32Array(6), gl.STATIC_DRAW);
    gl.bindBuffer(gl.ARRAY_BUFFER, null);
    gl.bindVertexArray(this.features.edges.vao);
    for (const dot of [0, 1]) {
      gl.uniform1i(fp.u.uDot, dot);
      gl.drawArraysInstanced(gl.TRIANGLES, 0, 6, 1);
    }
    gl.bindVertexArray(null);
    gl.readPixels(0, 0, 1, 1, gl.RGBA, gl.UNSIGNED_BYTE, new Uint8Array(4));
  }

  /** Draws now. */
  render() {
    const gl = this.gl;
    this.frames++;
    this.drawnCount = 0;
    if (this.mesh && !this.uploaded) {
      this.uploadSurface(this.mesh);
      this.uploaded = true;
    }
    const cv = this.canvas;
    const st = this.state;
    const w = Math.max(1, st.width);
    const h = Math.max(1, st.height);
    if (cv.width !== w || cv.height !== h) {
      cv.width = w;
      cv.height = h;
    }
    gl.viewport(0, 0, w, h);
    gl.clearColor(BACKGROUND[0], BACKGROUND[1], BACKGROUND[2], 1);
    gl.clear(gl.COLOR_BUFFER_BIT | gl.DEPTH_BUFFER_BIT);
    this.drawnFeatureEdges = 0;
    this.drawnCorners = 0;
    if (!this.mesh) return;
    if (!this.featuresUploaded) {
      this.uploadFeatures(this.mesh);
      this.featuresUploaded = true;
    }

    const { view, proj } = cameraMatrices(st.camera, st.up, this.radius, w / h);
    const o = st;
    const hasTets = this.counts.tetrahedra > 0;
    const clip = o.clip ? (o.clipMode === 'behind' && hasTets ? 2 : 1) : 0;
    const slivers = o.slivers && hasTets && this.quality !== null;
    const colorBy = { patch: 0, subdomain: 1, quality: 2 }[o.colorBy] ?? 0;
    const plane = st.plane;

    gl.bindVertexArray(this.vao);
    gl.enable(gl.DEPTH_TEST);
    gl.disable(gl.CULL_FACE);

    const frame = { gl, view, proj, plane, clip, slivers, colorBy, o, w, h };
    drawTetrahedra(this, frame);
    drawSurface(this, frame);
    drawFeatures(this, frame);
  }

  /**
   * Draws now and counts the pixels that differ from the background (tests: the canvas is
   * not blank), and those of the feature edges' colour. Reads the drawing buffer in the same
   * task as the draw.
   * @returns {{ width: number, height: number, foreground: number, colors: number, featurePixels: number }}
   */
  sample() {
    this.render();
    const gl = this.gl;
    const w = gl.drawingBufferWidth;
    const h = gl.drawingBufferHeight;
    const px = new Uint8Array(4 * w * h);
    gl.readPixels(0, 0, w, h, gl.RGBA, gl.UNSIGNED_BYTE, px);
    const bg = BACKGROUND.map((x) => Math.round(x * 255));
    const fe = FEATURE_COLOR.map((x) => Math.round(x * 255));
    let fg = 0;
    let featurePixels = 0;
    const colors = new Set();
    for (let i = 0; i < px.length; i += 4) {
      if (Math.abs(px[i] - bg[0]) + Math.abs(px[i + 1] - bg[1]) + Math.abs(px[i + 2] - bg[2]) > 24) {
        fg++;
        if (colors.size < 4096) colors.add((px[i] >> 3) | ((px[i + 1] >> 3) << 5) | ((px[i + 2] >> 3) << 10));
      }
      // The patch palette never comes this close (its blue is at least half its red).
      if (Math.abs(px[i] - fe[0]) + Math.abs(px[i + 1] - fe[1]) + Math.abs(px[i + 2] - fe[2]) < 60) featurePixels++;
    }
    return { width: w, height: h, foreground: fg, colors: colors.size, featurePixels };
  }
}
