// TypeScript declarations of the delmesh JavaScript API (js/index.js).

/** A size: one length, or one per subdomain label with a default. */
export type Size = number | { default: number; bySubdomain?: Record<string, number> };

/** CGAL Mesh_3's criteria; a criterion not given is not used. */
export interface Criteria {
  /** Lower bound on the surface triangles' angles, degrees (terminates up to 30). */
  facetAngle?: number;
  /** Upper bound on the radius of the surface Delaunay balls. */
  facetSize?: Size;
  /** Upper bound on the distance between a triangle's circumcentre and its Delaunay ball's centre. */
  facetDistance?: Size;
  /** Upper bound on circumradius / shortest edge of the tetrahedra. */
  cellRadiusEdgeRatio?: number;
  /** Upper bound on the circumradius of the tetrahedra. */
  cellSize?: Size;
}

/** `(x, y, z) => number`, negative inside. */
export type ScalarFunction = (x: number, y: number, z: number) => number;
/** N points in (stride 3), N values out: write into `out`, or return an array of length N. */
export type BatchFunction = (points: Float64Array, out: Float64Array) => void | ArrayLike<number>;
/** `(x, y, z) => integer`: the subdomain label, 0 outside. */
export type LabelFunction = (x: number, y: number, z: number) => number;
/** N points in (stride 3), N labels out. */
export type LabelBatchFunction = (points: Float64Array, out: Int32Array) => void | ArrayLike<number>;

/** The bounding sphere of a function domain: it must contain the object. */
export interface Bounded {
  boundingRadius: number;
  /** Default [0, 0, 0]. */
  center?: [number, number, number];
}

/** A point on the surface, as a custom oracle's `intersectSegment` returns it. */
export type SurfaceHit =
  | [number, number, number]
  | { point: [number, number, number]; sides?: [number, number]; patch?: number };

/** A full custom oracle, for domains that are not functions (a B-rep kernel, a point cloud). */
export interface Oracle {
  /** `[minX, minY, minZ, maxX, maxY, maxZ]`, or a function returning it. */
  bbox: [number, number, number, number, number, number] | (() => [number, number, number, number, number, number]);
  /** N points in (stride 3), N labels out (0 outside). */
  isInDomainBatch: LabelBatchFunction;
  /** The surface point on segment a-b, or null when there is none; default: bisection on the labels. */
  intersectSegment?: (ax: number, ay: number, az: number, bx: number, by: number, bz: number) => SurfaceHit | null | undefined | false;
  /** Points on the surface to start from, `[[x, y, z], ...]` or flat; default: probing. */
  initialPoints?: (size: number) => ArrayLike<number> | ArrayLike<[number, number, number]>;
  /** Whether labels are only 0 and 1 (default true). */
  bipolar?: boolean;
}

/** What to mesh. */
export type Domain =
  /** A built-in shape, see {@link implicitShapes}. */
  | { implicit: string }
  | ({ function: ScalarFunction } & Bounded)
  | ({ batch: BatchFunction } & Bounded)
  | ({ label: LabelFunction } & Bounded)
  | ({ labelBatch: LabelBatchFunction } & Bounded)
  /** The body of f(x, y, z) as text (needs `new Function`; also runs in a worker). */
  | ({ source: string } & Bounded)
  /**
   * An ES module exporting exactly one of `f`, `batch`, `label`, `labelBatch` (and optionally
   * `boundingRadius`, `center`); also runs in a worker.
   */
  | ({ module: string | URL } & Partial<Bounded>)
  | { oracle: Oracle }
  /** Not read by this build yet: rejected. */
  | { surface: Uint8Array | ArrayBuffer; format?: string }
  /** Not read by this build yet: rejected. */
  | { image: Uint8Array | ArrayBuffer; format?: string };

export interface MeshOptions {
  domain: Domain;
  criteria?: Criteria;
  /** Seed of the initial probing (default 0); the same seed gives the same mesh. */
  seed?: number;
  /** Stop after the surface: the result has no tetrahedra. */
  surfaceOnly?: boolean;
  /** Stop at this many vertices: the promise rejects with a {@link BudgetExceededError}. */
  maxVertices?: number;
  /** Stop after this many seconds of refinement: as `maxVertices`. */
  timeLimit?: number;
  /** Bisection precision relative to the bounding radius (default 1e-3). */
  relativeErrorBound?: number;
  /**
   * Mesh optimization after refinement (CGAL's `make_mesh_3` defaults: perturb, then
   * exude; ODT and Lloyd off). Each stage: `true`, `false`, or its parameters. Stages run in
   * the order Lloyd, ODT, perturb, exude.
   */
  optimize?: {
    lloyd?: boolean | StageOptions;
    odt?: boolean | StageOptions;
    perturb?: boolean | StageOptions;
    exude?: boolean | StageOptions;
  };
}

/** An optimization stage's parameters (CGAL's names and meanings). */
export interface StageOptions {
  /** Seconds the stage may run (default 0: no limit). */
  timeLimit?: number;
  /** Degrees: stop once every dihedral angle is at least this (default 0: as high as the moves go). */
  sliverBound?: number;
  /** ODT, Lloyd: iterations at most (default 0: no limit). */
  maxIterations?: number;
  /** ODT, Lloyd: stop when no vertex moved more than this fraction of its shortest edge (default 0.02). */
  convergence?: number;
  /** ODT, Lloyd: freeze vertices that moved less than this fraction of their shortest edge (default 0.01). */
  freezeBound?: number;
}

export type Stage = 'lloyd' | 'odt' | 'perturb' | 'exude';

export type Phase = 'init' | 'surface' | 'cellScan' | 'volume' | 'optimize' | 'done';

export interface Progress {
  phase: Phase;
  vertices: number;
  facets: number;
  cells: number;
  queueFacets: number;
  queueCells: number;
  /** Seconds of refinement (and optimization) so far. */
  elapsedS: number;
  done: boolean;
  /** During the optimization (phase 'optimize'): the stage running, its index and the number of stages. */
  stage?: Stage;
  stageIndex?: number;
  stages?: number;
}

/**
 * The partial mesh during a run, for a viewer to show it growing: fresh typed arrays with the
 * result's strides (transferred from a worker). Before the volume phase the triangles come
 * from the current restricted Delaunay cells, so they can be few or none early on.
 */
export interface Snapshot {
  phase: Phase;
  /** Vertices of the triangulation so far (the snapshot's own count is positions.length / 3). */
  vertices: number;
  positions: Float64Array;
  tetrahedra: Uint32Array;
  tetrahedronLabels: Int32Array;
  triangles: Uint32Array;
  triangleSubdomains: Int32Array;
  triangleLabels: Int32Array;
}

export interface MeshCallbacks {
  /** After every step: several times a second. */
  onProgress?: (progress: Progress) => void;
  /** Once per warning (e.g. a criterion that may not terminate). */
  onWarning?: (message: string) => void;
  /** The partial mesh after the first step, then at most every `snapshotEveryMs` between steps (not after the last: the result comes instead). */
  onSnapshot?: (snapshot: Snapshot) => void;
  /** Milliseconds between snapshots (default 1000); reading one costs about as much as reading the result. */
  snapshotEveryMs?: number;
  /**
   * Cancels between steps; the promise rejects with a DOMException named `AbortError`. During
   * the optimization stages the exception's `result` is the mesh as it was (complete and valid).
   */
  signal?: AbortSignal;
  /**
   * Mesh in a worker (true) or in the calling thread (false). Default: a module Web Worker in
   * browsers (in the calling thread for domains holding functions), the calling thread in
   * Node. `true` with a domain holding functions rejects.
   */
  worker?: boolean;
  /** With `worker: true`: milliseconds between an abort and terminating a worker that did not stop (default 1000). */
  abortGraceMs?: number;
}

export interface MeshStats {
  vertices: number;
  boundaryFacets: number;
  cells: number;
  subdomains: number;
  /** Seconds per phase and optimization stage. */
  timeS: { domain: number; init: number; surface: number; cellScan?: number; volume?: number; lloyd?: number; odt?: number; perturb?: number; exude?: number };
  refineS: number;
  /** Seconds of optimization (all stages). */
  optimizeS: number;
  /** Domain, refinement and optimization. */
  totalS: number;
  /** One entry per optimization stage that ran. */
  stages: StageStats[];
  /** The dihedral histogram after refinement, before optimization (absent when none ran). */
  dihedralHistogramBefore?: number[];
  verticesPerS: number;
  /** null when there are no tetrahedra. */
  minDihedralDeg: number | null;
  maxDihedralDeg: number | null;
  dihedralLt5: number;
  dihedralLt10: number;
  minFacetAngleDeg: number | null;
  /** Counts of dihedral angles in 10-degree bins, 0-180. */
  dihedralHistogram: number[];
  /** Size of the wasm memory that meshed, MiB. */
  wasmMemoryMb: number;
  /** False for a partial mesh (a budget stopped the run). */
  complete: boolean;
}

/** What an optimization stage did. */
export interface StageStats {
  stage: Stage;
  seconds: number;
  verticesMoved: number;
  moves: number;
  iterations: number;
  minDihedralBefore: number | null;
  minDihedralAfter: number | null;
  dihedralLt10Before: number;
  dihedralLt10After: number;
  /** 'done', 'time_limit', 'converged', 'max_iterations' (or 'running' after a cancel). */
  stop: string;
}

/** A mesh. Arrays are plain typed arrays, owned by the caller. */
export class MeshResult {
  private constructor();
  /** Vertex coordinates, stride 3. */
  positions: Float64Array;
  /** Per vertex: 2 on the surface, 3 inside. */
  vertexDimensions: Uint8Array;
  /** Vertex indices, stride 4. */
  tetrahedra: Uint32Array;
  /** One subdomain label per tetrahedron. */
  tetrahedronLabels: Int32Array;
  /** Boundary and interface triangles, vertex indices, stride 3. */
  triangles: Uint32Array;
  /** The subdomains on both sides of each triangle, stride 2. */
  triangleSubdomains: Int32Array;
  /** One patch id per triangle. */
  triangleLabels: Int32Array;
  stats: MeshStats;
  /** The warnings also given to `onWarning`. */
  warnings: string[];
  /** The positions as a new Float32Array (stride 3), for WebGL. */
  positionsF32(): Float32Array;
  /** Medit `.mesh` bytes. */
  toMedit(): Uint8Array;
  /** VTK `.vtu` bytes (XML, ASCII). */
  toVtu(): Uint8Array;
  /** `.off` bytes of the surface triangles. */
  toOff(): Uint8Array;
  /** Binary `.stl` bytes of the surface triangles. */
  toStl(): Uint8Array;
}

/** `maxVertices` or `timeLimit` stopped the run; `result` is the partial mesh. */
export class BudgetExceededError extends Error {
  name: 'BudgetExceededError';
  result: MeshResult;
}

/**
 * Meshes a domain.
 *
 * Rejects with an `Error` naming what was wrong (an option, a callback and its own message),
 * a {@link BudgetExceededError}, or a DOMException named `AbortError`.
 */
export function mesh(options: MeshOptions, callbacks?: MeshCallbacks): Promise<MeshResult>;

export interface Mesher {
  /** As {@link mesh}, in this mesher's worker; calls run one at a time, in call order. */
  mesh(options: MeshOptions, callbacks?: Omit<MeshCallbacks, 'worker' | 'abortGraceMs'> & { worker?: true }): Promise<MeshResult>;
  /** Stops the worker; pending calls reject. */
  terminate(): void;
}

export interface MesherConfig {
  /** Milliseconds between an abort and terminating a worker that did not stop (default 1000). */
  abortGraceMs?: number;
}

/** A reusable worker-backed mesher. */
export function createMesher(config?: MesherConfig): Mesher;

/** The delmesh version. */
export function version(): Promise<string>;

/** Names of the built-in implicit shapes. */
export function implicitShapes(): Promise<string[]>;
