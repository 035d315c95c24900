// Per-tetrahedron data for the viewer, computed in plain typed-array loops: the minimum
// dihedral angle of each tetrahedron, and bounding boxes. Long loops run in chunks with
// yields in between, so that a million tetrahedra do not freeze the page.

/**
 * Minimum dihedral angle, in degrees, of tetrahedra `start` to `end` (exclusive), written to
 * `out[start..end]`.
 *
 * With outward face normals n_i (face opposite vertex i), the dihedral angle at the edge
 * shared by faces i and j is acos(-n_i . n_j / (|n_i| |n_j|)); the smallest angle has the
 * largest cosine, so one acos per tetrahedron suffices. A flat tetrahedron gets 0.
 *
 * @param {Float64Array | Float32Array} p positions, stride 3
 * @param {Uint32Array} t tetrahedra, stride 4
 * @param {Float32Array} out one angle per tetrahedron
 */
export function minDihedralAngles(p, t, out, start = 0, end = t.length >> 2) {
  const n = new Float64Array(12);
  for (let k = start; k < end; k++) {
    const i0 = 3 * t[4 * k];
    const i1 = 3 * t[4 * k + 1];
    const i2 = 3 * t[4 * k + 2];
    const i3 = 3 * t[4 * k + 3];
    const ax = p[i0], ay = p[i0 + 1], az = p[i0 + 2];
    const bx = p[i1] - ax, by = p[i1 + 1] - ay, bz = p[i1 + 2] - az;
    const cx = p[i2] - ax, cy = p[i2 + 1] - ay, cz = p[i2 + 2] - az;
    const dx = p[i3] - ax, dy = p[i3 + 1] - ay, dz = p[i3 + 2] - az;
    // Six times the signed volume: its sign orients every normal outward.
    const vol = bx * (cy * dz - cz * dy) - by * (cx * dz - cz * dx) + bz * (cx * dy - cy * dx);
    if (!(Math.abs(vol) > 0)) {
      out[k] = 0;
      continue;
    }
    const s = vol > 0 ? 1 : -1;
    // Face opposite a (b, c, d): (c - b) x (d - b), outward for a positive tetrahedron.
    const ebx = cx - bx, eby = cy - by, ebz = cz - bz;
    const fbx = dx - bx, fby = dy - by, fbz = dz - bz;
    n[0] = s * (eby * fbz - ebz * fby);
    n[1] = s * (ebz * fbx - ebx * fbz);
    n[2] = s * (ebx * fby - eby * fbx);
    // Face opposite b (a, c, d): d x c (a at the origin).
    n[3] = s * (dy * cz - dz * cy);
    n[4] = s * (dz * cx - dx * cz);
    n[5] = s * (dx * cy - dy * cx);
    // Face opposite c (a, b, d): b x d.
    n[6] = s * (by * dz - bz * dy);
    n[7] = s * (bz * dx - bx * dz);
    n[8] = s * (bx * dy - by * dx);
    // Face opposite d (a, b, c): c x b.
    n[9] = s * (cy * bz - cz * by);
    n[10] = s * (cz * bx - cx * bz);
    n[11] = s * (cx * by - cy * bx);
    for (let f = 0; f < 12; f += 3) {
      const l = Math.sqrt(n[f] * n[f] + n[f + 1] * n[f + 1] + n[f + 2] * n[f + 2]) || 1;
      n[f] /= l;
      n[f + 1] /= l;
      n[f + 2] /= l;
    }
    let best = -1;
    for (let f = 0; f < 12; f += 3) {
      for (let g = f + 3; g < 12; g += 3) {
        const c = -(n[f] * n[g] + n[f + 1] * n[g + 1] + n[f + 2] * n[g + 2]);
        if (c > best) best = c;
      }
    }
    out[k] = (Math.acos(Math.min(1, Math.max(-1, best))) * 180) / Math.PI;
  }
  return out;
}

/** Resolves on a later turn of the event loop (a MessageChannel message: no timer clamp). */
export function nextTurn() {
  return new Promise((resolve) => {
    const ch = new MessageChannel();
    ch.port1.onmessage = () => {
      ch.port1.close();
      resolve();
    };
    ch.port2.postMessage(null);
  });
}

/**
 * `minDihedralAngles` over all tetrahedra, in chunks of about 8 ms with a yield after each.
 * @param {() => boolean} [stale] polled between chunks: true stops the work (returns null)
 * @returns {Promise<Float32Array | null>}
 */
export async function computeMinDihedral(positions, tetrahedra, stale = () => false) {
  const count = tetrahedra.length >> 2;
  const out = new Float32Array(count);
  let chunk = 20000;
  for (let start = 0; start < count; ) {
    const t0 = performance.now();
    const end = Math.min(count, start + chunk);
    minDihedralAngles(positions, tetrahedra, out, start, end);
    start = end;
    const dt = performance.now() - t0;
    if (dt > 0.5) chunk = Math.max(1000, Math.min(1 << 20, Math.round((chunk * 8) / dt)));
    if (start < count) {
      await nextTurn();
      if (stale()) return null;
    }
  }
  return out;
}

/** How many values of `q` are below `threshold`. */
export function countBelow(q, threshold) {
  let n = 0;
  for (let i = 0; i < q.length; i++) if (q[i] < threshold) n++;
  return n;
}

/** `[minX, minY, minZ, maxX, maxY, maxZ]` of positions (stride 3); null when empty. */
export function boundingBox(p) {
  if (p.length < 3) return null;
  let x0 = Infinity, y0 = Infinity, z0 = Infinity, x1 = -Infinity, y1 = -Infinity, z1 = -Infinity;
  for (let i = 0; i < p.length; i += 3) {
    const x = p[i], y = p[i + 1], z = p[i + 2];
    if (x < x0) x0 = x;
    if (x > x1) x1 = x;
    if (y < y0) y0 = y;
    if (y > y1) y1 = y;
    if (z < z0) z0 = z;
    if (z > z1) z1 = z;
  }
  return [x0, y0, z0, x1, y1, z1];
}
