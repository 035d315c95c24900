// WebGL2 helpers of the demo's renderer (www/render.js): compiling and linking programs with
// their uniforms, uploading arrays as textures without copies, telling a software renderer.

function compile(gl, type, src) {
  const s = gl.createShader(type);
  gl.shaderSource(s, src);
  gl.compileShader(s);
  if (!gl.getShaderParameter(s, gl.COMPILE_STATUS)) {
    throw new Error(`viewer: shader does not compile: ${gl.getShaderInfoLog(s)}`);
  }
  return s;
}

export function program(gl, vs, fs) {
  const p = gl.createProgram();
  gl.attachShader(p, compile(gl, gl.VERTEX_SHADER, vs));
  gl.attachShader(p, compile(gl, gl.FRAGMENT_SHADER, fs));
  gl.linkProgram(p);
  if (!gl.getProgramParameter(p, gl.LINK_STATUS)) throw new Error(`viewer: program does not link: ${gl.getProgramInfoLog(p)}`);
  const uniforms = {};
  const n = gl.getProgramParameter(p, gl.ACTIVE_UNIFORMS);
  for (let i = 0; i < n; i++) {
    const name = gl.getActiveUniform(p, i).name.replace(/\[0\]$/, '');
    uniforms[name] = gl.getUniformLocation(p, name);
  }
  return { p, u: uniforms };
}

/**
 * Uploads `count` items of `comps` components from `data` into a texture of width `width`:
 * full rows in one call, the last partial row in another, so that nothing is copied.
 */
export function uploadTexture(gl, old, internal, format, type, comps, data, count, width) {
  if (old) gl.deleteTexture(old);
  const tex = gl.createTexture();
  const rows = Math.max(1, Math.ceil(count / width));
  gl.bindTexture(gl.TEXTURE_2D, tex);
  gl.texParameteri(gl.TEXTURE_2D, gl.TEXTURE_MIN_FILTER, gl.NEAREST);
  gl.texParameteri(gl.TEXTURE_2D, gl.TEXTURE_MAG_FILTER, gl.NEAREST);
  gl.texParameteri(gl.TEXTURE_2D, gl.TEXTURE_WRAP_S, gl.CLAMP_TO_EDGE);
  gl.texParameteri(gl.TEXTURE_2D, gl.TEXTURE_WRAP_T, gl.CLAMP_TO_EDGE);
  gl.texStorage2D(gl.TEXTURE_2D, 1, internal, width, rows);
  const full = Math.floor(count / width);
  if (full > 0) gl.texSubImage2D(gl.TEXTURE_2D, 0, 0, 0, width, full, format, type, data.subarray(0, full * width * comps));
  const rest = count - full * width;
  if (rest > 0) gl.texSubImage2D(gl.TEXTURE_2D, 0, 0, full, rest, 1, format, type, data.subarray(full * width * comps, count * comps));
  return tex;
}

/**
 * Whether WebGL runs on a software renderer (SwiftShader, llvmpipe: no GPU, or a GPU that the
 * browser blocks). There, each frame is costly: the renderer draws without multisampling,
 * which makes a frame about 4x cheaper.
 */
export function softwareRenderer() {
  try {
    const g = new OffscreenCanvas(1, 1).getContext('webgl2');
    if (!g) return false;
    const ext = g.getExtension('WEBGL_debug_renderer_info');
    const name = String(g.getParameter(ext ? ext.UNMASKED_RENDERER_WEBGL : g.RENDERER));
    g.getExtension('WEBGL_lose_context')?.loseContext();
    return /swiftshader|llvmpipe|softpipe|software/i.test(name);
  } catch {
    return false;
  }
}
