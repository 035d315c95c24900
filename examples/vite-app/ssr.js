// Server-side rendering with delmesh: `vite build --ssr ssr.js`, then `node dist-ssr/ssr.js`
// (or import render() from a server). In Node the mesh is made in the calling thread.
import { mesh, version } from 'delmesh';

export async function render() {
  const r = await mesh({
    domain: { implicit: 'sphere' },
    criteria: { facetAngle: 30, facetSize: 0.1, facetDistance: 0.02, cellRadiusEdgeRatio: 2, cellSize: 0.1 },
  });
  return `<p data-vertices="${r.stats.vertices}">delmesh ${await version()}: ${r.stats.vertices} vertices, ${r.tetrahedra.length / 4} tetrahedra</p>`;
}

if (import.meta.url === `file://${process.argv[1]}`) console.log(await render());
