// Error types of the JavaScript API.

/**
 * The run stopped at `maxVertices` or `timeLimit` before the criteria were met. `result`
 * holds the partial mesh, shaped like a normal result.
 */
export class BudgetExceededError extends Error {
  /**
   * @param {string} message the binding's message (which budget, how to raise it)
   * @param {import('./result.js').MeshResult} result the partial mesh
   */
  constructor(message, result) {
    super(message);
    this.name = 'BudgetExceededError';
    this.result = result;
  }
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
