// The settings of a run: defaults scaled to the domain, the page URL's parameters (which
// mirror the JS options, so that a link reproduces a run), and the options passed to mesh().
// No DOM here.

/** Bounding radii of the built-in shapes (src/domain/implicit.rs); others get FALLBACK_RADIUS. */
export const SHAPE_RADIUS = { sphere: 2, ellipsoid: 2, torus: 2, tanglecube: 4, chair: 6, klein: 6, heart: 2, nested_spheres: 2 };
const FALLBACK_RADIUS = 2;

/** The domain kinds of the page besides the built-in shapes. */
export const FUNCTION = 'function';
export const FILE = 'file';

/** The criteria fields, in CGAL's names. `edgeSize` is used with sharp features only. */
export const CRITERIA = ['facetAngle', 'facetSize', 'facetDistance', 'cellRadiusEdgeRatio', 'cellSize', 'edgeSize'];

/** The angle of sharp-feature detection that `features: true` means (degrees; CGAL's default). */
export const FEATURE_ANGLE = 60;

/** The optimization stages (the API's `optimize` keys) and whether each runs by default. */
export const STAGES = [['lloyd', false], ['odt', false], ['perturb', true], ['exude', true]];

/** The default stages: CGAL's make_mesh_3 (perturb, then exude). */
export function defaultOptimize() {
  return Object.fromEntries(STAGES);
}

/** Sample functions for the editor: the body of f(x, y, z), negative inside. */
export const PRESETS = [
  { name: 'Sphere', boundingRadius: 2, source: 'return x*x + y*y + z*z - 1;' },
  {
    name: 'Wavy sphere',
    boundingRadius: 1.5,
    source: 'const r = Math.sqrt(x*x + y*y + z*z);\nreturn r - 1 - 0.12 * Math.sin(5*x) * Math.sin(5*y) * Math.sin(5*z);',
  },
  {
    name: 'Rounded cube',
    boundingRadius: 1.5,
    source: '// a superellipsoid: |x|^4 + |y|^4 + |z|^4 = 1\nreturn x**4 + y**4 + z**4 - 1;',
  },
  {
    name: 'Metaballs',
    boundingRadius: 2,
    source:
      '// three blobs melting together\nconst ball = (a, b, c, r) => r * r / ((x-a)**2 + (y-b)**2 + (z-c)**2 + 1e-9);\n' +
      'return 1 - ball(-0.55, 0, 0, 0.55) - ball(0.55, 0, 0, 0.55) - ball(0, 0.45, 0.35, 0.45);',
  },
  {
    name: 'Twisted ring',
    boundingRadius: 2,
    source:
      '// a rounded-square tube swept around the z axis, twisting as it goes\n' +
      'const a = Math.atan2(y, x), r = Math.hypot(x, y) - 1.1;\n' +
      'const c = Math.cos(a), s = Math.sin(a);\nconst u = c*r - s*z, v = s*r + c*z;\n' +
      'return u**4 + v**4 - 0.3**4;',
  },
];

/**
 * The gallery: each entry meshes in under 10 s with one click (the demo test checks it, in
 * headless Chromium on a loaded 2-core machine). A `sample` is a file of tests/data/ (served
 * at ./data/), meshed with `criteria`, the domain options `domainOptions` and `features` (the
 * detection angle of a surface's sharp features, or none); a `source` is the body of
 * f(x, y, z) with its bounding radius. `optimizeTimeLimit`: seconds per optimization stage
 * (the default stages, perturb and exude), which keeps the run short: sliver perturbation
 * alone took 27 s on fandisk without it (wasm in Node, machine load 13), for a smallest
 * dihedral angle of 11.1 degrees against 6.9 with 1 s per stage and 5.8 with 0.75 s (load 14).
 */
export const GALLERY = [
  {
    id: 'fandisk',
    title: 'CAD part',
    subtitle: 'fandisk.off, sharp creases',
    sample: 'fandisk.off',
    // Its creases and corners protected (features detected at 60 degrees), edges along them
    // at most 0.015 long: about 5,500 vertices, refined in 2.6 s (wasm in Node, load 15).
    features: FEATURE_ANGLE,
    criteria: { facetAngle: 25, facetSize: 0.03, facetDistance: 0.002, cellRadiusEdgeRatio: 3, cellSize: 0.04, edgeSize: 0.015 },
    optimizeTimeLimit: 0.75,
    domainOptions: {},
  },
  {
    id: 'liver',
    title: 'Labelled image',
    subtitle: 'liver.inr.gz, 3 tissues',
    sample: 'liver.inr.gz',
    // CGAL's liver example, coarser (sizes 5 instead of 3, distance 1.5 instead of 1): about
    // 12,000 vertices instead of 52,000 (reading the image takes 1.5 s of it).
    criteria: { facetAngle: 30, facetSize: 5, facetDistance: 1.5, cellRadiusEdgeRatio: 3, cellSize: 5 },
    optimizeTimeLimit: 1,
    domainOptions: {},
  },
  {
    id: 'function',
    title: 'JavaScript function',
    subtitle: 'a twisted ring',
    source: PRESETS[4].source,
    boundingRadius: PRESETS[4].boundingRadius,
    // About 7,400 vertices (a JavaScript oracle is slower than a built-in shape).
    criteria: { facetAngle: 30, facetSize: 0.05, facetDistance: 0.01, cellRadiusEdgeRatio: 2, cellSize: 0.07 },
    optimizeTimeLimit: 1,
  },
];

/** Rounds to 3 significant digits, so that defaults read well in the fields and the URL. */
const round3 = (x) => Number(x.toPrecision(3));

/**
 * Criteria scaled to a bounding radius R, CGAL's sphere example at R = 2 (facetSize 0.1,
 * facetDistance 0.025, cellSize 0.1). With no radius (a file not read yet), sizes are left out:
 * the mesher then picks sizes scaled to the domain and says so in a warning. `edgeSize` is
 * left out: the mesher then uses the facet size along the features.
 */
export function defaultCriteria(radius) {
  const c = { facetAngle: 30, facetSize: null, facetDistance: null, cellRadiusEdgeRatio: 2, cellSize: null, edgeSize: null };
  if (radius > 0) {
    c.facetSize = round3(radius / 20);
    c.facetDistance = round3(radius / 80);
    c.cellSize = round3(radius / 20);
  }
  return c;
}

/** The bounding radius the defaults of a domain are scaled to (null: unknown). */
export function domainRadius(domain) {
  if (domain.kind === 'implicit') return SHAPE_RADIUS[domain.name] ?? FALLBACK_RADIUS;
  if (domain.kind === FUNCTION) return domain.boundingRadius > 0 ? domain.boundingRadius : null;
  return null;
}

/**
 * The settings of a fresh page. `features`: the angle of sharp-feature detection (degrees), or
 * null for none; it applies to surface files only (see `featuresApply`).
 */
export function defaultSettings() {
  const domain = { kind: 'implicit', name: 'sphere' };
  return {
    domain,
    criteria: defaultCriteria(domainRadius(domain)),
    features: null,
    surfaceOnly: false,
    order: 1,
    seed: 0,
    maxVertices: null,
    timeLimit: null,
    optimize: defaultOptimize(),
    optimizeTimeLimit: null,
  };
}

/** Whether a domain can have its sharp features detected: a surface file (or a file not chosen yet). */
export function featuresApply(domain, file) {
  return domain.kind === FILE && (file === null || file === undefined || file.kind === 'surface');
}

/** Whether `angle` is a detection angle the mesher takes: degrees in (0, 180). */
export const validFeatureAngle = (angle) => typeof angle === 'number' && angle > 0 && angle < 180;

function parseNumber(params, key, problems, { integer = false, positive = false } = {}) {
  const raw = params.get(key);
  if (raw === null) return undefined;
  const t = raw.trim();
  if (t === '' || t === 'none') return null;
  const v = Number(t);
  if (!Number.isFinite(v) || (integer && !Number.isInteger(v)) || (positive ? v <= 0 : v < 0)) {
    problems.push(`the link's ${key}=${raw} is not ${integer ? 'a non-negative integer' : positive ? 'a positive number' : 'a non-negative number'}: ignored`);
    return undefined;
  }
  return v;
}

function parseFlag(params, key, problems) {
  const raw = params.get(key);
  if (raw === null) return undefined;
  const t = raw.trim().toLowerCase();
  if (t === '' || t === 'true' || t === '1' || t === 'yes') return true;
  if (t === 'false' || t === '0' || t === 'no') return false;
  problems.push(`the link's ${key}=${raw} is not true or false: ignored`);
  return undefined;
}

/**
 * Features from a URL parameter: `features` bare (or `true`, `yes`) is the default angle,
 * `features=45` that angle (degrees in (0, 180)), `features=false` (`no`, `0`, `none`) none.
 */
function parseFeatures(params, problems) {
  const raw = params.get('features');
  if (raw === null) return undefined;
  const t = raw.trim().toLowerCase();
  if (t === '' || t === 'true' || t === 'yes') return FEATURE_ANGLE;
  if (t === 'false' || t === 'no' || t === '0' || t === 'none') return null;
  const v = Number(t);
  if (!validFeatureAngle(v)) {
    problems.push(`the link's features=${raw} is not true, false or an angle in (0, 180) degrees: ignored`);
    return undefined;
  }
  return v;
}

/**
 * Settings from a URL query (`location.search`): `implicit` or `source` (+ `boundingRadius`),
 * the criteria, `features`, `surfaceOnly`, `order` (1 or 2), `seed`, `maxVertices`, `timeLimit`, the
 * optimization stages `lloyd`, `odt`, `perturb`, `exude` (flags; absent: the default), the
 * seconds per optimization stage `optimizeTimeLimit`, and `run`. A criterion given as `none`
 * (or empty, as older links wrote it) is not used; one not given gets its default (`edgeSize`:
 * the facet size). `features` is a flag (the default angle) or an angle.
 * @param {string} search
 * @param {string[]} shapes the built-in shapes' names
 * @returns {{ settings: object, run: boolean, problems: string[] }}
 */
export function fromQuery(search, shapes) {
  const params = new URLSearchParams(search);
  const problems = [];
  const settings = defaultSettings();
  const source = params.get('source');
  const implicit = params.get('implicit');
  if (source !== null) {
    if (implicit !== null) problems.push('the link has both implicit and source: the source is used');
    const br = parseNumber(params, 'boundingRadius', problems, { positive: true });
    settings.domain = { kind: FUNCTION, source, boundingRadius: br ?? 2 };
  } else if (implicit !== null) {
    if (shapes.includes(implicit)) settings.domain = { kind: 'implicit', name: implicit };
    else problems.push(`the link's implicit=${implicit} is not a built-in shape (${shapes.join(', ')}): sphere is used`);
  }
  settings.criteria = defaultCriteria(domainRadius(settings.domain));
  for (const k of CRITERIA) {
    const v = parseNumber(params, k, problems, { positive: k !== 'facetAngle' });
    if (v !== undefined) settings.criteria[k] = v;
  }
  const features = parseFeatures(params, problems);
  if (features !== undefined) settings.features = features;
  const so = parseFlag(params, 'surfaceOnly', problems);
  if (so !== undefined) settings.surfaceOnly = so;
  const order = params.get('order');
  if (order !== null) {
    if (order.trim() === '1' || order.trim() === '2') settings.order = Number(order.trim());
    else problems.push(`the link's order=${order} is not 1 or 2: ignored`);
  }
  const seed = parseNumber(params, 'seed', problems, { integer: true });
  if (seed !== undefined) settings.seed = seed ?? 0;
  const mv = parseNumber(params, 'maxVertices', problems, { integer: true, positive: true });
  if (mv !== undefined) settings.maxVertices = mv;
  const tl = parseNumber(params, 'timeLimit', problems, { positive: true });
  if (tl !== undefined) settings.timeLimit = tl;
  for (const [stage] of STAGES) {
    const on = parseFlag(params, stage, problems);
    if (on !== undefined) settings.optimize[stage] = on;
  }
  const otl = parseNumber(params, 'optimizeTimeLimit', problems, { positive: true });
  if (otl !== undefined) settings.optimizeTimeLimit = otl;
  return { settings, run: params.has('run'), problems };
}

/**
 * The URL query of settings (without `?`). Every criterion is written, an unused one as
 * `none`, so that a link does not depend on this page's defaults; `edgeSize` only when set
 * (its default is no number: the facet size). No parameter is written empty (`key=`). A file
 * domain has no parameters (the file stays in the page). `features` is written bare for the
 * default angle (as the CLI's `--features`), with its angle otherwise, and not at all when off.
 */
export function toQuery(settings, { run = false } = {}) {
  const p = new URLSearchParams();
  const d = settings.domain;
  if (d.kind === 'implicit') p.set('implicit', d.name);
  else if (d.kind === FUNCTION) {
    p.set('source', d.source);
    p.set('boundingRadius', String(d.boundingRadius));
  }
  for (const k of CRITERIA) {
    const v = settings.criteria[k];
    const unset = v === null || v === undefined;
    if (unset && k === 'edgeSize') continue;
    p.set(k, unset ? 'none' : String(v));
  }
  if (typeof settings.features === 'number') p.set('features', settings.features === FEATURE_ANGLE ? '' : String(settings.features));
  if (settings.surfaceOnly) p.set('surfaceOnly', '');
  if (settings.order === 2) p.set('order', '2');
  if (settings.seed) p.set('seed', String(settings.seed));
  if (settings.maxVertices) p.set('maxVertices', String(settings.maxVertices));
  if (settings.timeLimit) p.set('timeLimit', String(settings.timeLimit));
  // The stages that differ from the default.
  for (const [stage, on] of STAGES) {
    const v = settings.optimize ? settings.optimize[stage] : on;
    if (v !== on) p.set(stage, v ? '1' : '0');
  }
  if (settings.optimizeTimeLimit) p.set('optimizeTimeLimit', String(settings.optimizeTimeLimit));
  // `surfaceOnly` and `features` are flags, written bare (no `=`).
  let q = p.toString().replace(/(^|&)(surfaceOnly|features)=(?=&|$)/g, '$1$2');
  if (run) q += (q ? '&' : '') + 'run';
  return q;
}

/**
 * Compiles the body of f(x, y, z) the way the package will, and tries it at the origin, so
 * that the editor can show mistakes before a run.
 * @returns {string | null} what is wrong, or null
 */
export function checkSource(source) {
  let f;
  try {
    // eslint-disable-next-line no-new-func
    f = new Function('x', 'y', 'z', source);
  } catch (e) {
    return `${e.name}: ${e.message}`;
  }
  let v;
  try {
    v = f(0.123, -0.077, 0.051);
  } catch (e) {
    return `f(0.123, -0.077, 0.051) threw ${e && e.name}: ${e && e.message}`;
  }
  if (typeof v !== 'number' || Number.isNaN(v)) {
    return `f(0.123, -0.077, 0.051) returned ${typeof v === 'number' ? 'NaN' : typeof v === 'undefined' ? 'nothing (a return statement is missing?)' : `a ${typeof v}`}: it must return a number, negative inside`;
  }
  return null;
}

/** What a file name says about its content: `{ kind: 'surface' | 'image', format }` or null. */
export function fileKind(name) {
  const lower = name.toLowerCase().replace(/\.gz$/, '');
  const ext = lower.includes('.') ? lower.slice(lower.lastIndexOf('.') + 1) : '';
  if (['off', 'stl', 'obj', 'ply'].includes(ext)) return { kind: 'surface', format: ext };
  if (ext === 'inr') return { kind: 'image', format: 'inr' };
  if (ext === 'nrrd' || ext === 'nhdr') return { kind: 'image', format: 'nrrd' };
  return null;
}

/**
 * The options of mesh() for settings (and the loaded file, for a file domain).
 * @param {object} settings
 * @param {{ name: string, bytes: Uint8Array, kind: string, format: string,
 *   acceptDefects?: boolean, iso?: number | null, inside?: string,
 *   domainOptions?: object } | null} file `domainOptions`: a gallery entry's extra options
 */
export function meshOptions(settings, file) {
  const d = settings.domain;
  let domain;
  if (d.kind === 'implicit') domain = { implicit: d.name };
  else if (d.kind === FUNCTION) domain = { source: d.source, boundingRadius: d.boundingRadius };
  else {
    // `name` makes the package's messages name the file.
    domain = { [file.kind]: file.bytes, format: file.format, name: file.name };
    if (file.kind === 'surface' && file.acceptDefects) domain.acceptDefects = true;
    if (file.kind === 'image' && typeof file.iso === 'number') {
      domain.iso = file.iso;
      domain.inside = file.inside || 'above';
    }
    Object.assign(domain, file.domainOptions || {});
  }
  // Sharp features on a surface file only (the toggle says so for other domains); edgeSize
  // only with them.
  const features = typeof settings.features === 'number' && d.kind === FILE && file.kind === 'surface';
  const criteria = {};
  for (const k of CRITERIA) {
    const v = settings.criteria[k];
    if (v !== null && v !== undefined && (k !== 'edgeSize' || features)) criteria[k] = v;
  }
  const o = { domain, criteria, seed: settings.seed || 0 };
  if (features) o.features = settings.features === FEATURE_ANGLE ? true : { angle: settings.features };
  if (settings.surfaceOnly) o.surfaceOnly = true;
  if (settings.order === 2) o.order = 2;
  if (settings.maxVertices) o.maxVertices = settings.maxVertices;
  if (settings.timeLimit) o.timeLimit = settings.timeLimit;
  if (settings.optimize) {
    // A time per stage: each stage run gets it as its `timeLimit`.
    const t = settings.optimizeTimeLimit;
    o.optimize = Object.fromEntries(Object.entries(settings.optimize).map(([k, on]) => [k, on && t ? { timeLimit: t } : on]));
  }
  return o;
}
