// Meshes a sphere in a module worker (createMesher) and draws its surface triangles.
import { createMesher, version } from 'delmesh';

const status = document.getElementById('status');

function draw(result) {
  const ctx = document.getElementById('view').getContext('2d');
  const p = result.positions;
  const t = result.triangles;
  ctx.clearRect(0, 0, 480, 480);
  ctx.strokeStyle = '#246';
  ctx.lineWidth = 0.5;
  ctx.beginPath();
  for (let k = 0; k < t.length; k += 3) {
    // Front half only (z > 0), orthographic.
    if (p[3 * t[k] + 2] < 0) continue;
    for (let j = 0; j <= 3; j++) {
      const v = t[k + (j % 3)];
      const x = 240 + 200 * p[3 * v];
      const y = 240 - 200 * p[3 * v + 1];
      if (j === 0) ctx.moveTo(x, y);
      else ctx.lineTo(x, y);
    }
  }
  ctx.stroke();
}

async function main() {
  const t0 = performance.now();
  // One mesher for the page (its worker and the compiled wasm serve every call).
  const mesher = createMesher();
  const result = await mesher.mesh(
    {
      domain: { implicit: 'sphere' },
      criteria: { facetAngle: 30, facetSize: 0.05, facetDistance: 0.025, cellRadiusEdgeRatio: 2, cellSize: 0.05 },
      seed: 0,
    },
    { onProgress: (p) => (status.textContent = `${p.phase}: ${p.vertices} vertices`) },
  );
  draw(result);
  const s = ((performance.now() - t0) / 1000).toFixed(2);
  status.textContent = `delmesh ${await version()}: ${result.stats.vertices} vertices, ${result.tetrahedra.length / 4} tetrahedra, ${result.triangles.length / 3} surface triangles in ${s} s`;
  status.dataset.vertices = String(result.stats.vertices);
  status.dataset.state = 'done';
}

main().catch((e) => {
  status.textContent = `error: ${e.message}`;
  status.dataset.state = 'error';
});
