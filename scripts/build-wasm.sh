#!/usr/bin/env bash
# The npm package's wasm (package.json "build"): the library compiled for
# wasm32-unknown-unknown in release, then wasm-bindgen's JavaScript glue for the web target
# into pkg/ (delmesh.js, delmesh_bg.wasm, delmesh.d.ts), then scripts/prepack.mjs's checks.
#
# This is what `wasm-pack build --target web --release --out-dir pkg` did, byte for byte
# (wasm-opt is off in Cargo.toml), without needing wasm-pack: a first run of
# `bash scripts/main.sh` then installs only wasm-bindgen-cli (wasm-pack, which takes minutes
# to build with cargo, is a test tool: `wasm-pack test`).
set -euo pipefail

cd "$(dirname "${BASH_SOURCE[0]}")/.."
export PATH="$HOME/.cargo/bin:$PATH"

TARGET_DIR=${CARGO_TARGET_DIR:-target}
cargo build --lib --release --target wasm32-unknown-unknown
mkdir -p pkg
wasm-bindgen --target web --typescript --out-dir pkg "$TARGET_DIR/wasm32-unknown-unknown/release/delmesh.wasm"
# The manifest wasm-pack wrote beside the files (benches/run.sh looks for it); the package's
# own manifest is the repository's package.json.
node -e '
const root = require("./package.json");
const m = { name: root.name, type: "module", version: root.version, license: root.license,
  files: ["delmesh_bg.wasm", "delmesh.js", "delmesh.d.ts"], main: "delmesh.js", types: "delmesh.d.ts" };
require("fs").writeFileSync("pkg/package.json", JSON.stringify(m, null, 2) + "\n");'
node scripts/prepack.mjs
