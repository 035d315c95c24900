// Error types of the JavaScript API. Every rejection of `mesh()` is a `DelmeshError` with a
// stable `code` (docs/js.md, "Errors"), except a cancelled run's, which is a DOMException named
// `AbortError` (as `fetch` rejects). Codes come from Rust as data (the binding's errors carry
// `code` and `details`: src/wasm/errors.rs); nothing here reads a message to classify it.

/** Every code a `DelmeshError` can have. */
export const ERROR_CODES = Object.freeze([
  'INVALID_OPTION',
  'INVALID_INPUT',
  'CALLBACK_FAILED',
  'NO_SURFACE',
  'BUDGET_EXCEEDED',
  'WORKER_FAILED',
  'TERMINATED',
  'UNSUPPORTED_ENVIRONMENT',
  'INTERNAL',
]);

/**
 * An error of a delmesh run: `code` says what kind (one of ERROR_CODES), the message what was
 * wrong and how to fix it; `details` carries data for some codes (a failed sizing function:
 * `{ criterion, point, value? }`).
 */
export class DelmeshError extends Error {
  /**
   * @param {string} code one of ERROR_CODES
   * @param {string} message
   * @param {{ cause?: unknown, details?: object }} [extra]
   */
  constructor(code, message, extra = {}) {
    super(message, extra.cause !== undefined ? { cause: extra.cause } : undefined);
    this.name = 'DelmeshError';
    this.code = code;
    if (extra.details !== undefined) this.details = extra.details;
  }
}

/**
 * The run stopped at `maxVertices`, `timeLimit` or `maxMemoryMb` before the criteria were met. `result`
 * holds the partial mesh, shaped like a normal result. Its code is `BUDGET_EXCEEDED`.
 */
export class BudgetExceededError extends DelmeshError {
  /**
   * @param {string} message the binding's message (which budget, how to raise it)
   * @param {import('./result.js').MeshResult} result the partial mesh
   */
  constructor(message, result) {
    super('BUDGET_EXCEEDED', message);
    this.name = 'BudgetExceededError';
    this.result = result;
  }
}

/** An invalid option (the message names it). */
export function optionError(message, cause) {
  return new DelmeshError('INVALID_OPTION', message, { cause });
}

/**
 * A `DelmeshError` from what the binding (or a worker's error message) carried: its `code`
 * and `details` as they are. A value without a code did not come from delmesh's Rust side:
 * an exception that escaped it is a bug (`INTERNAL`).
 * @param {unknown} e a thrown value, or `{ message, code, details }` from a worker
 * @param {unknown} [cause]
 */
export function fromBinding(e, cause = e) {
  const code = e && typeof e.code === 'string' && ERROR_CODES.includes(e.code) ? e.code : 'INTERNAL';
  const details = e && typeof e.details === 'object' && e.details !== null ? e.details : undefined;
  return new DelmeshError(code, messageOf(e), { cause, details });
}

/**
 * The rejection of a cancelled run: a DOMException named `AbortError` (as `fetch` rejects),
 * with the signal's reason as `cause` when it has one of its own, and, when the run was
 * cancelled during the optimization stages, the mesh as it was then as `result` (complete
 * and valid: every step leaves a valid mesh).
 * @param {AbortSignal | undefined} signal
 * @param {string} [detail]
 * @param {import('./result.js').MeshResult} [result]
 */
export function abortError(signal, detail, result) {
  const e = new DOMException(detail ? `meshing was aborted: ${detail}` : 'meshing was aborted', 'AbortError');
  const reason = signal && signal.reason;
  if (reason !== undefined && !(reason instanceof DOMException && reason.name === 'AbortError')) {
    try {
      Object.defineProperty(e, 'cause', { value: reason, configurable: true, writable: true });
    } catch {
      // A frozen DOMException in some engine: the reason is only lost, not the rejection.
    }
  }
  if (result !== undefined) {
    try {
      Object.defineProperty(e, 'result', { value: result, configurable: true, writable: true, enumerable: true });
    } catch {
      // As above.
    }
  }
  return e;
}

/** A thrown value's message. */
export function messageOf(e) {
  if (e && typeof e === 'object' && typeof e.message === 'string') return e.message;
  return String(e);
}
