// Where this code runs, and how it yields to the event loop. No delmesh logic.

/** True in Node.js (main thread or worker_threads), false in browsers and web workers. */
export const isNode =
  typeof process !== 'undefined' &&
  process.versions != null &&
  typeof process.versions.node === 'string' &&
  typeof window === 'undefined' &&
  typeof WorkerGlobalScope === 'undefined';

/**
 * Imports a Node.js built-in module. The specifier goes through a variable so that bundlers
 * building for browsers leave the call alone (it is never reached there).
 * @param {string} name e.g. 'node:fs/promises'
 */
export function importNodeBuiltin(name) {
  const specifier = name;
  return import(/* @vite-ignore */ /* webpackIgnore: true */ specifier);
}

let channel = null;
const waiting = [];

/**
 * Resolves on a later turn of the event loop, after pending messages, timers and input
 * events had their chance: `setImmediate` in Node, a MessageChannel message elsewhere (no
 * 4 ms clamp, unlike nested `setTimeout`).
 * @returns {Promise<void>}
 */
export function yieldToEventLoop() {
  if (typeof setImmediate === 'function') {
    return new Promise((resolve) => setImmediate(resolve));
  }
  if (typeof MessageChannel === 'function') {
    if (channel === null) {
      channel = new MessageChannel();
      channel.port1.onmessage = () => waiting.shift()();
    }
    return new Promise((resolve) => {
      waiting.push(resolve);
      channel.port2.postMessage(null);
    });
  }
  return new Promise((resolve) => setTimeout(resolve, 0));
}

/** Milliseconds from a monotonic clock. */
export function nowMs() {
  return typeof performance !== 'undefined' ? performance.now() : Date.now();
}
