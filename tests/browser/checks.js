// Helpers of the in-page test scripts (page-tests.js, csp-tests.js): each check records
// { name, ok, detail } in `results`, which the script publishes as window.__results.

export const results = [];

/** Runs one named check; a throw (or rejection) records a failure with its message. */
export async function check(name, fn) {
  const t0 = performance.now();
  try {
    const detail = await fn();
    results.push({ name, ok: true, detail: `${detail || ''} (${(performance.now() - t0).toFixed(0)} ms)` });
  } catch (e) {
    results.push({ name, ok: false, detail: `${e && e.name}: ${e && e.message}\n${e && e.stack}` });
  }
}

export function assert(cond, message) {
  if (!cond) throw new Error(message);
}

/** The error a promise rejects with; throws when it resolves. */
export async function rejection(p) {
  try {
    await p;
  } catch (e) {
    return e;
  }
  throw new Error('expected a rejection');
}
