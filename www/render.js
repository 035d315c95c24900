// The WebGL2 renderer of the demo's viewer, run in a worker on an OffscreenCanvas
// (www/render-worker.js): the page's main thread never waits for the GPU. With a software
// renderer (SwiftShader, as in CI) and a software compositor, a frame of a large mesh takes
// long, and the thread that draws it waits for it; here that is this worker, so the page
// stays responsive (measured by tests/browser/demo.spec.mjs).
//
// Large meshes: the surface triangles are uploaded once as plain vertex attributes (three
// corners per triangle, in a spread order), which even a software renderer draws fast; the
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

import { cameraMatrices } from './camera.js';

/** The background colour (also what the tests compare pixels against). */
export const BACKGROUND = [0.122, 0.137, 0.169];

/** The colour ramp of the quality legend (style.css .legend-bar has the same stops). */
export const QUALITY_MAX_DEG = 70;
const QUALITY_STOPS = [
  [0.85, 0.1, 0.1],
  [0.95, 0.55, 0.1],
  [0.95, 0.9, 0.2],
  [0.35, 0.75, 0.35],
  [0.2, 0.45, 0.85],
];

/** The feature edges' colour (amber; tests count its pixels) and the corners' (near white). */
export const FEATURE_COLOR = [1.0, 0.76, 0.08];
const CORNER_COLOR = [0.97, 0.97, 0.95];
/** CSS pixels: the half width of a feature line, the radius of a corner dot, the depth lift. */
const FEATURE_HALF_WIDTH = 1.6;
const CORNER_RADIUS = 4;
const FEATURE_LIFT = 4;

const COMMON = `#version 300 es
precision highp float;
precision highp int;
precision highp sampler2D;
precision highp usampler2D;
precision highp isampler2D;
uniform mat4 uView;
uniform mat4 uProj;
uniform vec4 uPlane;   // keep dot(uPlane.xyz, p) <= uPlane.w
uniform int uClip;     // 0 no cut, 1 tetrahedra crossing the plane, 2 tetrahedra behind it
uniform int uW;        // width of every data texture
float side(vec3 p) { return dot(uPlane.xyz, p) - uPlane.w; }
`;

const PALETTE = `
vec3 hsl(float h, float s, float l) {
  vec3 k = mod(vec3(0.0, 8.0, 4.0) + h * 12.0, 12.0);
  float a = s * min(l, 1.0 - l);
  return l - a * clamp(min(k - 3.0, 9.0 - k), -1.0, 1.0);
}
vec3 palette(int id) {
  // Golden-ratio hues: neighbouring ids get distinct colours.
  float h = fract(0.13 + float(id) * 0.6180339887);
  return hsl(h, 0.55, 0.62);
}
`;

const VERTEX_COMMON = `${COMMON}
uniform sampler2D uPos;
uniform int uColorBy;  // 0 patch, 1 subdomain, 2 quality
out vec3 vBary;
out vec3 vModel;
flat out vec3 vNormal;
flat out vec3 vColor;
ivec2 texel(int i) { return ivec2(i % uW, i / uW); }
vec3 pos(uint i) { return texelFetch(uPos, texel(int(i)), 0).xyz; }
${PALETTE}
const vec3 Q0 = vec3(${QUALITY_STOPS[0].join(',')});
const vec3 Q1 = vec3(${QUALITY_STOPS[1].join(',')});
const vec3 Q2 = vec3(${QUALITY_STOPS[2].join(',')});
const vec3 Q3 = vec3(${QUALITY_STOPS[3].join(',')});
const vec3 Q4 = vec3(${QUALITY_STOPS[4].join(',')});
vec3 ramp(float deg) {
  float t = clamp(deg / ${QUALITY_MAX_DEG.toFixed(1)}, 0.0, 1.0) * 4.0;
  if (t < 1.0) return mix(Q0, Q1, t);
  if (t < 2.0) return mix(Q1, Q2, t - 1.0);
  if (t < 3.0) return mix(Q2, Q3, t - 2.0);
  return mix(Q3, Q4, t - 3.0);
}
void emit(vec3 p, vec3 a, vec3 b, vec3 c, int corner, vec3 color) {
  vec3 n = cross(b - a, c - a);
  float l = length(n);
  vNormal = l > 0.0 ? n / l : vec3(0.0, 0.0, 1.0);
  vBary = vec3(corner == 0, corner == 1, corner == 2);
  vColor = color;
  vModel = p;
  gl_Position = uProj * uView * vec4(p, 1.0);
}
void skip() { gl_Position = vec4(2.0, 2.0, 2.0, 1.0); }  // outside the clip volume: culled
`;

// The surface: three corners per triangle as attributes (position; patch and subdomain ids).
const SURFACE_VS = `${COMMON}
layout(location = 0) in vec3 aPos;
layout(location = 1) in ivec2 aIds;  // patch, the subdomain shown (first nonzero side)
uniform int uColorBy;
out vec3 vBary;
out vec3 vModel;
flat out vec3 vNormal;
flat out vec3 vColor;
${PALETTE}
void main() {
  int corner = gl_VertexID % 3;
  vBary = vec3(corner == 0, corner == 1, corner == 2);
  vColor = uColorBy == 0 ? palette(aIds.x) : uColorBy == 1 ? palette(aIds.y) : vec3(0.8, 0.81, 0.83);
  vNormal = vec3(0.0);  // from derivatives in the fragment shader
  vModel = aPos;
  gl_Position = uProj * uView * vec4(aPos, 1.0);
}
`;

const TETS_VS = `${VERTEX_COMMON}
uniform usampler2D uVis;   // the tetrahedra to draw (ids), chosen on the CPU
uniform usampler2D uTet;   // four vertex indices
uniform isampler2D uTLab;  // subdomain
uniform sampler2D uQual;   // minimum dihedral angle, degrees (negative: not known yet)
uniform int uSlivers;
uniform float uSliverDeg;
const ivec3 FACES[4] = ivec3[4](ivec3(1, 2, 3), ivec3(0, 3, 2), ivec3(0, 1, 3), ivec3(0, 2, 1));
void main() {
  int slot = gl_VertexID / 12;
  int r = gl_VertexID - 12 * slot;
  int t = int(texelFetch(uVis, texel(slot), 0).x);
  int f = r / 3;
  int corner = r - 3 * f;
  uvec4 v = texelFetch(uTet, texel(t), 0);
  vec3 p[4] = vec3[4](pos(v.x), pos(v.y), pos(v.z), pos(v.w));
  float q = texelFetch(uQual, texel(t), 0).x;
  bool sliver = uSlivers == 1 && q >= 0.0 && q < uSliverDeg;
  float d0 = side(p[0]), d1 = side(p[1]), d2 = side(p[2]), d3 = side(p[3]);
  float lo = min(min(d0, d1), min(d2, d3));
  float hi = max(max(d0, d1), max(d2, d3));
  bool keep = sliver || (uClip == 1 && lo <= 0.0 && hi >= 0.0) || (uClip == 2 && hi <= 0.0);
  if (!keep) { skip(); return; }
  vec3 color;
  if (sliver) color = vec3(1.0, 0.1, 0.9);
  else if (uColorBy == 2) color = q >= 0.0 ? ramp(q) : vec3(0.6);
  else color = palette(texelFetch(uTLab, texel(t), 0).x);
  ivec3 fi = FACES[f];
  vec3 a = p[fi.x], b = p[fi.y], c = p[fi.z];
  emit(corner == 0 ? a : corner == 1 ? b : c, a, b, c, corner, color);
}
`;

const FS = `${COMMON}
in vec3 vBary;
in vec3 vModel;
flat in vec3 vNormal;
flat in vec3 vColor;
uniform int uCutFragments;  // discard what is in front of the plane (the surface, cut modes 1 and 2)
uniform int uDerivNormal;   // the flat normal from screen-space derivatives (the surface)
uniform int uEdges;
uniform int uBackTint;
uniform float uAlpha;
out vec4 outColor;
void main() {
  if (uCutFragments == 1 && side(vModel) > 0.0) discard;
  vec3 mn = uDerivNormal == 1 ? cross(dFdx(vModel), dFdy(vModel)) : vNormal;
  vec3 n = normalize(mat3(uView) * (length(mn) > 0.0 ? mn : vec3(0.0, 0.0, 1.0)));
  vec3 viewPos = (uView * vec4(vModel, 1.0)).xyz;
  float ndv = abs(dot(n, normalize(-viewPos)));
  vec3 col = vColor;
  if (uBackTint == 1 && !gl_FrontFacing) col = col * 0.45 + vec3(0.05, 0.03, 0.0);
  vec3 lit = col * (0.3 + 0.7 * ndv) + vec3(0.1) * pow(ndv, 30.0);
  if (uEdges == 1) {
    vec3 w = fwidth(vBary);
    vec3 e = smoothstep(vec3(0.0), w * 1.3, vBary);
    // Fade the lines out on triangles a few pixels across, where they would be all there is.
    float strength = 1.0 - smoothstep(0.12, 0.35, max(w.x, max(w.y, w.z)));
    lit = mix(lit, mix(lit * 0.3, lit, min(e.x, min(e.y, e.z))), strength);
  }
  outColor = vec4(lit, uAlpha);
}
`;

// The feature edges and corners: one quad (two triangles) per instance.
const FEATURE_VS = `${COMMON}
layout(location = 0) in vec3 aA;  // one end of the edge (per instance)
layout(location = 1) in vec3 aB;  // the other end; a corner has aA == aB
uniform vec2 uViewport;           // the drawing buffer's size, pixels
uniform float uHalf;              // half width of a line, or radius of a dot, pixels
uniform float uLift;              // the share of its distance to the eye the overlay moves toward it
uniform int uDot;                 // 1: corners, a square around aA
out vec2 vQuad;                   // (along or x, across or y), in [-1, 1]
out vec3 vModel;
void main() {
  // Two triangles over the quad's corners (t, s): (0,-1) (1,-1) (1,1) (0,-1) (1,1) (0,1).
  int c = gl_VertexID;
  float t = (c == 1 || c == 2 || c == 4) ? 1.0 : 0.0;
  float s = (c == 2 || c == 4 || c == 5) ? 1.0 : -1.0;
  // Toward the eye along the ray through the point: the same pixel, nearer.
  vec4 va = uView * vec4(aA, 1.0);
  vec4 vb = uView * vec4(aB, 1.0);
  va.xyz *= 1.0 - uLift;
  vb.xyz *= 1.0 - uLift;
  vec4 pa = uProj * va;
  vec4 pb = uProj * vb;
  if (pa.w <= 1e-6 || pb.w <= 1e-6) { gl_Position = vec4(2.0, 2.0, 2.0, 1.0); return; }
  vec4 p = t == 0.0 ? pa : pb;
  vec2 off;
  if (uDot == 1) {
    off = vec2(2.0 * t - 1.0, s);
  } else {
    vec2 d = (pb.xy / pb.w - pa.xy / pa.w) * uViewport;
    float l = length(d);
    d = l > 1e-6 ? d / l : vec2(1.0, 0.0);
    // Across the edge, and past both ends by the half width: a curve's edges join.
    off = vec2(-d.y, d.x) * s + d * (2.0 * t - 1.0);
  }
  vQuad = vec2(2.0 * t - 1.0, s);
  vModel = t == 0.0 ? aA : aB;
  p.xy += off * (2.0 * uHalf / uViewport) * p.w;
  gl_Position = p;
}
`;

const FEATURE_FS = `${COMMON}
in vec2 vQuad;
in vec3 vModel;
uniform int uDot;
uniform vec3 uColor;
out vec4 outColor;
void main() {
  float r = uDot == 1 ? length(vQuad) : abs(vQuad.y);
  if (r > 1.0) discard;
  // A dark rim keeps the line readable on every patch colour.
  vec3 col = mix(uColor, uColor * 0.2, smoothstep(0.55, 0.9, r));
  // In front of the cut plane (the part cut away): faded.
  outColor = vec4(col, uClip != 0 && side(vModel) > 0.0 ? 0.4 : 1.0);
}
`;

// ---- GL helpers ----------------------------------------------------------------------------

function compile(gl, type, src) {
  const s = gl.createShader(type);
  gl.shaderSource(s, src);
  gl.compileShader(s);
  if (!gl.getShaderParameter(s, gl.COMPILE_STATUS)) {
    throw new Error(`viewer: shader does not compile: ${gl.getShaderInfoLog(s)}`);
  }
  return s;
}

function program(gl, vs, fs) {
  const p = gl.createProgram();
  gl.attachShader(p, compile(gl, gl.VERTEX_SHADER, vs));
  gl.attachShader(p, compile(gl, gl.FRAGMENT_SHADER, fs));
  gl.linkProgram(p);
  if (!gl.getProgramParameter(p, gl.LINK_STATUS)) throw new Error(`viewer: program does not link: ${gl.getProgramInfoLog(p)}`);
  const uniforms = {};
  const n = gl.getProgramParameter(p, gl.ACTIVE_UNIFORMS);
  for (let i = 0; i < n; i++) {
    const name = gl.getActiveUniform(p, i).name.replace(/\[0\]$/, '');
    uniforms[name] = gl.getUniformLocation(p, name);
  }
  return { p, u: uniforms };
}

/**
 * Uploads `count` items of `comps` components from `data` into a texture of width `width`:
 * full rows in one call, the last partial row in another, so that nothing is copied.
 */
function uploadTexture(gl, old, internal, format, type, comps, data, count, width) {
  if (old) gl.deleteTexture(old);
  const tex = gl.createTexture();
  const rows = Math.max(1, Math.ceil(count / width));
  gl.bindTexture(gl.TEXTURE_2D, tex);
  gl.texParameteri(gl.TEXTURE_2D, gl.TEXTURE_MIN_FILTER, gl.NEAREST);
  gl.texParameteri(gl.TEXTURE_2D, gl.TEXTURE_MAG_FILTER, gl.NEAREST);
  gl.texParameteri(gl.TEXTURE_2D, gl.TEXTURE_WRAP_S, gl.CLAMP_TO_EDGE);
  gl.texParameteri(gl.TEXTURE_2D, gl.TEXTURE_WRAP_T, gl.CLAMP_TO_EDGE);
  gl.texStorage2D(gl.TEXTURE_2D, 1, internal, width, rows);
  const full = Math.floor(count / width);
  if (full > 0) gl.texSubImage2D(gl.TEXTURE_2D, 0, 0, 0, width, full, format, type, data.subarray(0, full * width * comps));
  const rest = count - full * width;
  if (rest > 0) gl.texSubImage2D(gl.TEXTURE_2D, 0, 0, full, rest, 1, format, type, data.subarray(full * width * comps, count * comps));
  return tex;
}

/**
 * Whether WebGL runs on a software renderer (SwiftShader, llvmpipe: no GPU, or a GPU that the
 * browser blocks). There, each frame is costly: the renderer draws without multisampling,
 * which makes a frame about 4x cheaper.
 */
function softwareRenderer() {
  try {
    const g = new OffscreenCanvas(1, 1).getContext('webgl2');
    if (!g) return false;
    const ext = g.getExtension('WEBGL_debug_renderer_info');
    const name = String(g.getParameter(ext ? ext.UNMASKED_RENDERER_WEBGL : g.RENDERER));
    g.getExtension('WEBGL_lose_context')?.loseContext();
    return /swiftshader|llvmpipe|softpipe|software/i.test(name);
  } catch {
    return false;
  }
}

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

    const common = (pr) => {
      gl.useProgram(pr.p);
      gl.uniformMatrix4fv(pr.u.uView, false, view);
      gl.uniformMatrix4fv(pr.u.uProj, false, proj);
      gl.uniform4fv(pr.u.uPlane, plane);
      gl.uniform1i(pr.u.uClip, clip);
      gl.uniform1i(pr.u.uW, this.width);
      gl.uniform1i(pr.u.uColorBy, colorBy);
      gl.uniform1i(pr.u.uEdges, o.edges ? 1 : 0);
      gl.activeTexture(gl.TEXTURE0);
      gl.bindTexture(gl.TEXTURE_2D, this.tex.pos);
      gl.uniform1i(pr.u.uPos, 0);
    };
    const bind = (pr, unit, name, tex) => {
      gl.activeTexture(gl.TEXTURE0 + unit);
      gl.bindTexture(gl.TEXTURE_2D, tex);
      gl.uniform1i(pr.u[name], unit);
    };

    // Tetrahedra first (opaque), pushed back a little so that the boundary triangles they
    // share win the depth test.
    if (hasTets && (clip !== 0 || slivers)) {
      if (!this.volumeUploaded) {
        this.uploadVolume(this.mesh);
        this.volumeUploaded = true;
      }
      // Before binding: the selection's upload binds a texture to the active unit.
      const drawn = this.selectTetrahedra(clip, slivers);
      const pr = this.tetProgram;
      common(pr);
      bind(pr, 4, 'uVis', this.tex.vis);
      bind(pr, 1, 'uTet', this.tex.tet);
      bind(pr, 2, 'uTLab', this.tex.tlab);
      bind(pr, 3, 'uQual', this.tex.qual);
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

    gl.bindVertexArray(null);
    if (this.counts.triangles > 0) {
      const pr = this.surfaceProgram;
      gl.useProgram(pr.p);
      gl.uniformMatrix4fv(pr.u.uView, false, view);
      gl.uniformMatrix4fv(pr.u.uProj, false, proj);
      gl.uniform4fv(pr.u.uPlane, plane);
      gl.uniform1i(pr.u.uClip, clip);
      gl.uniform1i(pr.u.uColorBy, colorBy);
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
      gl.bindVertexArray(this.surface.vao);
      this.drawnCount = this.counts.triangles;
      gl.drawArrays(gl.TRIANGLES, 0, 3 * this.drawnCount);
      gl.bindVertexArray(null);
      gl.disable(gl.CULL_FACE);
      gl.disable(gl.BLEND);
      gl.depthMask(true);
    }

    const fc = this.featureCount;
    if (o.featureEdges && fc.edges + fc.corners > 0) {
      const pr = this.featureProgram;
      const dpr = st.dpr || 1;
      gl.useProgram(pr.p);
      gl.uniformMatrix4fv(pr.u.uView, false, view);
      gl.uniformMatrix4fv(pr.u.uProj, false, proj);
      gl.uniform4fv(pr.u.uPlane, plane);
      gl.uniform1i(pr.u.uClip, clip);
      gl.uniform2f(pr.u.uViewport, w, h);
      // A pixel at distance z from the eye is 2 z tan(fov / 2) / h across.
      gl.uniform1f(pr.u.uLift, (FEATURE_LIFT * dpr * 2 * Math.tan(st.camera.fov / 2)) / h);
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
      draw(this.features.edges, 0, FEATURE_HALF_WIDTH, FEATURE_COLOR, fc.edges);
      draw(this.features.corners, 1, CORNER_RADIUS, CORNER_COLOR, fc.corners);
      gl.bindVertexArray(null);
      gl.disable(gl.BLEND);
      gl.depthMask(true);
      this.drawnFeatureEdges = fc.edges;
      this.drawnCorners = fc.corners;
    }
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
  selectTetrahedra(clip, slivers) {
    const o = this.state;
    const plane = o.plane;
    const key = [clip, slivers, o.sliverDeg, ...plane].join();
    if (this.selection && this.selection.mesh === this.mesh && this.selection.quality === this.quality && this.selection.key === key) {
      return this.selection.count;
    }
    const { positions: p, tetrahedra: t } = this.mesh;
    const nk = t.length >> 2;
    const nv = p.length / 3;
    const a = o.clipAxis;
    const sign = plane[a];
    const shift = this.center[a];
    // Per vertex: bit 0 when d <= 0, bit 1 when d >= 0 (d the signed distance to the plane).
    const side = new Uint8Array(nv);
    if (clip !== 0) {
      for (let i = 0; i < nv; i++) {
        const d = sign * (p[3 * i + a] - shift) - plane[3];
        side[i] = (d <= 0 ? 1 : 0) | (d >= 0 ? 2 : 0);
      }
    }
    const q = slivers ? this.quality : null;
    const thr = o.sliverDeg;
    const out = this.selection && this.selection.out.length >= nk ? this.selection.out : new Uint32Array(nk);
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
    const gl = this.gl;
    this.tex.vis = uploadTexture(gl, this.tex.vis, gl.R32UI, gl.RED_INTEGER, gl.UNSIGNED_INT, 1, out, n, this.width);
    this.selection = { mesh: this.mesh, quality: this.quality, key, count: n, out };
    return n;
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
