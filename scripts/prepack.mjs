#!/usr/bin/env node
// Run after every wasm build (scripts/build-wasm.sh, package.json "build") and by `npm pack` / `npm publish`
// (package.json "prepack"). It checks and tidies the wasm-pack output in pkg/:
// - the package needs delmesh.js, delmesh_bg.wasm and delmesh.d.ts;
// - pkg/.gitignore (which wasm-pack writes, ignoring everything) would make npm leave pkg/ out
//   of the tarball (the repository's .gitignore covers pkg/);
// - wasm-pack copies README.md and the licence files into pkg/: the tarball has them at its
//   root already, so the copies go;
// - the generated declarations use `Symbol.dispose` (explicit resource management), which
//   TypeScript only knows with lib esnext.disposable: a `/// <reference lib>` line makes
//   `delmesh/wasm` type-check under any `lib` setting (tests/js/pack.test.mjs checks it).

import { existsSync, readFileSync, rmSync, writeFileSync } from 'node:fs';
import { fileURLToPath } from 'node:url';

const pkg = fileURLToPath(new URL('../pkg/', import.meta.url));
for (const f of ['delmesh.js', 'delmesh_bg.wasm', 'delmesh.d.ts']) {
  if (!existsSync(pkg + f)) {
    console.error(`prepack: pkg/${f} is missing: run 'npm run build' (wasm-pack) first`);
    process.exit(1);
  }
}
for (const f of ['.gitignore', 'README.md', 'LICENSE-MIT', 'LICENSE-APACHE']) rmSync(pkg + f, { force: true });
const REFERENCE = '/// <reference lib="esnext.disposable" />\n';
const dts = readFileSync(pkg + 'delmesh.d.ts', 'utf8');
if (dts.includes('Symbol.dispose') && !dts.startsWith(REFERENCE)) writeFileSync(pkg + 'delmesh.d.ts', REFERENCE + dts);
