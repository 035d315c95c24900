// TypeScript declarations of the delmesh JavaScript API (js/index.js). They need TypeScript 5.7
// or later (typed arrays over `ArrayBuffer`); tests/js/pack.test.mjs compiles the ts blocks of
// README.md and docs/ and a file using every option with `tsc --strict` against the packed package.

/** A sizing function: the size wanted at a point (a positive finite length). */
export type SizingFunction = (x: number, y: number, z: number) => number;

/**
 * A sizing function in batch form: N points in (stride 3), N sizes out (write into `out`, or
 * return an array of length N). The mesher asks for the points it tests.
 */
export interface SizingBatch {
  batch: (points: Float64Array, out: Float64Array) => void | ArrayLike<number>;
}

/**
 * A sizing function given as code, so that it can run in a worker (and in this thread too):
 * `{ source }`, the body of (x, y, z) => size as text (needs `new Function`), or `{ module }`,
 * an export of an ES module: `true` for the domain's `module`, or a URL. The export is named as
 * the criterion (`facetSize`, ...) unless `export` names another; it is a function (x, y, z)
 * => size, a {@link SizingBatch} object, or (when the criterion's name is not exported) a
 * batch function named `<criterion>Batch` (`facetSizeBatch(points, out)`).
 */
export type SizingCode = { source: string } | { module: true | string | URL; export?: string };

/**
 * A size: one length, one per subdomain label with a default, or a function of the point (per
 * point or in batches; such options run in the calling thread, as function domains do; give
 * them as {@link SizingCode} to run them in a worker). A
 * value that is not a positive finite number stops the run with a `CALLBACK_FAILED`
 * {@link DelmeshError} whose `details` name the criterion and the point.
 */
export type Size = number | { default: number; bySubdomain?: Record<string, number> } | SizingFunction | SizingBatch | SizingCode;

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
  /** With features: spacing of the protecting balls along creases and polylines (default: the facet size). */
  /** Per polyline (ids as in `edgeLabels`) with `{ default, byPolyline }`. */
  edgeSize?: number | { default: number; byPolyline?: Record<string, number> } | SizingFunction | SizingBatch;
  /** With features: how far a feature edge may stray from its polyline (default: every bend is a vertex). */
  edgeDistance?: Size;
  /** Protecting balls shrink no further than this (near small angles and nearly touching features). */
  edgeMinSize?: number;
  /** A surface triangle whose surface Delaunay ball radius is at most this is never refined. */
  facetMinSize?: number;
  /** A tetrahedron whose circumradius is at most this is never refined. */
  cellMinSize?: number;
}

/** A polyline to protect: flat coordinates `[x1, y1, z1, x2, ...]` or points `[[x, y, z], ...]`; a closed loop repeats its first point at the end. */
export type PolylineInput = ArrayLike<number> | Array<[number, number, number]>;

/**
 * Sharp features to keep as chains of mesh edges: `true` detects the creases of a surface
 * domain (dihedral angles more than 60 degrees from flat, boundaries, corners); `angle`
 * another threshold; `polylines` curves of any domain (their ends are corners).
 */
export type FeaturesOption = boolean | {
  angle?: number;
  polylines?: PolylineInput[];
  /** Protect the borders between a surface's face ids (`patches`), whatever their angle. Default true. */
  faceBorders?: boolean;
};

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

/** A function domain's options besides its bounds. */
export interface Named {
  /** How messages name the function (default: "the domain's `function` callback"). */
  name?: string;
}

/** A file's bytes. */
export type Bytes = Uint8Array | ArrayBuffer | ArrayBufferView;

/**
 * A closed triangle surface as arrays, e.g. a three.js geometry's `position` and `index`:
 * vertex coordinates (stride 3) and vertex indices (stride 3, from 0), optionally one patch
 * id per triangle. Vertices with exactly equal coordinates are merged.
 */
export interface SurfaceArrays {
  positions: Float64Array | Float32Array | ArrayLike<number>;
  /** Vertex indices, stride 3 (or give them as `triangles`). */
  indices?: Uint32Array | Int32Array | Uint16Array | ArrayLike<number>;
  /** Another name of `indices`. */
  triangles?: Uint32Array | Int32Array | Uint16Array | ArrayLike<number>;
  /**
   * One face id (non-negative integer) per triangle, e.g. the CAD face each triangle came
   * from: the output's patch ids, unchanged; the borders between ids are protected as
   * features (unless `features: { faceBorders: false }`).
   */
  patches?: Int32Array | ArrayLike<number>;
  /** Names of face ids, `{ id: name }`: the result's `patchNames`, the MSH physical names. */
  patchNames?: Record<number, string>;
  /** Names of subdomains (1 for a single surface), `{ id: name }`. */
  subdomainNames?: Record<number, string>;
}

/** A closed triangle surface: its inside is meshed. */
export interface SurfaceDomain {
  /** A file's bytes (OFF, STL ascii or binary, OBJ, PLY ascii or binary) or arrays. */
  surface: Bytes | SurfaceArrays;
  /** `'off'`, `'stl'`, `'obj'` or `'ply'` (any case); default: from the content, then `name`'s extension. Not with arrays. */
  format?: string;
  /** How messages name the input (e.g. the file name); default "the surface". */
  name?: string;
  /** Mesh despite holes, non-manifold edges, degenerate triangles or self-intersections (a warning says so). Default false. */
  acceptDefects?: boolean;
  /** Merge vertices closer than this length first (nearly closed CAD exports). */
  weld?: number;
}

/** A 3D image: labeled (one subdomain per nonzero label) or, with `iso`, grey-level. */
export type ImageDomain = {
  /** A file's bytes: INR (`.inr`, `.inr.gz`) or NRRD (raw or gzip). */
  image: Bytes;
  /** `'inr'` or `'nrrd'`; default: from the content, then `name`'s extension. */
  format?: string;
  /** How messages name the input; default "the image". */
  name?: string;
} & (
  | {
      /** Grey-level image: mesh where the trilinear value is on the `inside` of this value. */
      iso: number;
      /** Default `'above'`. */
      inside?: 'above' | 'below';
      labelInterpolation?: never;
    }
  | {
      iso?: never;
      inside?: never;
      /** Labeled image: between voxel centers, the label of the nearest voxel or CGAL's smooth rule (default). */
      labelInterpolation?: 'nearest' | 'smooth';
    }
);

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
  | ({ function: ScalarFunction } & Bounded & Named)
  | ({ batch: BatchFunction } & Bounded & Named)
  | ({ label: LabelFunction } & Bounded & Named)
  | ({ labelBatch: LabelBatchFunction } & Bounded & Named)
  /** The body of f(x, y, z) as text (needs `new Function`; also runs in a worker). */
  | ({ source: string } & Bounded)
  /**
   * An ES module exporting exactly one of `f`, `batch`, `label`, `labelBatch` (and optionally
   * `boundingRadius`, `center`); also runs in a worker.
   */
  | ({ module: string | URL } & Partial<Bounded>)
  | { oracle: Oracle }
  | SurfaceDomain
  | ImageDomain
  /** A domain loaded in a worker-backed mesher ({@link Mesher.load}); only that mesher meshes it. */
  | DomainHandle;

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
  /**
   * Stop, as `maxVertices`, before the mesher's arrays would grow past this many MB (MiB),
   * with room left to extract the partial mesh (default 3500: under the 4 GiB of wasm32
   * memory; the domain's own data is not counted).
   */
  maxMemoryMb?: number;
  /** Bisection precision relative to the bounding radius (default 1e-3). */
  relativeErrorBound?: number;
  /** Protect sharp features (see {@link FeaturesOption}). */
  features?: FeaturesOption;
  /** Refine until the boundary is a 2-manifold (`'withBoundary'`: open boundaries allowed). */
  manifold?: boolean | 'withBoundary';
  /**
   * Element order (default 1). 2: after refinement and optimization, every edge gets a node
   * (on the domain's surface for boundary edges, on its curve for feature edges, at the
   * midpoint inside): the result's `edgeNodes`, `tetrahedra10`, `triangles6`, `lines3`, and
   * second-order files (`toMsh()`, `toVtu()`, `toMedit()`). Curved edges that would invert an
   * element stay straight (`stats.straightEdges`, with a warning). A run stopped by a budget
   * keeps its first-order mesh (`result.order` 1).
   */
  order?: 1 | 2;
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
  /** Degrees, at most 60: stop once every dihedral angle is at least this (default 0: as high as the moves go). */
  sliverBound?: number;
  /** ODT, Lloyd: iterations at most (default 50; 0: no iteration). */
  maxIterations?: number;
  /** ODT, Lloyd: stop when the largest 5% of an iteration's moves average less than this fraction of the vertices' shortest edges (default 0.02). */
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
  /**
   * The run's overall progress, 0 to 1, never decreasing; 1 only on the last event (`done`).
   * Derived from the phase, the vertices inserted against the queues still to refine, and
   * the optimization stage.
   */
  fraction: number;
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
  positions: Float64Array<ArrayBuffer>;
  tetrahedra: Uint32Array<ArrayBuffer>;
  tetrahedronLabels: Int32Array<ArrayBuffer>;
  triangles: Uint32Array<ArrayBuffer>;
  triangleSubdomains: Int32Array<ArrayBuffer>;
  triangleLabels: Int32Array<ArrayBuffer>;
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
  /**
   * In a worker: transfer the input's buffers (a surface's or an image's bytes, surface
   * arrays) instead of copying them; they become unusable (detached) in this thread.
   * Default false. Ignored in the calling thread, where nothing is copied.
   */
  transfer?: boolean;
  /** With `worker: true`: milliseconds between an abort and terminating a worker that did not stop (default 1000). */
  abortGraceMs?: number;
}

export interface MeshStats {
  vertices: number;
  boundaryFacets: number;
  cells: number;
  subdomains: number;
  /** Per patch id (sorted): its name (null where the input gives none), triangle count and area. */
  patches: { id: number; name: string | null; triangles: number; area: number }[];
  /** Seconds per phase and optimization stage. */
  timeS: { domain: number; init: number; surface: number; cellScan?: number; volume?: number; lloyd?: number; odt?: number; perturb?: number; exude?: number; elevate?: number };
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
  /** Of the dihedral angles below 10 degrees, those in tetrahedra with a corner or curve vertex (which the optimizer never moves). */
  fixedSlivers: number;
  /** Is the mesh still the Delaunay (regular, with the vertices' weights) triangulation of its vertices? */
  delaunay: boolean;
  minFacetAngleDeg: number | null;
  /** Counts of dihedral angles in 10-degree bins, 0-180. */
  dihedralHistogram: number[];
  /** Corner vertices (dimension 0). */
  corners: number;
  /** Edges of the protected features in the mesh. */
  featureEdges: number;
  /** Polylines (feature curves) protected. */
  polylines: number;
  /** Size of the wasm memory that meshed, MiB. */
  wasmMemoryMb: number;
  /** False for a partial mesh (a budget stopped the run). */
  complete: boolean;
  /** The mesh's volume differs from the domain's known one (a warning says by how much). */
  volumeMismatch: boolean;
  /** The element order of the result (see {@link MeshOptions.order}). */
  order: 1 | 2;
  /** Order 2: the number of edge nodes. */
  edgeNodes?: number;
  /** Order 2: boundary and feature edges left straight (curved, they would invert an element). */
  straightEdges?: number;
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

/** What {@link MeshResult.surface} takes. */
export interface SurfaceOptions {
  /** Only the triangles on the boundary of this subdomain, oriented out of it. Default: every triangle, as the result orients them. */
  subdomain?: number;
  /** One group per patch id (default) or per pair of subdomains `[this side, other side]`. */
  groupBy?: 'patch' | 'subdomains';
  /** Per-vertex normals (area-weighted), vertices split at patch boundaries so that edges between patches stay sharp. Default false. */
  normals?: boolean;
  /** Positions of the used vertices only (default true); false: the result's positions, indices unchanged (no `normals`). */
  compact?: boolean;
}

/** A contiguous range of {@link SurfaceGeometry.indices}, for three.js `geometry.addGroup(start, count, materialIndex)`. */
export interface SurfaceGroup {
  /** First index (a multiple of 3). */
  start: number;
  /** Number of indices (3 per triangle). */
  count: number;
  /** The group's rank: 0, 1, ... in order. */
  materialIndex: number;
  /** With `groupBy: 'patch'`. */
  patch?: number;
  /** With `groupBy: 'subdomains'`: the side the triangles face away from, then the other. */
  subdomains?: [number, number];
}

/**
 * Renderer-ready surface geometry. Winding: each triangle is counter-clockwise seen from the
 * side its normal `(b - a) x (c - a)` points to: out of the domain on its outer boundary, out
 * of the smaller label on interfaces, out of `subdomain` when given (three.js front faces).
 */
export interface SurfaceGeometry {
  /** Stride 3. */
  positions: Float32Array<ArrayBuffer>;
  /** Stride 3, into `positions`; triangles sorted by group. */
  indices: Uint32Array<ArrayBuffer>;
  /** Unit normals, stride 3, one per position (with `normals: true`). */
  normals?: Float32Array<ArrayBuffer>;
  /** Sorted by patch id or subdomain pair, covering every index. */
  groups: SurfaceGroup[];
  /** For each position, the result's vertex it copies. */
  vertexIds: Uint32Array<ArrayBuffer>;
  /** For each triangle, the result's triangle it is. */
  triangleIds: Uint32Array<ArrayBuffer>;
}

/** The arrays and statistics a {@link MeshResult} is made of (as a worker posts them). */
export interface MeshData {
  positions: Float64Array<ArrayBuffer>;
  vertexDimensions: Uint8Array<ArrayBuffer>;
  tetrahedra: Uint32Array<ArrayBuffer>;
  tetrahedronLabels: Int32Array<ArrayBuffer>;
  triangles: Uint32Array<ArrayBuffer>;
  triangleSubdomains: Int32Array<ArrayBuffer>;
  triangleLabels: Int32Array<ArrayBuffer>;
  /** Optional (empty when absent). */
  featureEdges?: Uint32Array<ArrayBuffer>;
  edgeLabels?: Int32Array<ArrayBuffer>;
  /** Optional (1, with empty second-order arrays, when absent). */
  order?: 1 | 2;
  edgeNodes?: Float64Array<ArrayBuffer>;
  tetrahedra10?: Uint32Array<ArrayBuffer>;
  triangles6?: Uint32Array<ArrayBuffer>;
  lines3?: Uint32Array<ArrayBuffer>;
  /** Optional (`{}` when absent). */
  patchNames?: Record<number, string>;
  subdomainNames?: Record<number, string>;
  stats: MeshStats;
  warnings: string[];
}

/** A mesh. Arrays are plain typed arrays, owned by the caller. */
export class MeshResult {
  /** A result over these arrays (e.g. stored ones): the writers and `surface()` work on them. */
  constructor(data: MeshData);
  /** Vertex coordinates, stride 3. */
  positions: Float64Array<ArrayBuffer>;
  /** Per vertex: 0 on a corner, 1 on a feature curve, 2 on the surface, 3 inside. */
  vertexDimensions: Uint8Array<ArrayBuffer>;
  /** Vertex indices, stride 4. */
  tetrahedra: Uint32Array<ArrayBuffer>;
  /** One subdomain label per tetrahedron. */
  tetrahedronLabels: Int32Array<ArrayBuffer>;
  /** Boundary and interface triangles, vertex indices, stride 3, oriented out of their first subdomain. */
  triangles: Uint32Array<ArrayBuffer>;
  /** The subdomains on both sides of each triangle, stride 2. */
  triangleSubdomains: Int32Array<ArrayBuffer>;
  /** One patch id per triangle. */
  triangleLabels: Int32Array<ArrayBuffer>;
  /** Edges of the protected sharp features, vertex indices, stride 2 (empty without features). */
  featureEdges: Uint32Array<ArrayBuffer>;
  /** Names of the patch ids the input names (`surface.patchNames`, OBJ groups, STL solids), `{ id: name }`. */
  patchNames: Record<number, string>;
  /** Names of the subdomains the input names, `{ id: name }`. */
  subdomainNames: Record<number, string>;
  /** One polyline id (1, 2, ...) per feature edge. */
  edgeLabels: Int32Array<ArrayBuffer>;
  /** The element order: 2 for a complete run with `order: 2`, else 1. */
  order: 1 | 2;
  /** Order 2: the edge nodes' coordinates, stride 3; edge node `k` is node `V + k` (`V` vertices). Empty at order 1. */
  edgeNodes: Float64Array<ArrayBuffer>;
  /** Order 2: 10-node tetrahedra in Gmsh's node order (corners, then the nodes of edges 01 12 02 03 23 13), stride 10, one per tetrahedron. */
  tetrahedra10: Uint32Array<ArrayBuffer>;
  /** Order 2: 6-node triangles (corners, then the nodes of edges 01 12 20), stride 6, one per triangle. */
  triangles6: Uint32Array<ArrayBuffer>;
  /** Order 2: 3-node lines (ends, then the edge node), stride 3, one per feature edge. */
  lines3: Uint32Array<ArrayBuffer>;
  stats: MeshStats;
  /** The warnings also given to `onWarning`. */
  warnings: string[];
  /** The positions as a new Float32Array (stride 3), for WebGL. */
  positionsF32(): Float32Array<ArrayBuffer>;
  /** The surface as indexed geometry for a renderer (see docs/js.md, "Surface geometry"). */
  surface(options?: SurfaceOptions): SurfaceGeometry;
  /** Medit `.mesh` bytes. */
  toMedit(): Uint8Array<ArrayBuffer>;
  /** VTK `.vtu` bytes (XML, ASCII). */
  toVtu(): Uint8Array<ArrayBuffer>;
  /** `.off` bytes of the surface triangles. */
  toOff(): Uint8Array<ArrayBuffer>;
  /** Binary `.stl` bytes of the surface triangles. */
  toStl(): Uint8Array<ArrayBuffer>;
  /**
   * Gmsh MSH 4.1 bytes (ASCII, or gmsh's binary variant with `binary: true`): physical groups
   * are the subdomain labels (tetrahedra, `subdomain_L`) and the patch ids (triangles,
   * `patch_P`), as the CLI's `--out FILE.msh [--msh-binary]` writes them; at order 2 the
   * second-order elements (types 11, 9, 8), as `--order 2` writes them.
   */
  toMsh(options?: { binary?: boolean }): Uint8Array<ArrayBuffer>;
}

/**
 * What went wrong, stably (docs/js.md, "Errors"): `INVALID_OPTION` an option (named in the
 * message); `INVALID_INPUT` a file or arrays that cannot be meshed as given;
 * `CALLBACK_FAILED` a callback (an oracle, a sizing function, `onProgress`...) threw or
 * returned an invalid value; `NO_SURFACE` probing found no surface; `BUDGET_EXCEEDED`
 * `maxVertices`, `timeLimit` or `maxMemoryMb` (a {@link BudgetExceededError}); `WORKER_FAILED` the worker
 * crashed (a new one is started); `TERMINATED` the mesher was terminated;
 * `UNSUPPORTED_ENVIRONMENT` the wasm could not be loaded, no `Worker`, or a
 * Content-Security-Policy forbids `source`; `INTERNAL` a bug (a trap).
 */
export type ErrorCode =
  | 'INVALID_OPTION'
  | 'INVALID_INPUT'
  | 'CALLBACK_FAILED'
  | 'NO_SURFACE'
  | 'BUDGET_EXCEEDED'
  | 'WORKER_FAILED'
  | 'TERMINATED'
  | 'UNSUPPORTED_ENVIRONMENT'
  | 'INTERNAL';

/** Every {@link ErrorCode}. */
export const ERROR_CODES: readonly ErrorCode[];

/** The data of a failed sizing function. */
export interface SizingFailureDetails {
  /** `'facetSize'`, `'facetDistance'` or `'cellSize'`. */
  criterion: string;
  /** Where it was evaluated. */
  point: [number, number, number];
  /** What it returned (absent when it threw). */
  value?: unknown;
}

/** Every rejection of {@link mesh} but an abort's: branch on `code`, show `message`. */
export class DelmeshError extends Error {
  name: 'DelmeshError' | 'BudgetExceededError';
  code: ErrorCode;
  /** Data for some codes: a sizing function's failure ({@link SizingFailureDetails}), an invalid criterion (`{ criterion }`). */
  details?: SizingFailureDetails | { criterion: string } | Record<string, unknown>;
}

/** `maxVertices`, `timeLimit` or `maxMemoryMb` stopped the run; `result` is the partial mesh. */
export class BudgetExceededError extends DelmeshError {
  name: 'BudgetExceededError';
  code: 'BUDGET_EXCEEDED';
  result: MeshResult;
}

/**
 * Meshes a domain.
 *
 * Rejects with a {@link DelmeshError} (its `code` says what kind; its message what was wrong:
 * an option, a callback and its own message), a {@link BudgetExceededError}, or a DOMException
 * named `AbortError` (at once after `signal` aborts).
 */
export function mesh(options: MeshOptions, callbacks?: MeshCallbacks): Promise<MeshResult>;

/** The options that shape a domain, given once to {@link Mesher.load}. */
export interface LoadOptions {
  /** As {@link MeshOptions.features}: detected and protected once, for every mesh of the domain. */
  features?: FeaturesOption;
  /** As {@link MeshOptions.relativeErrorBound}. */
  relativeErrorBound?: number;
}

/**
 * A domain built once and kept in a worker-backed mesher's worker (a surface's tree, its
 * features). Mesh it with that mesher's `mesh({ domain: handle, criteria })` (without
 * `features` or `relativeErrorBound`: those were given to `load`).
 */
export class DomainHandle {
  private constructor();
  /** The domain's id in the worker. */
  readonly id: number;
  /** The domain builder's warnings (every mesh of the domain reports them too). */
  readonly warnings: string[];
  /** Seconds the worker spent building the domain: the first mesh of it reports them as its `timeS.domain`, later meshes 0. */
  readonly timeS: { domain: number };
  /** Feature curves protected (detected creases and given polylines). */
  readonly polylines: number;
  /** True once disposed (or its mesher terminated). */
  readonly disposed: boolean;
  /**
   * Frees the domain in the worker, after the calls made before this one; later meshes of the
   * handle reject with `INVALID_OPTION`. Calling it again does nothing.
   */
  dispose(): void;
}

export interface Mesher {
  /** As {@link mesh}, in this mesher's worker; calls run one at a time, in call order. */
  mesh(options: MeshOptions, callbacks?: Omit<MeshCallbacks, 'worker' | 'abortGraceMs'> & { worker?: true }): Promise<MeshResult>;
  /**
   * Builds `domain` in the worker and keeps it there: the handle meshes it again and again
   * without sending or rebuilding it. A call in the queue like `mesh`. Rejects as `mesh` does
   * for an invalid domain. `domain` cannot hold JavaScript functions (give `source` or `module`).
   */
  load(domain: Exclude<Domain, DomainHandle>, options?: LoadOptions): Promise<DomainHandle>;
  /** Stops the worker; pending calls reject. */
  terminate(): void;
}

export interface MesherConfig {
  /** Milliseconds between an abort and terminating a worker that did not stop (default 1000). */
  abortGraceMs?: number;
}

/** A reusable worker-backed mesher. */
export function createMesher(config?: MesherConfig): Mesher;

/** The delmesh version (compiles the wasm module in this thread, once per page, if nothing has yet). */
export function version(): Promise<string>;

/** Names of the built-in implicit shapes. */
export function implicitShapes(): Promise<string[]>;
