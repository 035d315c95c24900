// A sizing module for the browser tests: refuses to run in the page (no `document` in a worker).
export function cellSize(x) {
  if (typeof document !== 'undefined') throw new Error('the sizing module ran in the page');
  return 0.06 + 0.04 * Math.abs(x);
}
