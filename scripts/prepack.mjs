#!/usr/bin/env node
// `npm pack` / `npm publish` run this first (package.json "prepack"): the package needs the
// wasm-pack output in pkg/, and pkg/.gitignore (which wasm-pack writes, ignoring everything)
// would make npm leave pkg/ out of the tarball. The repository's .gitignore covers pkg/.

import { existsSync, rmSync } from 'node:fs';
import { fileURLToPath } from 'node:url';

const pkg = fileURLToPath(new URL('../pkg/', import.meta.url));
for (const f of ['delmesh.js', 'delmesh_bg.wasm', 'delmesh.d.ts']) {
  if (!existsSync(pkg + f)) {
    console.error(`prepack: pkg/${f} is missing: run 'npm run build' (wasm-pack) first`);
    process.exit(1);
  }
}
rmSync(pkg + '.gitignore', { force: true });
