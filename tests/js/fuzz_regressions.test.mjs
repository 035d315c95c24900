// Inputs that crashed the js_options fuzz target (fuzz/js_options.mjs): each must now be
// rejected with a DelmeshError naming the option, not an internal TypeError. The first two are
// kept in tests/data/bad/ as the fuzzer wrote them (JSON, special numbers spelled <...>).

import test from 'node:test';
import assert from 'node:assert/strict';
import { readFileSync } from 'node:fs';
import { join } from 'node:path';
import { mesh, DelmeshError } from '../../js/index.js';
import { ROOT } from './helpers.mjs';

function bad(name) {
  const text = readFileSync(join(ROOT, 'tests', 'data', 'bad', name), 'utf8');
  const special = { '<undefined>': undefined, '<NaN>': NaN, '<Infinity>': Infinity, '<-Infinity>': -Infinity, '<-0>': -0 };
  return JSON.parse(text, (k, v) => (v && Array.isArray(v.Uint8Array) ? new Uint8Array(v.Uint8Array) : typeof v === 'string' && Object.hasOwn(special, v) ? special[v] : v));
}

async function rejectsWithError(options, re) {
  await assert.rejects(mesh(options), (e) => {
    assert.ok(e instanceof DelmeshError, `${e.name}: ${e.message}`);
    assert.ok(['INVALID_OPTION', 'INVALID_INPUT'].includes(e.code), `code ${e.code}: ${e.message}`);
    assert.match(e.message, re);
    return true;
  });
}

test('an option whose toString is not a function is reported, not a TypeError', async () => {
  await rejectsWithError(bad('js_options_object_with_bad_tostring.json'), /must be a number, got an object/);
});

test('an oracle without bbox is reported, not a TypeError from Array.from', async () => {
  await rejectsWithError(bad('js_options_oracle_without_bbox.json'), /oracle.bbox must be/);
  await rejectsWithError({ domain: { oracle: { bbox: null, isInDomainBatch: () => {} } } }, /oracle.bbox must be/);
});

test('an option whose prototype is a typed array is reported (an input JSON cannot hold)', async () => {
  // Found as { __proto__: Uint8Array } in a mutated options object.
  const odd = Object.create(new Uint8Array(2));
  await rejectsWithError({ domain: { implicit: 'sphere' }, seed: odd }, /options.seed must be a number, got an object/);
});
