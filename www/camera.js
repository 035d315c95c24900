// The viewer's camera: an orbit (yaw, pitch, distance) around a target, with z or y up, and
// its view and projection matrices (column-major, as WebGL wants). Shared by the page's
// Viewer (controls, panning) and the render worker (drawing), so that both compute the same.

export function perspective(fovy, aspect, near, far) {
  const f = 1 / Math.tan(fovy / 2);
  const nf = 1 / (near - far);
  return new Float32Array([f / aspect, 0, 0, 0, 0, f, 0, 0, 0, 0, (far + near) * nf, -1, 0, 0, 2 * far * near * nf, 0]);
}

export function lookAt(eye, target, up) {
  let zx = eye[0] - target[0], zy = eye[1] - target[1], zz = eye[2] - target[2];
  let l = Math.hypot(zx, zy, zz) || 1;
  zx /= l; zy /= l; zz /= l;
  let xx = up[1] * zz - up[2] * zy, xy = up[2] * zx - up[0] * zz, xz = up[0] * zy - up[1] * zx;
  l = Math.hypot(xx, xy, xz) || 1;
  xx /= l; xy /= l; xz /= l;
  const yx = zy * xz - zz * xy, yy = zz * xx - zx * xz, yz = zx * xy - zy * xx;
  return new Float32Array([
    xx, yx, zx, 0,
    xy, yy, zy, 0,
    xz, yz, zz, 0,
    -(xx * eye[0] + xy * eye[1] + xz * eye[2]),
    -(yx * eye[0] + yy * eye[1] + yz * eye[2]),
    -(zx * eye[0] + zy * eye[1] + zz * eye[2]),
    1,
  ]);
}

/**
 * The view and projection matrices of `camera` (`{ yaw, pitch, dist, target, fov }`) with
 * `up` ('z' or 'y') for a mesh of bounding radius `radius`.
 */
export function cameraMatrices(camera, up, radius, aspect) {
  const c = camera;
  // The orbit in a frame whose third axis is up, mapped to the world: z up as it is, y up
  // by the rotation (a, b, c) -> (b, c, a).
  const f = [c.dist * Math.cos(c.pitch) * Math.cos(c.yaw), c.dist * Math.cos(c.pitch) * Math.sin(c.yaw), c.dist * Math.sin(c.pitch)];
  const yUp = up === 'y';
  const off = yUp ? [f[1], f[2], f[0]] : f;
  const eye = [c.target[0] + off[0], c.target[1] + off[1], c.target[2] + off[2]];
  const view = lookAt(eye, c.target, yUp ? [0, 1, 0] : [0, 0, 1]);
  const near = Math.max(c.dist - 2 * radius, c.dist * 0.01);
  const proj = perspective(c.fov, aspect, near, c.dist + 2 * radius + Math.hypot(...c.target));
  return { view, proj };
}
