// Options as the JavaScript API takes them -> options as the wasm binding takes them.
//
// The binding reads `{ implicit }`, `{ function | batch | label | labelBatch, boundingRadius,
// center?, name? }`, `{ oracle }`, `{ surface }` and `{ image }` domains. This layer adds
// `{ source }` (compiled here with `new Function`) and `{ module }` (imported here), which is
// how code reaches a worker; it tells the binding how messages name such a function (`name`)
// rather than rewriting its messages.

import { isNode, importNodeBuiltin } from './env.js';
import { DelmeshError, messageOf, optionError } from './errors.js';
import { checkSizingCode, isSizingCode, sizingForBinding, sizingForWorker } from './sizing.js';
import { handleModule, isHandle } from './loaded.js';

/** Every domain kind, as the key that names it. */
export const DOMAIN_KINDS = ['implicit', 'function', 'batch', 'label', 'labelBatch', 'source', 'module', 'oracle', 'surface', 'image'];

/** Kinds that hold JavaScript functions: they run in the calling thread only. */
export const CALLING_THREAD_KINDS = ['function', 'batch', 'label', 'labelBatch', 'oracle'];

const BOUNDED = ['boundingRadius', 'center'];
/** The keys each kind of domain takes besides its own (the binding reads them all). */
export const DOMAIN_KEYS = {
  implicit: [],
  function: [...BOUNDED, 'name'],
  batch: [...BOUNDED, 'name'],
  label: [...BOUNDED, 'name'],
  labelBatch: [...BOUNDED, 'name'],
  source: BOUNDED,
  module: BOUNDED,
  oracle: [],
  surface: ['format', 'name', 'acceptDefects', 'weld'],
  image: ['format', 'name', 'iso', 'inside', 'labelInterpolation'],
};
const ORACLE_KEYS = ['bbox', 'isInDomainBatch', 'intersectSegment', 'initialPoints', 'bipolar'];
/** What a `module` may export, and the binding's domain key for each. */
const MODULE_EXPORTS = { f: 'function', batch: 'batch', label: 'label', labelBatch: 'labelBatch' };

const NUMBER_OPTIONS = ['seed', 'maxVertices', 'timeLimit', 'maxMemoryMb', 'relativeErrorBound'];
/** Size criteria: a number, per subdomain, or a sizing function (one line per criterion). */
export const SIZE_CRITERIA = ['facetSize', 'facetDistance', 'cellSize', 'edgeSize', 'edgeDistance'];
const NUMBER_CRITERIA = ['facetAngle', 'cellRadiusEdgeRatio', 'edgeMinSize', 'facetMinSize', 'cellMinSize'];

/** Is this criterion's value a JavaScript sizing function (per point, or `{ batch }`)? */
const isSizingFunction = (v) => typeof v === 'function' || (v !== null && typeof v === 'object' && typeof v.batch === 'function');

const isObject = (x) => x !== null && typeof x === 'object';
/** A value for a message; never throws (String() does on objects with a bad toString or prototype). */
const safeString = (v) => {
  try {
    return String(v);
  } catch {
    return 'an object';
  }
};
/** An object for a message: 'an object', with its JSON (short) when it has one; never throws. */
const safeObject = (v) => {
  try {
    const t = JSON.stringify(v);
    return typeof t !== 'string' ? 'an object' : `an object ${t.length > 80 ? `${t.slice(0, 77)}...` : t}`;
  } catch {
    return 'an object';
  }
};
const describe = (v) =>
  typeof v === 'string' ? JSON.stringify(v) : Array.isArray(v) ? 'an array' : v === null ? 'null' : typeof v === 'object' ? safeObject(v) : `${typeof v} ${safeString(v)}`;

/**
 * Checks the shape of the options that this layer reads, and the types of the values whose
 * errors the binding would not name. Ranges, and unknown top-level and criteria keys, are the
 * binding's to check.
 * @returns {string} the domain's kind
 * @throws {DelmeshError} `INVALID_OPTION`, naming the option
 */
export function checkOptions(options) {
  if (!isObject(options)) {
    throw optionError('mesh(options): options must be an object such as { domain: { implicit: "sphere" }, criteria: { ... } }');
  }
  for (const k of NUMBER_OPTIONS) {
    if (options[k] !== undefined && typeof options[k] !== 'number') {
      throw optionError(`options.${k} must be a number, got ${describe(options[k])}`);
    }
  }
  if (options.surfaceOnly !== undefined && typeof options.surfaceOnly !== 'boolean') {
    throw optionError(`options.surfaceOnly must be true or false, got ${describe(options.surfaceOnly)}`);
  }
  const f = options.features;
  if (f !== undefined && typeof f !== 'boolean') {
    if (!isObject(f) || Array.isArray(f)) {
      throw optionError(`options.features must be true, false or { angle?, polylines? }, got ${describe(f)}`);
    }
    if (f.angle !== undefined && typeof f.angle !== 'number') throw optionError(`features.angle must be a number, got ${describe(f.angle)}`);
    if (f.polylines !== undefined && !Array.isArray(f.polylines)) {
      throw optionError(`features.polylines must be an array of polylines, got ${describe(f.polylines)}`);
    }
  }
  const m = options.manifold;
  if (m !== undefined && typeof m !== 'boolean' && m !== 'withBoundary') {
    throw optionError(`options.manifold must be true, false or 'withBoundary', got ${describe(m)}`);
  }
  const c = options.criteria;
  if (c !== undefined) {
    if (!isObject(c) || Array.isArray(c)) throw optionError(`options.criteria must be an object, got ${describe(c)}`);
    for (const k of NUMBER_CRITERIA) {
      if (c[k] !== undefined && typeof c[k] !== 'number') {
        throw optionError(`criteria.${k} must be a number, got ${describe(c[k])}`);
      }
    }
    for (const k of SIZE_CRITERIA) {
      const v = c[k];
      if (v === undefined || typeof v === 'number' || isSizingFunction(v)) continue;
      if (isSizingCode(v)) {
        checkSizingCode(k, v); // { source } or { module }: js/sizing.js
        continue;
      }
      if (!isObject(v) || typeof v.default !== 'number' || (v.bySubdomain !== undefined && !isObject(v.bySubdomain))) {
        throw optionError(
          `criteria.${k} must be a number, { default: number, bySubdomain: { "label": number, ... } }, ` +
            `a function (x, y, z) => size or { batch: (points, out) => void }, got ${describe(v)}`,
        );
      }
    }
  }
  return domainKind(options.domain);
}

/**
 * What in these options holds JavaScript functions (which cannot be posted to a worker):
 * `domain.function`, `criteria.cellSize`, ...; empty when nothing does.
 * @returns {string[]}
 */
export function functionsIn(options) {
  const found = [];
  const kind = domainKind(options.domain);
  if (CALLING_THREAD_KINDS.includes(kind)) found.push(`a { ${kind} } domain`);
  const c = options.criteria || {};
  for (const k of SIZE_CRITERIA) if (isSizingFunction(c[k])) found.push(`criteria.${k}`);
  return found;
}

/**
 * The kind of a domain object, after checking that it names exactly one kind and no unknown
 * keys.
 * @throws {Error}
 */
export function domainKind(domain) {
  // A loaded domain: a handle (js/loaded.js), or the `{ loaded: id }` a worker receives.
  if (isHandle(domain)) return 'handle';
  if (isObject(domain) && domain.loaded !== undefined && Object.keys(domain).length === 1) return 'loaded';
  if (!isObject(domain)) {
    throw optionError(`options.domain is required: one of ${DOMAIN_KINDS.map((k) => `{ ${k} }`).join(', ')}`);
  }
  const kinds = DOMAIN_KINDS.filter((k) => domain[k] !== undefined);
  if (kinds.length === 0) {
    throw optionError(`options.domain has none of: ${DOMAIN_KINDS.join(', ')}`);
  }
  if (kinds.length > 1) {
    throw optionError(`options.domain has ${kinds.join(' and ')}: give exactly one kind of domain`);
  }
  const kind = kinds[0];
  const allowed = DOMAIN_KEYS[kind];
  for (const k of Object.keys(domain)) {
    if (k !== kind && !allowed.includes(k)) {
      const known = [kind, ...allowed].join(', ');
      throw optionError(`unknown key domain.${k} for a { ${kind} } domain (known: ${known})`);
    }
  }
  if (kind === 'oracle' && isObject(domain.oracle)) {
    for (const k of Object.keys(domain.oracle)) {
      if (!ORACLE_KEYS.includes(k)) throw optionError(`unknown key domain.oracle.${k} (known: ${ORACLE_KEYS.join(', ')})`);
    }
  }
  return kind;
}

/** The base URL that relative `module` URLs are resolved against in this thread. */
export async function baseUrl() {
  if (typeof document !== 'undefined' && document.baseURI) return document.baseURI;
  if (isNode) {
    const { pathToFileURL } = await importNodeBuiltin('node:url');
    return pathToFileURL(process.cwd() + '/').href;
  }
  if (typeof location !== 'undefined') return location.href;
  return undefined;
}

/**
 * A `module` URL made absolute: relative URLs ('./f.js', '../f.js', '/f.js') against `base`
 * (the page, or Node's working directory), URLs with a scheme as they are, bare specifiers
 * ('pkg/f.js') as they are.
 */
export function absoluteModuleUrl(spec, base) {
  const s = spec instanceof URL ? spec.href : spec;
  if (typeof s !== 'string' || s === '') {
    throw optionError(`domain.module must be the URL of an ES module (a string or a URL), got ${describe(spec)}`);
  }
  if (/^[a-zA-Z][a-zA-Z0-9+.-]*:/.test(s)) return s;
  if (s.startsWith('./') || s.startsWith('../') || s.startsWith('/')) {
    return base === undefined ? s : new URL(s, base).href;
  }
  return s;
}

/**
 * Options ready to be posted to a worker: nothing may hold functions, and a `module` URL is
 * made absolute here (a worker would resolve it against its own URL).
 * @throws {DelmeshError} `INVALID_OPTION` for options that can only run in the calling thread
 */
export async function optionsForWorker(options) {
  const kind = checkOptions(options);
  const fns = functionsIn(options);
  if (fns.length > 0) {
    const domainFn = CALLING_THREAD_KINDS.includes(kind);
    const sizingFn = fns.length > (domainFn ? 1 : 0);
    throw optionError(
      `${fns.join(' and ')} ${fns.length > 1 ? 'hold' : domainFn ? 'holds' : 'is a'} JavaScript function${fns.length > 1 || domainFn ? 's' : ''}, ` +
        'which cannot be sent to a worker: ' +
        (domainFn ? 'give the code as { source } or { module } to mesh in a worker, or ' : '') +
        (sizingFn
          ? "give a sizing function as { source: 'return ...' } (the body of (x, y, z) => size) or as an export of an ES " +
            "module ({ module: url }, or { module: true } for the domain's module) to run it in the worker, or "
          : '') +
        'pass worker: false to mesh in this thread',
    );
  }
  const base = await baseUrl();
  const domainModule = kind === 'module' ? absoluteModuleUrl(options.domain.module, base) : kind === 'handle' ? handleModule(options.domain) : undefined;
  const criteria = sizingForWorker(options.criteria, SIZE_CRITERIA, domainModule, (u) => absoluteModuleUrl(u, base));
  if (kind !== 'module') return criteria === options.criteria ? options : { ...options, criteria };
  return { ...options, criteria, domain: { ...options.domain, module: domainModule } };
}

/**
 * Compiles `source`, the body of f(x, y, z).
 * @throws {Error} for a syntax error, or a Content-Security-Policy without 'unsafe-eval'
 */
function compileSource(source) {
  if (typeof source !== 'string') {
    throw optionError(`domain.source must be a string, the body of f(x, y, z), got ${describe(source)}`);
  }
  try {
    // eslint-disable-next-line no-new-func
    return new Function('x', 'y', 'z', source);
  } catch (e) {
    if (e instanceof SyntaxError) {
      throw optionError(`domain.source does not compile: ${e.message}`, e);
    }
    throw new DelmeshError(
      'UNSUPPORTED_ENVIRONMENT',
      `domain.source cannot be compiled here (${messageOf(e)}): it needs new Function, which a ` +
        "Content-Security-Policy without 'unsafe-eval' forbids; give the code as { module: url } instead",
      { cause: e },
    );
  }
}

async function importDomainModule(domain, base) {
  const url = absoluteModuleUrl(domain.module, base);
  let ns;
  try {
    ns = await import(/* @vite-ignore */ /* webpackIgnore: true */ url);
  } catch (e) {
    throw optionError(`domain.module: could not import ${url}: ${messageOf(e)}`, e);
  }
  const found = Object.keys(MODULE_EXPORTS).filter((k) => ns[k] !== undefined);
  if (found.length !== 1) {
    throw optionError(
      `domain.module ${url} must export exactly one of f, batch, label, labelBatch (as functions); ` +
        (found.length ? `it exports ${found.join(' and ')}` : `its exports are: ${Object.keys(ns).join(', ') || 'none'}`),
    );
  }
  const name = found[0];
  if (typeof ns[name] !== 'function') {
    throw optionError(`domain.module ${url}: its export ${name} must be a function, got ${describe(ns[name])}`);
  }
  return { url, name, fn: ns[name], boundingRadius: ns.boundingRadius, center: ns.center };
}

/**
 * Options for the binding, in the thread that meshes: `source` compiled, `module` imported.
 * The binding's messages name such a function as the caller wrote it: `name` says how ("the
 * `source` function", "the `f` function exported by URL").
 * @returns {Promise<object>}
 */
export async function optionsForBinding(options) {
  const kind = checkOptions(options);
  const d = options.domain;
  if (kind === 'handle') {
    throw optionError("options.domain is a loaded domain (mesher.load): it lives in its mesher's worker, mesh it with that mesher's mesh()");
  }
  if (options.criteria !== undefined) {
    // Sizing given as code ({ source }, { module }: js/sizing.js) becomes functions here.
    const base = await baseUrl();
    const domainModule = kind === 'module' ? absoluteModuleUrl(d.module, base) : undefined;
    const criteria = await sizingForBinding(options.criteria, SIZE_CRITERIA, domainModule, (u) => absoluteModuleUrl(u, base));
    if (criteria !== options.criteria) options = { ...options, criteria };
  }
  if (kind === 'source') {
    const f = compileSource(d.source);
    const { source: _, ...rest } = d;
    return { ...options, domain: { ...rest, function: f, name: 'the `source` function' } };
  }
  if (kind === 'module') {
    const mod = await importDomainModule(d, await baseUrl());
    const key = MODULE_EXPORTS[mod.name];
    const domain = { [key]: mod.fn, name: `the \`${mod.name}\` function exported by ${mod.url}` };
    const br = d.boundingRadius !== undefined ? d.boundingRadius : mod.boundingRadius;
    const center = d.center !== undefined ? d.center : mod.center;
    if (br !== undefined) domain.boundingRadius = br;
    if (center !== undefined) domain.center = center;
    return { ...options, domain };
  }
  return options;
}
