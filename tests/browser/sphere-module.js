// A module domain for the browser tests: the unit sphere as a batch function.
export const boundingRadius = 2;
export function batch(p, out) {
  for (let i = 0; i < out.length; i++) out[i] = p[3 * i] ** 2 + p[3 * i + 1] ** 2 + p[3 * i + 2] ** 2 - 1;
}
