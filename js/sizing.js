// Sizing functions given as code, so that they can run in a worker: a size criterion
// (`facetSize`, `facetDistance`, `cellSize`, `edgeSize`, `edgeDistance`) may be
//
//   { source: 'return 0.05 + 0.05 * x * x' }   the body of (x, y, z) => size, compiled with
//                                              new Function in the thread that meshes
//   { module: true }                           the export of the domain's `module` named as
//                                              the criterion (`facetSize`, ...)
//   { module: url }                            the same export of another ES module
//   { module, export: 'name' }                 another export of that module
//
// An export is a function (x, y, z) => size (per point) or an object { batch: (points, out)
// => void } (a batch: the form criteria take), or, when the criterion's own name is not
// exported, a function named `<criterion>Batch` (`facetSizeBatch(points, out)`), a batch.
// The binding then sees plain functions, as if they had been given in this thread.

import { DelmeshError, messageOf, optionError } from './errors.js';

const isObject = (x) => x !== null && typeof x === 'object';

/** Is `v` a sizing field given as code (`{ source }` or `{ module }`)? */
export function isSizingCode(v) {
  return isObject(v) && !Array.isArray(v) && (v.source !== undefined || v.module !== undefined);
}

/**
 * Checks a `{ source }` or `{ module, export? }` criterion's shape.
 * @throws {DelmeshError} `INVALID_OPTION` naming the criterion
 */
export function checkSizingCode(name, v) {
  const keys = Object.keys(v);
  const kind = v.source !== undefined ? 'source' : 'module';
  const known = kind === 'source' ? ['source'] : ['module', 'export'];
  if (v.source !== undefined && v.module !== undefined) {
    throw optionError(`criteria.${name} has source and module: give one`);
  }
  for (const k of keys) {
    if (!known.includes(k)) throw optionError(`unknown key criteria.${name}.${k} (known: ${known.join(', ')})`);
  }
  if (kind === 'source' && typeof v.source !== 'string') {
    throw optionError(`criteria.${name}.source must be a string, the body of (x, y, z) => size (e.g. 'return 0.05 + 0.1 * Math.abs(x)')`);
  }
  if (kind === 'module') {
    const m = v.module;
    if (m !== true && !(typeof m === 'string' && m !== '') && !(m instanceof URL)) {
      throw optionError(`criteria.${name}.module must be true (the domain's module) or the URL of an ES module`);
    }
    if (v.export !== undefined && (typeof v.export !== 'string' || v.export === '')) {
      throw optionError(`criteria.${name}.export must be the name of an export of the module`);
    }
  }
}

/** The size criteria of `criteria` given as code: [name, value] pairs. */
function codeEntries(criteria, names) {
  if (!isObject(criteria)) return [];
  return names.filter((k) => isSizingCode(criteria[k])).map((k) => [k, criteria[k]]);
}

/**
 * Criteria ready for a worker: `{ module: true }` replaced by the domain's module URL
 * (`domainModule`, absolute; undefined when the domain has none), other module URLs made
 * absolute with `absolute`.
 * @throws {DelmeshError} `INVALID_OPTION` for `{ module: true }` without a domain module
 */
export function sizingForWorker(criteria, names, domainModule, absolute) {
  const entries = codeEntries(criteria, names);
  if (entries.length === 0) return criteria;
  const out = { ...criteria };
  for (const [k, v] of entries) {
    if (v.module === undefined) continue;
    out[k] = { ...v, module: moduleUrlOf(k, v, domainModule, absolute) };
  }
  return out;
}

function moduleUrlOf(name, v, domainModule, absolute) {
  if (v.module !== true) return absolute(v.module);
  if (domainModule === undefined) {
    throw optionError(
      `criteria.${name}: { module: true } takes the export ${v.export || name} of the domain's module, and this domain is ` +
        'not a { module } domain: give the module\'s URL, { module: url }',
    );
  }
  return domainModule;
}

function compileSizing(name, source) {
  try {
    // eslint-disable-next-line no-new-func
    return new Function('x', 'y', 'z', source);
  } catch (e) {
    if (e instanceof SyntaxError) throw optionError(`criteria.${name}.source does not compile: ${e.message}`, e);
    throw new DelmeshError(
      'UNSUPPORTED_ENVIRONMENT',
      `criteria.${name}.source cannot be compiled here (${messageOf(e)}): it needs new Function, which a ` +
        "Content-Security-Policy without 'unsafe-eval' forbids; export the function from a module ({ module: url }) instead",
      { cause: e },
    );
  }
}

/** The sizing function exported by `ns` for criterion `name`: a function or `{ batch }`. */
function exportedSizing(name, v, url, ns) {
  const key = v.export || name;
  const x = ns[key];
  if (typeof x === 'function') return x;
  if (isObject(x) && typeof x.batch === 'function') return { batch: x.batch };
  if (x === undefined && v.export === undefined && typeof ns[`${name}Batch`] === 'function') return { batch: ns[`${name}Batch`] };
  if (x === undefined) {
    throw optionError(
      `criteria.${name}: the module ${url} exports no ${key}${v.export === undefined ? ` (or ${name}Batch)` : ''}; ` +
        `its exports are: ${Object.keys(ns).join(', ') || 'none'}`,
    );
  }
  throw optionError(`criteria.${name}: the export ${key} of ${url} must be a function (x, y, z) => size or { batch: (points, out) => void }`);
}

/**
 * Criteria for the binding, in the thread that meshes: sources compiled, modules imported
 * (`{ module: true }` is the domain's module, `domainModule`: an absolute URL; other URLs
 * are made absolute with `absolute`).
 * @returns {Promise<object>}
 */
export async function sizingForBinding(criteria, names, domainModule, absolute) {
  const entries = codeEntries(criteria, names);
  if (entries.length === 0) return criteria;
  const out = { ...criteria };
  for (const [k, v] of entries) {
    if (v.source !== undefined) {
      out[k] = compileSizing(k, v.source);
      continue;
    }
    const url = moduleUrlOf(k, v, domainModule, absolute);
    let ns;
    try {
      ns = await import(/* @vite-ignore */ /* webpackIgnore: true */ url);
    } catch (e) {
      throw optionError(`criteria.${k}.module: could not import ${url}: ${messageOf(e)}`, e);
    }
    out[k] = exportedSizing(k, v, url, ns);
  }
  return out;
}
