#!/usr/bin/env bash
# The npm package's wasm (package.json "build"): the library compiled for
# wasm32-unknown-unknown in release, then wasm-bindgen's JavaScript glue for the web target
# into pkg/ (delmesh.js, delmesh_bg.wasm, delmesh.d.ts), then scripts/prepack.mjs's checks.
#
# This is what `wasm-pack build --target web --release --out-dir pkg` did, byte for byte
# plus wasm-opt and a size check, without needing wasm-pack: a first run of
# `bash scripts/main.sh` then installs only wasm-bindgen-cli (wasm-pack, which takes minutes
# to build with cargo, is a test tool: `wasm-pack test`).
set -euo pipefail

cd "$(dirname "${BASH_SOURCE[0]}")/.."
export PATH="$HOME/.cargo/bin:$PATH"

TARGET_DIR=${CARGO_TARGET_DIR:-target}
cargo build --lib --release --target wasm32-unknown-unknown
mkdir -p pkg
wasm-bindgen --target web --typescript --out-dir pkg "$TARGET_DIR/wasm32-unknown-unknown/release/delmesh.wasm"
# wasm-opt -O3 from npm's binaryen (scripts/setup.sh installs it in target/tools/binaryen;
# Debian's binaryen 108 breaks wasm-bindgen's externref table): 7% smaller gzipped, the
# same speed (benches/README.md, "wasm size").
BINARYEN_VERSION=132.0.0
WASM_OPT=target/tools/binaryen/node_modules/binaryen/bin/wasm-opt
[ -x "$WASM_OPT" ] || { echo "build-wasm: $WASM_OPT not found: run bash scripts/setup.sh --for main" >&2; exit 1; }
"$WASM_OPT" -O3 --enable-reference-types --enable-bulk-memory --enable-simd --enable-nontrapping-float-to-int \
    --enable-sign-ext --enable-mutable-globals --enable-multivalue pkg/delmesh_bg.wasm -o pkg/delmesh_bg.wasm
# The size check: gzip -9 of the module against a ratchet, the size reached (552,717 bytes
# on 2026-12-24) plus 3%: a change that makes it grow past that fails the build. The goal
# is 300 KB (350 KB as the hard limit): lower WASM_GZIP_LIMIT as the module shrinks
# (benches/README.md, "wasm size", says what it is made of).
WASM_GZIP_LIMIT=${WASM_GZIP_LIMIT:-570000}
raw=$(wc -c <pkg/delmesh_bg.wasm)
gz=$(gzip -9 -c pkg/delmesh_bg.wasm | wc -c)
echo "build-wasm: pkg/delmesh_bg.wasm $raw bytes, $gz gzipped (gzip -9; limit $WASM_GZIP_LIMIT)"
if [ "$gz" -gt "$WASM_GZIP_LIMIT" ]; then
    echo "build-wasm: error: the module is $gz bytes gzipped, over the limit of $WASM_GZIP_LIMIT: find what grew (benches/README.md, 'wasm size': twiggy top on target/wasm32-unknown-unknown/release/delmesh.wasm, which keeps its names)" >&2
    exit 1
fi
# The manifest wasm-pack wrote beside the files (benches/run.sh looks for it); the package's
# own manifest is the repository's package.json.
node -e '
const root = require("./package.json");
const m = { name: root.name, type: "module", version: root.version, license: root.license,
  files: ["delmesh_bg.wasm", "delmesh.js", "delmesh.d.ts"], main: "delmesh.js", types: "delmesh.d.ts" };
require("fs").writeFileSync("pkg/package.json", JSON.stringify(m, null, 2) + "\n");'
node scripts/prepack.mjs
