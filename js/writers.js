// Mesh file writers over the result's typed arrays: Medit .mesh, VTK .vtu (ASCII), OFF and
// binary STL. They produce exactly the bytes of the Rust writers in src/io/ (a test compares
// them on several meshes), so that a result that came out of a worker, whose wasm state is
// gone, can still be written synchronously on the main thread.
//
// Numbers are printed as Rust's `Display` prints them: the shortest decimal that reads back
// to the same double (as JavaScript's `String(x)`), but never in exponent notation.

/** @param {number} x */
export function formatF64(x) {
  if (x === 0) return Object.is(x, -0) ? '-0' : '0';
  if (Number.isNaN(x)) return 'NaN';
  if (!Number.isFinite(x)) return x > 0 ? 'inf' : '-inf';
  const s = String(x);
  const e = s.indexOf('e');
  if (e < 0) return s;
  // d[.ddd]e±n -> plain decimal.
  let mant = s.slice(0, e);
  const exp = Number(s.slice(e + 1));
  let sign = '';
  if (mant[0] === '-') {
    sign = '-';
    mant = mant.slice(1);
  }
  const dot = mant.indexOf('.');
  const digits = dot < 0 ? mant : mant.slice(0, dot) + mant.slice(dot + 1);
  const point = (dot < 0 ? mant.length : dot) + exp; // digits before the decimal point
  if (point <= 0) return sign + '0.' + '0'.repeat(-point) + digits;
  if (point >= digits.length) return sign + digits + '0'.repeat(point - digits.length);
  return sign + digits.slice(0, point) + '.' + digits.slice(point);
}

// ASCII text written straight into a growing byte buffer: integers digit by digit, other
// text char by char (all of it ASCII). Several times faster than building strings.
class ByteSink {
  constructor(capacity) {
    this.buf = new Uint8Array(Math.max(1024, capacity));
    this.n = 0;
  }
  reserve(k) {
    if (this.n + k > this.buf.length) {
      const b = new Uint8Array(Math.max(2 * this.buf.length, this.n + k));
      b.set(this.buf.subarray(0, this.n));
      this.buf = b;
    }
  }
  /** Text, ASCII only. */
  str(s) {
    this.reserve(s.length);
    const b = this.buf;
    let n = this.n;
    for (let i = 0; i < s.length; i++) b[n++] = s.charCodeAt(i);
    this.n = n;
  }
  /** A signed 32-bit or unsigned integer, in decimal. */
  int(x) {
    this.reserve(11);
    const b = this.buf;
    if (x < 0) {
      b[this.n++] = 45; // '-'
      x = -x;
    }
    if (x < 10) {
      b[this.n++] = 48 + x;
      return;
    }
    let digits = 1;
    for (let y = x; y >= 10; y = Math.floor(y / 10)) digits++;
    let n = this.n + digits;
    this.n = n;
    while (x >= 10) {
      const q = Math.floor(x / 10);
      b[--n] = 48 + (x - 10 * q);
      x = q;
    }
    b[--n] = 48 + x;
  }
  f64(x) {
    this.str(formatF64(x));
  }
  /** ' ' */
  sp() {
    this.reserve(1);
    this.buf[this.n++] = 32;
  }
  /** '\n' */
  nl() {
    this.reserve(1);
    this.buf[this.n++] = 10;
  }
  bytes() {
    return this.buf.slice(0, this.n);
  }
}

/**
 * @typedef {object} MeshArrays
 * @property {Float64Array} positions
 * @property {Uint8Array} vertexDimensions
 * @property {Uint32Array} tetrahedra
 * @property {Int32Array} tetrahedronLabels
 * @property {Uint32Array} triangles
 * @property {Int32Array} triangleSubdomains
 * @property {Int32Array} triangleLabels
 */

/**
 * Medit `.mesh` (ASCII, version 2): `Vertices` (reference = vertex dimension), `Triangles`
 * (reference = patch id), `Tetrahedra` (reference = subdomain), 1-based.
 * @param {MeshArrays} m
 */
export function toMedit(m) {
  const p = m.positions;
  const nv = p.length / 3;
  const t = m.triangles;
  const nf = t.length / 3;
  const c = m.tetrahedra;
  const nt = c.length / 4;
  const s = new ByteSink(64 * nv + 24 * nf + 32 * nt + 128);
  s.str(`MeshVersionFormatted 2\nDimension 3\nVertices\n${nv}\n`);
  for (let i = 0; i < nv; i++) {
    s.f64(p[3 * i]), s.sp(), s.f64(p[3 * i + 1]), s.sp(), s.f64(p[3 * i + 2]), s.sp();
    s.int(m.vertexDimensions[i]), s.nl();
  }
  if (nf > 0) {
    s.str(`Triangles\n${nf}\n`);
    for (let k = 0; k < nf; k++) {
      s.int(t[3 * k] + 1), s.sp(), s.int(t[3 * k + 1] + 1), s.sp(), s.int(t[3 * k + 2] + 1), s.sp();
      s.int(m.triangleLabels[k]), s.nl();
    }
  }
  if (nt > 0) {
    s.str(`Tetrahedra\n${nt}\n`);
    for (let k = 0; k < nt; k++) {
      s.int(c[4 * k] + 1), s.sp(), s.int(c[4 * k + 1] + 1), s.sp(), s.int(c[4 * k + 2] + 1), s.sp();
      s.int(c[4 * k + 3] + 1), s.sp(), s.int(m.tetrahedronLabels[k]), s.nl();
    }
  }
  s.str('End\n');
  return s.bytes();
}

/**
 * VTK XML unstructured grid (ASCII): the tetrahedra (type 10), then the triangles (type 5);
 * cell data `subdomain` and `patch`, point data `dimension`.
 * @param {MeshArrays} m
 */
export function toVtu(m) {
  const p = m.positions;
  const nv = p.length / 3;
  const c = m.tetrahedra;
  const nt = c.length / 4;
  const t = m.triangles;
  const nf = t.length / 3;
  const s = new ByteSink(64 * nv + 48 * nt + 40 * nf + 1024);
  s.str(
    '<?xml version="1.0"?>\n<VTKFile type="UnstructuredGrid" version="0.1" byte_order="LittleEndian">\n<UnstructuredGrid>\n' +
      `<Piece NumberOfPoints="${nv}" NumberOfCells="${nt + nf}">\n` +
      '<Points>\n<DataArray type="Float64" NumberOfComponents="3" format="ascii">\n',
  );
  for (let i = 0; i < nv; i++) {
    s.f64(p[3 * i]), s.sp(), s.f64(p[3 * i + 1]), s.sp(), s.f64(p[3 * i + 2]), s.nl();
  }
  s.str('</DataArray>\n</Points>\n<Cells>\n<DataArray type="Int64" Name="connectivity" format="ascii">\n');
  for (let k = 0; k < nt; k++) {
    s.int(c[4 * k]), s.sp(), s.int(c[4 * k + 1]), s.sp(), s.int(c[4 * k + 2]), s.sp(), s.int(c[4 * k + 3]), s.nl();
  }
  for (let k = 0; k < nf; k++) {
    s.int(t[3 * k]), s.sp(), s.int(t[3 * k + 1]), s.sp(), s.int(t[3 * k + 2]), s.nl();
  }
  s.str('</DataArray>\n<DataArray type="Int64" Name="offsets" format="ascii">\n');
  let off = 0;
  for (let k = 0; k < nt; k++) s.int((off += 4)), s.nl();
  for (let k = 0; k < nf; k++) s.int((off += 3)), s.nl();
  s.str('</DataArray>\n<DataArray type="UInt8" Name="types" format="ascii">\n');
  for (let k = 0; k < nt; k++) s.str('10\n');
  for (let k = 0; k < nf; k++) s.str('5\n');
  s.str('</DataArray>\n</Cells>\n<CellData Scalars="subdomain">\n<DataArray type="Int32" Name="subdomain" format="ascii">\n');
  for (let k = 0; k < nt; k++) s.int(m.tetrahedronLabels[k]), s.nl();
  for (let k = 0; k < nf; k++) s.int(m.triangleSubdomains[2 * k]), s.nl();
  s.str('</DataArray>\n<DataArray type="Int32" Name="patch" format="ascii">\n');
  for (let k = 0; k < nt; k++) s.str('0\n');
  for (let k = 0; k < nf; k++) s.int(m.triangleLabels[k]), s.nl();
  s.str('</DataArray>\n</CellData>\n<PointData>\n<DataArray type="UInt8" Name="dimension" format="ascii">\n');
  for (let i = 0; i < nv; i++) s.int(m.vertexDimensions[i]), s.nl();
  s.str('</DataArray>\n</PointData>\n</Piece>\n</UnstructuredGrid>\n</VTKFile>\n');
  return s.bytes();
}

/** The triangles and the vertices they use, renumbered in order of first use. */
function surfaceOnly(m) {
  const map = new Int32Array(m.positions.length / 3).fill(-1);
  const pts = [];
  const tris = new Uint32Array(m.triangles.length);
  for (let k = 0; k < m.triangles.length; k++) {
    const v = m.triangles[k];
    if (map[v] < 0) {
      map[v] = pts.length / 3;
      pts.push(m.positions[3 * v], m.positions[3 * v + 1], m.positions[3 * v + 2]);
    }
    tris[k] = map[v];
  }
  return { pts, tris };
}

/**
 * OFF: the boundary and interface triangles, with only the vertices they use.
 * @param {MeshArrays} m
 */
export function toOff(m) {
  const { pts, tris } = surfaceOnly(m);
  const s = new ByteSink(64 * (pts.length / 3) + 24 * (tris.length / 3) + 64);
  s.str(`OFF\n${pts.length / 3} ${tris.length / 3} 0\n`);
  for (let i = 0; i < pts.length; i += 3) {
    s.f64(pts[i]), s.sp(), s.f64(pts[i + 1]), s.sp(), s.f64(pts[i + 2]), s.nl();
  }
  for (let k = 0; k < tris.length; k += 3) {
    s.str('3 '), s.int(tris[k]), s.sp(), s.int(tris[k + 1]), s.sp(), s.int(tris[k + 2]), s.nl();
  }
  return s.bytes();
}

/**
 * Binary STL of the boundary and interface triangles, normals from the vertex order.
 * @param {MeshArrays} m
 */
export function toStl(m) {
  const p = m.positions;
  const t = m.triangles;
  const nt = t.length / 3;
  const bytes = new Uint8Array(84 + 50 * nt);
  bytes.set(new TextEncoder().encode('binary STL written by delmesh'));
  const view = new DataView(bytes.buffer);
  view.setUint32(80, nt, true);
  let o = 84;
  const f32 = (x) => {
    view.setFloat32(o, x, true);
    o += 4;
  };
  for (let k = 0; k < nt; k++) {
    const a = 3 * t[3 * k];
    const b = 3 * t[3 * k + 1];
    const c = 3 * t[3 * k + 2];
    const ux = p[b] - p[a], uy = p[b + 1] - p[a + 1], uz = p[b + 2] - p[a + 2];
    const vx = p[c] - p[a], vy = p[c + 1] - p[a + 1], vz = p[c + 2] - p[a + 2];
    // glam's cross and normalize_or_zero, operation for operation.
    let nx = uy * vz - vy * uz;
    let ny = uz * vx - vz * ux;
    let nz = ux * vy - vx * uy;
    const rcp = 1 / Math.sqrt(nx * nx + ny * ny + nz * nz);
    if (Number.isFinite(rcp) && rcp > 0) {
      nx *= rcp;
      ny *= rcp;
      nz *= rcp;
    } else {
      nx = ny = nz = 0;
    }
    f32(nx); f32(ny); f32(nz);
    for (const q of [a, b, c]) {
      f32(p[q]); f32(p[q + 1]); f32(p[q + 2]);
    }
    o += 2; // attribute byte count, 0
  }
  return bytes;
}
