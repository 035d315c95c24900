#!/usr/bin/env node
// A small static file server for the browser tests and for trying the package by hand:
//   node scripts/serve.mjs [ROOT] [--port N]      (default: the repository root, port 8080)
// Serves on 127.0.0.1 only, with the MIME types browsers insist on (application/wasm for
// streaming compilation, text/javascript for module scripts and workers) and no caching.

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
  '.ico': 'image/x-icon',
};

/**
 * Serves `root` on 127.0.0.1.
 * @param {string} root directory to serve
 * @param {{ port?: number, headers?: Record<string, string> }} [opts] port 0 (default) picks
 *   a free one; `headers` are added to every response (e.g. a Content-Security-Policy)
 * @returns {Promise<{ url: string, close: () => Promise<void> }>}
 */
export function serve(root, opts = {}) {
  const base = resolve(root);
  const extra = opts.headers || {};
  const server = createServer(async (req, res) => {
    try {
      const path = decodeURIComponent(new URL(req.url, 'http://x').pathname);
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
    server.listen(opts.port || 0, '127.0.0.1', () => {
      const { port } = server.address();
      ok({
        url: `http://127.0.0.1:${port}/`,
        close: () => new Promise((done) => server.close(() => done())),
      });
    });
  });
}

if (process.argv[1] && resolve(process.argv[1]) === fileURLToPath(import.meta.url)) {
  const args = process.argv.slice(2);
  const p = args.indexOf('--port');
  const port = p >= 0 ? Number(args[p + 1]) : 8080;
  const rest = args.filter((_, i) => i !== p && i !== p + 1);
  const root = rest[0] || fileURLToPath(new URL('..', import.meta.url));
  const { url } = await serve(root, { port });
  console.log(`serving ${resolve(root)} at ${url} (Ctrl-C to stop)`);
}
