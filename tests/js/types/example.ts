// Type-checked (tsc --noEmit, strict) against the installed package by tests/js/pack.test.mjs.
import { mesh, createMesher, version, implicitShapes, BudgetExceededError, MeshResult } from 'delmesh';
import type { MeshOptions, Progress, Domain, Criteria } from 'delmesh';

const criteria: Criteria = { facetAngle: 30, facetSize: 0.05, facetDistance: 0.025, cellRadiusEdgeRatio: 2, cellSize: { default: 0.05, bySubdomain: { '2': 0.02 } } };

async function main(): Promise<void> {
  const v: string = await version();
  const shapes: string[] = await implicitShapes();
  const ac = new AbortController();
  const result: MeshResult = await mesh(
    { domain: { implicit: 'sphere' }, criteria, seed: 0, surfaceOnly: false, maxVertices: 100000, timeLimit: 10 },
    {
      onProgress: (p: Progress) => console.log(p.phase, p.vertices, p.facets, p.cells, p.queueFacets, p.queueCells, p.elapsedS),
      onWarning: (m: string) => console.warn(m),
      signal: ac.signal,
      worker: true,
    },
  );
  const pos: Float64Array = result.positions;
  const f32: Float32Array = result.positionsF32();
  const dims: Uint8Array = result.vertexDimensions;
  const tets: Uint32Array = result.tetrahedra;
  const tetLabels: Int32Array = result.tetrahedronLabels;
  const tris: Uint32Array = result.triangles;
  const sides: Int32Array = result.triangleSubdomains;
  const patches: Int32Array = result.triangleLabels;
  const bytes: Uint8Array[] = [result.toMedit(), result.toVtu(), result.toOff(), result.toStl(), result.toMsh(), result.toMsh({ binary: true })];
  const n: number = result.stats.vertices + result.stats.boundaryFacets + result.stats.cells + result.stats.wasmMemoryMb;
  const minAngle: number | null = result.stats.minDihedralDeg;
  console.log(v, shapes, pos, f32, dims, tets, tetLabels, tris, sides, patches, bytes, n, minAngle);

  const domains: Domain[] = [
    { function: (x, y, z) => x * x + y * y + z * z - 1, boundingRadius: 2 },
    { batch: (p, out) => { out[0] = p[0]; }, boundingRadius: 2, center: [0, 0, 0] },
    { label: () => 1, boundingRadius: 2 },
    { labelBatch: (_p, out) => out.fill(1), boundingRadius: 2 },
    { source: 'return x*x + y*y + z*z - 1', boundingRadius: 2 },
    { module: new URL('./f.js', 'https://example.invalid/') },
    { oracle: { bbox: [-1, -1, -1, 1, 1, 1], isInDomainBatch: (_p, out) => out.fill(1), intersectSegment: () => null, initialPoints: () => [[1, 0, 0]] } },
  ];
  const opts: MeshOptions = { domain: domains[0] };

  const m = createMesher({ abortGraceMs: 500 });
  try {
    await m.mesh(opts, { onProgress: () => {} });
  } catch (e) {
    if (e instanceof BudgetExceededError) {
      const partial: MeshResult = e.result;
      console.log(partial.stats.complete);
    }
  } finally {
    m.terminate();
  }

  // @ts-expect-error: the shape's name is a string
  await mesh({ domain: { implicit: 1 } });
  // @ts-expect-error: criteria are numbers
  await mesh({ domain: { implicit: 'sphere' }, criteria: { facetAngle: '30' } });
  // @ts-expect-error: a function domain needs its bounding radius
  await mesh({ domain: { function: (x: number) => x } });
  // @ts-expect-error: onProgress is a function
  await mesh({ domain: { implicit: 'sphere' } }, { onProgress: 1 });
}

void main();
