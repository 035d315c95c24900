// The result of a run: typed arrays with documented strides, statistics, and file writers.
//
// The writers are the library's own (src/io/), called through the binding's stateless
// `meshFile(arrays, format, binary)` in this thread's wasm instance: one implementation per
// format, natively and here. The arrays a format needs are copied into wasm memory for the
// call; the file comes back in 64 KiB chunks, joined here into one Uint8Array.

import { loadedBinding } from './wasm.js';
import { surfaceGeometry } from './surface.js';

/** The names of the result's typed arrays, in the order the worker transfers them. */
export const ARRAY_KEYS = [
  'positions',
  'vertexDimensions',
  'tetrahedra',
  'tetrahedronLabels',
  'triangles',
  'triangleSubdomains',
  'triangleLabels',
  'featureEdges',
  'edgeLabels',
  'edgeNodes',
  'tetrahedra10',
  'triangles6',
  'lines3',
];

/** The names of a snapshot's typed arrays (a partial mesh during a run: js/run.js). */
export const SNAPSHOT_ARRAY_KEYS = ['positions', 'tetrahedra', 'tetrahedronLabels', 'triangles', 'triangleSubdomains', 'triangleLabels'];

/** The file of `m` in `format` (see meshFile in src/wasm/mod.rs) as one Uint8Array. */
function writeFile(m, format, binary = false) {
  const chunks = loadedBinding().meshFile(m, format, binary);
  let n = 0;
  for (const c of chunks) n += c.length;
  if (chunks.length === 1) return chunks[0];
  const out = new Uint8Array(n);
  let at = 0;
  for (const c of chunks) {
    out.set(c, at);
    at += c.length;
  }
  return out;
}

/**
 * A mesh: plain typed arrays (own properties, so that the object structured-clones) and
 * writers that run on them in the calling thread (its wasm instance, loaded before a result
 * is handed out).
 */
export class MeshResult {
  /**
   * @param {{ positions: Float64Array, vertexDimensions: Uint8Array, tetrahedra: Uint32Array,
   *   tetrahedronLabels: Int32Array, triangles: Uint32Array, triangleSubdomains: Int32Array,
   *   triangleLabels: Int32Array, featureEdges: Uint32Array, edgeLabels: Int32Array,
   *   order?: 1 | 2, edgeNodes?: Float64Array, tetrahedra10?: Uint32Array,
   *   triangles6?: Uint32Array, lines3?: Uint32Array, stats: object, warnings: string[] }} data
   */
  constructor(data) {
    /** Vertex coordinates, stride 3. */
    this.positions = data.positions;
    /** Per vertex: 0 on a corner, 1 on a feature curve, 2 on the surface, 3 inside a subdomain. */
    this.vertexDimensions = data.vertexDimensions;
    /** Vertex indices, stride 4 (positively oriented). */
    this.tetrahedra = data.tetrahedra;
    /** One subdomain label per tetrahedron. */
    this.tetrahedronLabels = data.tetrahedronLabels;
    /** Boundary and interface triangles, vertex indices, stride 3. */
    this.triangles = data.triangles;
    /** The subdomains on the two sides of each triangle, stride 2. */
    this.triangleSubdomains = data.triangleSubdomains;
    /** One patch id per triangle. */
    this.triangleLabels = data.triangleLabels;
    /** Edges of the protected sharp features (creases, polylines), vertex indices, stride 2. */
    this.featureEdges = data.featureEdges ?? new Uint32Array(0);
    /** One polyline id (1, 2, ...) per feature edge. */
    this.edgeLabels = data.edgeLabels ?? new Int32Array(0);
    /** The element order: 2 for a run with `order: 2` that completed, else 1. */
    this.order = data.order ?? 1;
    /** Order 2: the edge nodes, stride 3, numbered after the vertices (node `V + k`). */
    this.edgeNodes = data.edgeNodes ?? new Float64Array(0);
    /** Order 2: 10-node tetrahedra (Gmsh order: corners, then edges 01 12 02 03 23 13), stride 10. */
    this.tetrahedra10 = data.tetrahedra10 ?? new Uint32Array(0);
    /** Order 2: 6-node triangles (corners, then edges 01 12 20), stride 6. */
    this.triangles6 = data.triangles6 ?? new Uint32Array(0);
    /** Order 2: 3-node lines of the feature edges (ends, then the edge node), stride 3. */
    this.lines3 = data.lines3 ?? new Uint32Array(0);
    /** Names of patch ids the input names (a CAD model's faces), `{ id: name }`. */
    this.patchNames = data.patchNames ?? {};
    /** Names of subdomains the input names, `{ id: name }`. */
    this.subdomainNames = data.subdomainNames ?? {};
    /** The CLI's `--stats` keys in camelCase. */
    this.stats = data.stats;
    /** The warnings also given to `onWarning`. */
    this.warnings = data.warnings;
  }

  /** The positions as a new Float32Array (stride 3), e.g. for a WebGL vertex buffer. */
  positionsF32() {
    return new Float32Array(this.positions);
  }

  /**
   * The boundary and interface triangles as renderer-ready geometry: Float32 positions of
   * the vertices they use, a Uint32 index, triangles sorted into groups (per patch, or per
   * pair of subdomains), optional normals split at patch boundaries. See js/surface.js.
   * @param {{ subdomain?: number, groupBy?: 'patch' | 'subdomains', normals?: boolean,
   *   compact?: boolean }} [options]
   */
  surface(options) {
    return surfaceGeometry(this, options);
  }

  /** Medit `.mesh` bytes (ASCII; `TetrahedraP2`, `TrianglesP2`, `EdgesP2` at order 2). */
  toMedit() {
    return writeFile(this, 'mesh');
  }

  /** VTK `.vtu` bytes (XML, ASCII; cell types 24, 22 and 21 at order 2). */
  toVtu() {
    return writeFile(this, 'vtu');
  }

  /** `.off` bytes of the boundary and interface triangles. */
  toOff() {
    return writeFile(this, 'off');
  }

  /** Binary `.stl` bytes of the boundary and interface triangles. */
  toStl() {
    return writeFile(this, 'stl');
  }

  /**
   * Gmsh MSH 4.1 bytes: physical groups = subdomain labels (tetrahedra) and patch ids
   * (triangles), named by `patchNames` and `subdomainNames` (else `patch_ID`, `subdomain_ID`);
   * at order 2, 10-node tetrahedra (type 11), 6-node triangles (9) and 3-node lines (8).
   * @param {{ binary?: boolean }} [options] `binary: true` for gmsh's binary variant
   */
  toMsh(options = {}) {
    if (options === null || typeof options !== 'object') throw new Error('toMsh(options): options must be an object { binary }');
    for (const k of Object.keys(options)) {
      if (k !== 'binary') throw new Error(`unknown key ${k} in toMsh()'s options (known: binary)`);
    }
    if (options.binary !== undefined && typeof options.binary !== 'boolean') {
      throw new Error(`toMsh({ binary }): binary must be true or false, got ${String(options.binary)}`);
    }
    return writeFile(this, 'msh', options.binary === true);
  }
}
