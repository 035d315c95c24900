#!/usr/bin/env node
// A small static file server for the browser tests and for trying the package by hand:
//   node scripts/serve.mjs [ROOT] [--port N] [--host H]   (default: the repository root)
//   node scripts/serve.mjs --demo [--port N] [--host H]   the demo page: www/ at /, with the
//                                                          package's js/ and pkg/ and the
//                                                          sample inputs of tests/data/
// Port 8080 unless given; host 127.0.0.1 unless given (0.0.0.0 to reach it from elsewhere).
// Serves the MIME types browsers insist on (application/wasm for streaming compilation,
// text/javascript for module scripts and workers), with no caching.

import { createServer } from 'node:http';
import { createReadStream } from 'node:fs';
import { stat } from 'node:fs/promises';
import { extname, join, normalize, resolve, sep } from 'node:path';
import { fileURLToPath } from 'node:url';

export const MIME = {
  '.html': 'text/html; charset=utf-8',
  '.js': 'text/javascript; charset=utf-8',
  '.mjs': 'text/javascript; charset=utf-8',
  '.wasm': 'application/wasm',
  '.json': 'application/json; charset=utf-8',
  '.map': 'application/json; charset=utf-8',
  '.css': 'text/css; charset=utf-8',
  '.txt': 'text/plain; charset=utf-8',
  '.ts': 'text/plain; charset=utf-8',
  '.mesh': 'text/plain; charset=utf-8',
  '.svg': 'image/svg+xml',
  '.png': 'image/png',
  '.off': 'text/plain; charset=utf-8',
  '.obj': 'text/plain; charset=utf-8',
  '.ico': 'image/x-icon',
};

const REPO = fileURLToPath(new URL('..', import.meta.url));

/**
 * The demo page's site: www/ at the root, the npm package's `js/` and `pkg/` next to it (the
 * page's import map points at `./js/index.js`, which loads `../pkg/`), and `tests/data/`'s
 * sample inputs under `/data/`.
 */
export const DEMO = {
  root: join(REPO, 'www'),
  mounts: { '/js/': join(REPO, 'js'), '/pkg/': join(REPO, 'pkg'), '/data/': join(REPO, 'tests', 'data') },
};

/**
 * Serves `root` on 127.0.0.1 (or `opts.host`).
 * @param {string} root directory to serve
 * @param {{ port?: number, host?: string, headers?: Record<string, string>,
 *   mounts?: Record<string, string> }} [opts] port 0 (default) picks a free one; `headers` are
 *   added to every response (e.g. a Content-Security-Policy); `mounts` serve other directories
 *   under URL prefixes (`{ '/js/': '/abs/path/js' }`)
 * @returns {Promise<{ url: string, port: number, close: () => Promise<void>,
 *   hits: Map<string, number> }>} `hits`: requests per URL path (tests count fetches)
 */
export function serve(root, opts = {}) {
  const mounts = Object.entries(opts.mounts || {})
    .map(([prefix, dir]) => [prefix.endsWith('/') ? prefix : prefix + '/', resolve(dir)])
    .sort((a, b) => b[0].length - a[0].length);
  const extra = opts.headers || {};
  const host = opts.host || '127.0.0.1';
  const hits = new Map();
  const server = createServer(async (req, res) => {
    try {
      let path = decodeURIComponent(new URL(req.url, 'http://x').pathname);
      hits.set(path, (hits.get(path) || 0) + 1);
      let base = resolve(root);
      for (const [prefix, dir] of mounts) {
        if (path.startsWith(prefix)) {
          base = dir;
          path = path.slice(prefix.length - 1);
          break;
        }
      }
      let file = normalize(join(base, path));
      if (file !== base && !file.startsWith(base + sep)) {
        res.writeHead(403).end('forbidden');
        return;
      }
      let st = await stat(file).catch(() => null);
      if (st && st.isDirectory()) {
        file = join(file, 'index.html');
        st = await stat(file).catch(() => null);
      }
      if (!st || !st.isFile()) {
        res.writeHead(404, { 'content-type': 'text/plain' }).end(`not found: ${path}`);
        return;
      }
      res.writeHead(200, {
        'content-type': MIME[extname(file)] || 'application/octet-stream',
        'content-length': st.size,
        'cache-control': 'no-store',
        ...extra,
      });
      if (req.method === 'HEAD') res.end();
      else createReadStream(file).pipe(res);
    } catch (e) {
      res.writeHead(500).end(String(e));
    }
  });
  return new Promise((ok, fail) => {
    server.once('error', fail);
    server.listen(opts.port || 0, host, () => {
      const { port } = server.address();
      ok({
        url: `http://${host === '0.0.0.0' || host === '::' ? 'localhost' : host.includes(':') ? `[${host}]` : host}:${port}/`,
        port,
        hits,
        close: () => new Promise((done) => server.close(() => done())),
      });
    });
  });
}

if (process.argv[1] && resolve(process.argv[1]) === fileURLToPath(import.meta.url)) {
  const args = process.argv.slice(2);
  const flag = (name) => {
    const i = args.indexOf(name);
    if (i < 0) return undefined;
    const v = args[i + 1];
    args.splice(i, 2);
    return v;
  };
  const port = Number(flag('--port') ?? 8080);
  const host = flag('--host') ?? '127.0.0.1';
  const demo = args.indexOf('--demo');
  if (demo >= 0) args.splice(demo, 1);
  if (!Number.isInteger(port) || port < 0 || port > 65535) {
    console.error(`serve: --port must be a port number, got ${port}`);
    process.exit(2);
  }
  const root = demo >= 0 ? DEMO.root : args[0] || REPO;
  const mounts = demo >= 0 ? DEMO.mounts : {};
  try {
    const { url } = await serve(root, { port, host, mounts });
    const shown = host === '127.0.0.1' ? url.replace('127.0.0.1', 'localhost') : url;
    console.log(demo >= 0 ? `serving the delmesh demo at ${shown} (Ctrl-C to stop)` : `serving ${resolve(root)} at ${shown} (Ctrl-C to stop)`);
  } catch (e) {
    const why = e && e.code === 'EADDRINUSE' ? `port ${port} is in use: stop what uses it or choose another with PORT=N` : String(e);
    console.error(`serve: cannot listen on ${host}:${port}: ${why}`);
    process.exit(1);
  }
}
