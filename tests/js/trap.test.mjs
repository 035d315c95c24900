// A trap in the calling thread (a Rust panic: a bug) rejects with an internal-error message,
// and later in-thread runs reject rather than use a wasm instance in an unknown state; a
// worker still works. Its own file: node --test gives each file a process, and this one
// leaves its wasm instance unusable on purpose.

import test from 'node:test';
import assert from 'node:assert/strict';
import { mesh } from '../../js/index.js';
import { Mesher } from '../../pkg/delmesh.js';
import { COARSE, checkResult, rejection } from './helpers.mjs';

test('a trap poisons this thread, not the workers', async () => {
  checkResult(assert, await mesh({ domain: { implicit: 'sphere' }, criteria: COARSE }));
  const step = Mesher.prototype.step;
  Mesher.prototype.step = () => {
    throw new WebAssembly.RuntimeError('unreachable');
  };
  try {
    const e = await rejection(mesh({ domain: { implicit: 'sphere' }, criteria: COARSE }));
    assert.match(e.message, /internal error, the WebAssembly module trapped: unreachable/);
    assert.match(e.message, /please report it/);
  } finally {
    Mesher.prototype.step = step;
  }
  const e = await rejection(mesh({ domain: { implicit: 'sphere' }, criteria: COARSE }));
  assert.match(e.message, /unusable after an internal error/);
  assert.match(e.message, /worker: true/);
  checkResult(assert, await mesh({ domain: { implicit: 'sphere' }, criteria: COARSE }, { worker: true }));
});
