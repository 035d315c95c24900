// The demo viewer's GLSL (WebGL2) shaders and the colours and sizes they draw with (www/render.js
// compiles them): the surface (flat normals from screen-space derivatives, edge overlay from
// barycentric coordinates), the tetrahedra pulled from textures by `gl_VertexID` (a face and
// its corner per vertex; each tetrahedron decides in the vertex shader whether it is drawn),
// and the feature edges and corners (quads widened in screen space).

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
export const CORNER_COLOR = [0.97, 0.97, 0.95];
/** CSS pixels: the half width of a feature line, the radius of a corner dot, the depth lift. */
export const FEATURE_HALF_WIDTH = 1.6;
export const CORNER_RADIUS = 4;
export const FEATURE_LIFT = 4;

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
export const SURFACE_VS = `${COMMON}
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

export const TETS_VS = `${VERTEX_COMMON}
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

export const FS = `${COMMON}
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
export const FEATURE_VS = `${COMMON}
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

export const FEATURE_FS = `${COMMON}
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
