// Renderer-ready surface geometry from a mesh's triangles: Float32 positions of the vertices
// the triangles use, a Uint32 index, triangles sorted into contiguous groups (per patch or per
// pair of subdomains, for three.js `geometry.addGroup`), and optional normals split at patch
// boundaries. No renderer dependency. See docs/js.md, "Surface geometry".

import { optionError } from './errors.js';

const SURFACE_KEYS = ['subdomain', 'groupBy', 'normals', 'compact'];

/**
 * The surface of `mesh` (a MeshResult or a snapshot) as indexed triangle geometry.
 *
 * Winding: every output triangle is counter-clockwise seen from the side its normal points to
 * (normal = (b - a) x (c - a)): out of the domain on the outer boundary, out of the smaller
 * subdomain on an interface, out of `subdomain` when one is given. Three.js's default front
 * faces are counter-clockwise, so the outside is the front.
 *
 * @param {{ positions: Float64Array, triangles: Uint32Array, triangleSubdomains: Int32Array,
 *   triangleLabels: Int32Array }} mesh
 * @param {{ subdomain?: number, groupBy?: 'patch' | 'subdomains', normals?: boolean,
 *   compact?: boolean }} [options]
 * @returns {{ positions: Float32Array, indices: Uint32Array, normals?: Float32Array,
 *   groups: { start: number, count: number, materialIndex: number, patch?: number,
 *   subdomains?: [number, number] }[], vertexIds: Uint32Array, triangleIds: Uint32Array }}
 */
export function surfaceGeometry(mesh, options = {}) {
  const { subdomain, groupBy, normals, compact } = surfaceOptions(options);
  const P = mesh.positions;
  const T = mesh.triangles;
  const S = mesh.triangleSubdomains;
  const L = mesh.triangleLabels;
  const { keep, flip, kept } = keptTriangles(S, T.length / 3, subdomain);
  const { groups, triangleIds } = groupTriangles(S, L, keep, flip, kept, groupBy);
  const { indices, vertexIds } = indexVertices(P.length / 3, T, L, flip, triangleIds, compact, normals);
  const n = vertexIds.length;
  const positions = new Float32Array(3 * n);
  for (let i = 0; i < n; i++) {
    const v = vertexIds[i];
    positions[3 * i] = P[3 * v];
    positions[3 * i + 1] = P[3 * v + 1];
    positions[3 * i + 2] = P[3 * v + 2];
  }
  const out = { positions, indices, groups, vertexIds, triangleIds };
  if (normals) out.normals = vertexNormals(P, indices, vertexIds);
  return out;
}

/** surface()'s options, checked, with their defaults. */
function surfaceOptions(options) {
  if (options === null || typeof options !== 'object') throw optionError('surface(options): options must be an object');
  for (const k of Object.keys(options)) {
    if (!SURFACE_KEYS.includes(k)) throw optionError(`unknown key ${k} in surface()'s options (known: ${SURFACE_KEYS.join(', ')})`);
  }
  const { subdomain, groupBy = 'patch', normals = false, compact = true } = options;
  if (subdomain !== undefined && !Number.isInteger(subdomain)) {
    throw optionError(`surface(): subdomain must be an integer label, got ${String(subdomain)}`);
  }
  if (groupBy !== 'patch' && groupBy !== 'subdomains') {
    throw optionError(`surface(): groupBy must be 'patch' or 'subdomains', got ${String(groupBy)}`);
  }
  if (typeof normals !== 'boolean' || typeof compact !== 'boolean') {
    throw optionError('surface(): normals and compact must be true or false');
  }
  if (normals && !compact) {
    throw optionError('surface(): normals are split at patch boundaries, which needs compact positions: leave compact out');
  }
  return { subdomain, groupBy, normals, compact };
}

/** 1. The triangles kept (all, or those on `subdomain`), and which are flipped (oriented out of `subdomain`). */
function keptTriangles(S, nt, subdomain) {
  let kept = 0;
  const flip = new Uint8Array(nt);
  const keep = new Uint8Array(nt);
  for (let t = 0; t < nt; t++) {
    if (subdomain === undefined) {
      keep[t] = 1;
    } else if (S[2 * t] === subdomain) {
      keep[t] = 1;
    } else if (S[2 * t + 1] === subdomain) {
      keep[t] = 1;
      flip[t] = 1;
    }
    kept += keep[t];
  }
  return { keep, flip, kept };
}

/**
 * 2-3. The kept triangles sorted into groups (patch ids, or (this side, other side) pairs, in
 * increasing order) by a stable counting sort: the groups and the triangles in group order.
 */
function groupTriangles(S, L, keep, flip, kept, groupBy) {
  const nt = keep.length;
  // 2. Group keys, sorted: patch ids, or (this side, other side) pairs.
  const sideA = (t) => (flip[t] ? S[2 * t + 1] : S[2 * t]);
  const sideB = (t) => (flip[t] ? S[2 * t] : S[2 * t + 1]);
  // Numeric maps (patch -> group, or side -> other side -> group): no strings per triangle.
  const keyIndex = new Map();
  const keys = [];
  const groupKey = (t) => {
    if (groupBy === 'patch') {
      let g = keyIndex.get(L[t]);
      if (g === undefined) {
        g = keys.length;
        keyIndex.set(L[t], g);
        keys.push({ patch: L[t] });
      }
      return g;
    }
    const a = sideA(t);
    const b = sideB(t);
    let inner = keyIndex.get(a);
    if (inner === undefined) keyIndex.set(a, (inner = new Map()));
    let g = inner.get(b);
    if (g === undefined) {
      g = keys.length;
      inner.set(b, g);
      keys.push({ subdomains: [a, b] });
    }
    return g;
  };
  const groupOf = new Int32Array(nt);
  for (let t = 0; t < nt; t++) if (keep[t]) groupOf[t] = groupKey(t);
  const order = keys.map((_, i) => i);
  const cmp =
    groupBy === 'patch'
      ? (a, b) => keys[a].patch - keys[b].patch
      : (a, b) => keys[a].subdomains[0] - keys[b].subdomains[0] || keys[a].subdomains[1] - keys[b].subdomains[1];
  order.sort(cmp);
  const rank = new Int32Array(keys.length);
  order.forEach((g, r) => {
    rank[g] = r;
  });
  const counts = new Uint32Array(keys.length);
  for (let t = 0; t < nt; t++) {
    if (!keep[t]) continue;
    const g = rank[groupOf[t]];
    groupOf[t] = g;
    counts[g]++;
  }

  // 3. A stable counting sort of the triangles by group.
  const starts = new Uint32Array(keys.length);
  for (let g = 1; g < keys.length; g++) starts[g] = starts[g - 1] + counts[g - 1];
  const groups = order.map((k, g) => ({ start: 3 * starts[g], count: 3 * counts[g], materialIndex: g, ...keys[k] }));
  const triangleIds = new Uint32Array(kept);
  const fill = starts.slice();
  for (let t = 0; t < nt; t++) if (keep[t]) triangleIds[fill[groupOf[t]]++] = t;

  return { groups, triangleIds };
}

/**
 * 4. The index of the kept triangles (in group order, flipped ones reversed) and the mesh
 * vertex of each output vertex: in order of first use (`compact`), with normals one copy per
 * patch a vertex is on; all of the mesh's vertices otherwise.
 */
function indexVertices(nv, T, L, flip, triangleIds, compact, normals) {
  const kept = triangleIds.length;
  const indices = new Uint32Array(3 * kept);
  let vertexIds;
  if (!compact) {
    for (let k = 0; k < kept; k++) {
      const t = triangleIds[k];
      const f = flip[t];
      indices[3 * k] = T[3 * t];
      indices[3 * k + 1] = T[3 * t + (f ? 2 : 1)];
      indices[3 * k + 2] = T[3 * t + (f ? 1 : 2)];
    }
    vertexIds = new Uint32Array(nv);
    for (let i = 0; i < nv; i++) vertexIds[i] = i;
  } else {
    const first = new Int32Array(nv).fill(-1);
    const next = []; // next copy of the same vertex (split by patch), -1 at the end
    const copyPatch = [];
    const ids = [];
    for (let k = 0; k < kept; k++) {
      const t = triangleIds[k];
      const f = flip[t];
      const patch = L[t];
      for (let j = 0; j < 3; j++) {
        const v = T[3 * t + (j === 0 ? 0 : f ? 3 - j : j)];
        let id = first[v];
        if (normals) {
          let last = -1;
          while (id >= 0 && copyPatch[id] !== patch) {
            last = id;
            id = next[id];
          }
          if (id < 0) {
            id = ids.length;
            ids.push(v);
            copyPatch.push(patch);
            next.push(-1);
            if (last < 0) first[v] = id;
            else next[last] = id;
          }
        } else if (id < 0) {
          id = first[v] = ids.length;
          ids.push(v);
        }
        indices[3 * k + j] = id;
      }
    }
    vertexIds = Uint32Array.from(ids);
  }
  return { indices, vertexIds };
}

/** 5. Normals: area-weighted face normals (in double precision) summed per vertex copy. */
function vertexNormals(P, indices, vertexIds) {
  const n = vertexIds.length;
  const kept = indices.length / 3;
  const acc = new Float64Array(3 * n);
  for (let k = 0; k < kept; k++) {
    const a = vertexIds[indices[3 * k]];
    const b = vertexIds[indices[3 * k + 1]];
    const c = vertexIds[indices[3 * k + 2]];
    const ux = P[3 * b] - P[3 * a], uy = P[3 * b + 1] - P[3 * a + 1], uz = P[3 * b + 2] - P[3 * a + 2];
    const vx = P[3 * c] - P[3 * a], vy = P[3 * c + 1] - P[3 * a + 1], vz = P[3 * c + 2] - P[3 * a + 2];
    const nx = uy * vz - uz * vy, ny = uz * vx - ux * vz, nz = ux * vy - uy * vx;
    for (let j = 0; j < 3; j++) {
      const i = indices[3 * k + j];
      acc[3 * i] += nx;
      acc[3 * i + 1] += ny;
      acc[3 * i + 2] += nz;
    }
  }
  const nrm = new Float32Array(3 * n);
  for (let i = 0; i < n; i++) {
    const x = acc[3 * i], y = acc[3 * i + 1], z = acc[3 * i + 2];
    const l = Math.hypot(x, y, z);
    if (l > 0) {
      nrm[3 * i] = x / l;
      nrm[3 * i + 1] = y / l;
      nrm[3 * i + 2] = z / l;
    }
  }
  return nrm;
}
