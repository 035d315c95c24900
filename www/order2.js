// What the viewer draws of a second-order result (`order: 2`): every 6-node boundary
// triangle as 4 flat triangles through its edge nodes, every feature edge as its 2 halves
// through its edge node. The tetrahedra stay as their corners (the cut view's faces are flat).

/**
 * A mesh object for `Viewer.setMesh` (fresh arrays): the vertices then the edge nodes as
 * positions, 4 triangles per 6-node triangle with its labels and subdomains, 2 feature edges
 * per 3-node line; the result itself when it is not second order.
 */
export function secondOrderView(r) {
  if (r.order !== 2 || r.triangles6.length !== 2 * r.triangles.length) return r;
  const nv = r.positions.length / 3;
  const ne = r.edgeNodes.length / 3;
  const positions = new Float64Array(3 * (nv + ne));
  positions.set(r.positions);
  positions.set(r.edgeNodes, 3 * nv);
  const nt = r.triangles.length / 3;
  const triangles = new Uint32Array(12 * nt);
  const triangleLabels = new Int32Array(4 * nt);
  const triangleSubdomains = new Int32Array(8 * nt);
  const t6 = r.triangles6;
  for (let t = 0; t < nt; t++) {
    // Corners v0 v1 v2, edge nodes e01 e12 e20: the corner triangles keep the orientation.
    const [v0, v1, v2, a, b, c] = [t6[6 * t], t6[6 * t + 1], t6[6 * t + 2], t6[6 * t + 3], t6[6 * t + 4], t6[6 * t + 5]];
    triangles.set([v0, a, c, a, v1, b, c, b, v2, a, b, c], 12 * t);
    for (let k = 0; k < 4; k++) {
      triangleLabels[4 * t + k] = r.triangleLabels[t];
      triangleSubdomains[8 * t + 2 * k] = r.triangleSubdomains[2 * t];
      triangleSubdomains[8 * t + 2 * k + 1] = r.triangleSubdomains[2 * t + 1];
    }
  }
  const vertexDimensions = new Uint8Array(nv + ne).fill(3);
  vertexDimensions.set(r.vertexDimensions);
  for (let t = 0; t < nt; t++) for (let j = 3; j < 6; j++) vertexDimensions[t6[6 * t + j]] = 2;
  let featureEdges = r.featureEdges;
  if (r.lines3.length === (3 * r.featureEdges.length) / 2) {
    const l3 = r.lines3;
    featureEdges = new Uint32Array((4 * l3.length) / 3);
    for (let e = 0; e < l3.length / 3; e++) {
      featureEdges.set([l3[3 * e], l3[3 * e + 2], l3[3 * e + 2], l3[3 * e + 1]], 4 * e);
      vertexDimensions[l3[3 * e + 2]] = 1;
    }
  }
  return {
    positions,
    vertexDimensions,
    tetrahedra: r.tetrahedra,
    tetrahedronLabels: r.tetrahedronLabels,
    triangles,
    triangleLabels,
    triangleSubdomains,
    featureEdges,
  };
}
