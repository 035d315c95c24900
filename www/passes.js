// The drawing passes of a frame of the demo's renderer (www/render.js), in order: the
// tetrahedra that the cut or the slivers show (opaque, by vertex pulling from textures), the
// surface triangles (a ghost with slivers highlighted), the feature edges and corners over
// everything. `r` is the Renderer; `f` the frame: `{ gl, view, proj, plane, clip, slivers,
// colorBy, o (the view state), w, h }`.

import { CORNER_COLOR, CORNER_RADIUS, FEATURE_COLOR, FEATURE_HALF_WIDTH, FEATURE_LIFT } from './shaders.js';
import { uploadTexture } from './gl.js';

/** The uniforms every program shares, and the positions texture on unit 0. */
function useCommon(r, f, pr) {
  const gl = f.gl;
  gl.useProgram(pr.p);
  gl.uniformMatrix4fv(pr.u.uView, false, f.view);
  gl.uniformMatrix4fv(pr.u.uProj, false, f.proj);
  gl.uniform4fv(pr.u.uPlane, f.plane);
  gl.uniform1i(pr.u.uClip, f.clip);
  gl.uniform1i(pr.u.uW, r.width);
  gl.uniform1i(pr.u.uColorBy, f.colorBy);
  gl.uniform1i(pr.u.uEdges, f.o.edges ? 1 : 0);
  gl.activeTexture(gl.TEXTURE0);
  gl.bindTexture(gl.TEXTURE_2D, r.tex.pos);
  gl.uniform1i(pr.u.uPos, 0);
}

function bindTexture(gl, pr, unit, name, tex) {
  gl.activeTexture(gl.TEXTURE0 + unit);
  gl.bindTexture(gl.TEXTURE_2D, tex);
  gl.uniform1i(pr.u[name], unit);
}

/**
 * Tetrahedra first (opaque), pushed back a little so that the boundary triangles they share
 * win the depth test: those the cut shows, and the slivers when highlighted.
 */
export function drawTetrahedra(r, f) {
  const { gl, clip, slivers, o } = f;
  if (!(r.counts.tetrahedra > 0 && (clip !== 0 || slivers))) return;
  if (!r.volumeUploaded) {
    r.uploadVolume(r.mesh);
    r.volumeUploaded = true;
  }
  // Before binding: the selection's upload binds a texture to the active unit.
  const drawn = selectTetrahedra(r, clip, slivers);
  const pr = r.tetProgram;
  useCommon(r, f, pr);
  bindTexture(gl, pr, 4, 'uVis', r.tex.vis);
  bindTexture(gl, pr, 1, 'uTet', r.tex.tet);
  bindTexture(gl, pr, 2, 'uTLab', r.tex.tlab);
  bindTexture(gl, pr, 3, 'uQual', r.tex.qual);
  gl.uniform1i(pr.u.uSlivers, slivers ? 1 : 0);
  gl.uniform1f(pr.u.uSliverDeg, o.sliverDeg);
  gl.uniform1i(pr.u.uCutFragments, 0);
  gl.uniform1i(pr.u.uDerivNormal, 0);
  gl.uniform1i(pr.u.uBackTint, 0);
  gl.uniform1f(pr.u.uAlpha, 1);
  gl.enable(gl.POLYGON_OFFSET_FILL);
  gl.polygonOffset(1, 1);
  gl.disable(gl.BLEND);
  gl.depthMask(true);
  if (drawn > 0) gl.drawArrays(gl.TRIANGLES, 0, 12 * drawn);
  gl.disable(gl.POLYGON_OFFSET_FILL);
}

/** The surface triangles, all of them: cut at the plane, a ghost with slivers highlighted. */
export function drawSurface(r, f) {
  const { gl, clip, slivers, o } = f;
  gl.bindVertexArray(null);
  if (r.counts.triangles === 0) return;
  const pr = r.surfaceProgram;
  gl.useProgram(pr.p);
  gl.uniformMatrix4fv(pr.u.uView, false, f.view);
  gl.uniformMatrix4fv(pr.u.uProj, false, f.proj);
  gl.uniform4fv(pr.u.uPlane, f.plane);
  gl.uniform1i(pr.u.uClip, clip);
  gl.uniform1i(pr.u.uColorBy, f.colorBy);
  gl.uniform1i(pr.u.uEdges, o.edges ? 1 : 0);
  gl.uniform1i(pr.u.uDerivNormal, 1);
  // Both cut modes cut the surface at the plane.
  gl.uniform1i(pr.u.uCutFragments, clip !== 0 ? 1 : 0);
  gl.uniform1i(pr.u.uBackTint, 1);
  // With slivers highlighted, a ghost of the surface shows them inside.
  const ghost = slivers;
  gl.uniform1f(pr.u.uAlpha, ghost ? 0.28 : 1);
  if (ghost) {
    gl.enable(gl.BLEND);
    gl.blendFunc(gl.SRC_ALPHA, gl.ONE_MINUS_SRC_ALPHA);
    gl.depthMask(false);
  }
  // Without a cut only the outside shows: back faces (inside-out or interfaces) are culled.
  if (clip === 0) gl.enable(gl.CULL_FACE);
  gl.bindVertexArray(r.surface.vao);
  r.drawnCount = r.counts.triangles;
  gl.drawArrays(gl.TRIANGLES, 0, 3 * r.drawnCount);
  gl.bindVertexArray(null);
  gl.disable(gl.CULL_FACE);
  gl.disable(gl.BLEND);
  gl.depthMask(true);
}

/** The feature edges (amber quads) and corners (dots), last, over everything. */
export function drawFeatures(r, f) {
  const { gl, o, w, h } = f;
  const fc = r.featureCount;
  if (!(o.featureEdges && fc.edges + fc.corners > 0)) return;
  const pr = r.featureProgram;
  const dpr = o.dpr || 1;
  gl.useProgram(pr.p);
  gl.uniformMatrix4fv(pr.u.uView, false, f.view);
  gl.uniformMatrix4fv(pr.u.uProj, false, f.proj);
  gl.uniform4fv(pr.u.uPlane, f.plane);
  gl.uniform1i(pr.u.uClip, f.clip);
  gl.uniform2f(pr.u.uViewport, w, h);
  // A pixel at distance z from the eye is 2 z tan(fov / 2) / h across.
  gl.uniform1f(pr.u.uLift, (FEATURE_LIFT * dpr * 2 * Math.tan(o.camera.fov / 2)) / h);
  gl.enable(gl.BLEND);
  gl.blendFunc(gl.SRC_ALPHA, gl.ONE_MINUS_SRC_ALPHA);
  gl.depthMask(false);
  const draw = (buffers, dot, half, color, count) => {
    if (count === 0) return;
    gl.uniform1i(pr.u.uDot, dot);
    gl.uniform1f(pr.u.uHalf, half * dpr);
    gl.uniform3fv(pr.u.uColor, color);
    gl.bindVertexArray(buffers.vao);
    gl.drawArraysInstanced(gl.TRIANGLES, 0, 6, count);
  };
  draw(r.features.edges, 0, FEATURE_HALF_WIDTH, FEATURE_COLOR, fc.edges);
  draw(r.features.corners, 1, CORNER_RADIUS, CORNER_COLOR, fc.corners);
  gl.bindVertexArray(null);
  gl.disable(gl.BLEND);
  gl.depthMask(true);
  r.drawnFeatureEdges = fc.edges;
  r.drawnCorners = fc.corners;
}

/**
 * The tetrahedra worth drawing, as a list of ids in a texture (rebuilt only when the cut,
 * the sliver threshold or the mesh changed), so that the GPU's work follows what is
 * visible rather than the mesh's size:
 * - cut mode 1: the tetrahedra crossing the plane;
 * - cut mode 2: the tetrahedra behind the plane that share a vertex with one crossing it
 *   (a kept tetrahedron is visible only through a face shared with a crossing one, or on
 *   the boundary, which the surface covers);
 * - with slivers highlighted, every sliver.
 * The vertex shader makes the exact per-tetrahedron decision; this list is a superset.
 * @returns {number} how many
 */
export function selectTetrahedra(r, clip, slivers) {
  const o = r.state;
  const plane = o.plane;
  const key = [clip, slivers, o.sliverDeg, ...plane].join();
  if (r.selection && r.selection.mesh === r.mesh && r.selection.quality === r.quality && r.selection.key === key) {
    return r.selection.count;
  }
  const { positions: p, tetrahedra: t } = r.mesh;
  const nk = t.length >> 2;
  const nv = p.length / 3;
  const a = o.clipAxis;
  const sign = plane[a];
  const shift = r.center[a];
  // Per vertex: bit 0 when d <= 0, bit 1 when d >= 0 (d the signed distance to the plane).
  const side = new Uint8Array(nv);
  if (clip !== 0) {
    for (let i = 0; i < nv; i++) {
      const d = sign * (p[3 * i + a] - shift) - plane[3];
      side[i] = (d <= 0 ? 1 : 0) | (d >= 0 ? 2 : 0);
    }
  }
  const q = slivers ? r.quality : null;
  const thr = o.sliverDeg;
  const out = r.selection && r.selection.out.length >= nk ? r.selection.out : new Uint32Array(nk);
  let n = 0;
  if (clip === 2) {
    const near = new Uint8Array(nv);
    for (let k = 0; k < 4 * nk; k += 4) {
      if ((side[t[k]] | side[t[k + 1]] | side[t[k + 2]] | side[t[k + 3]]) === 3) {
        near[t[k]] = near[t[k + 1]] = near[t[k + 2]] = near[t[k + 3]] = 1;
      }
    }
    for (let k = 0; k < nk; k++) {
      const i0 = t[4 * k], i1 = t[4 * k + 1], i2 = t[4 * k + 2], i3 = t[4 * k + 3];
      const kept = side[i0] & side[i1] & side[i2] & side[i3] & 1 && (near[i0] | near[i1] | near[i2] | near[i3]);
      if (kept || (q !== null && q[k] < thr)) out[n++] = k;
    }
  } else {
    for (let k = 0; k < nk; k++) {
      const crossing = clip === 1 && (side[t[4 * k]] | side[t[4 * k + 1]] | side[t[4 * k + 2]] | side[t[4 * k + 3]]) === 3;
      if (crossing || (q !== null && q[k] < thr)) out[n++] = k;
    }
  }
  const gl = r.gl;
  r.tex.vis = uploadTexture(gl, r.tex.vis, gl.R32UI, gl.RED_INTEGER, gl.UNSIGNED_INT, 1, out, n, r.width);
  r.selection = { mesh: r.mesh, quality: r.quality, key, count: n, out };
  return n;
}
