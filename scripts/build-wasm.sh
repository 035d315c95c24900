#!/usr/bin/env bash
# The npm package's wasm (package.json "build"): the library compiled for
# wasm32-unknown-unknown in release, then wasm-bindgen's JavaScript glue for the web target
# into pkg/ (delmesh.js, delmesh_bg.wasm, delmesh.d.ts), then scripts/prepack.mjs's checks.
#
# This is what `wasm-pack build --target web --release --out-dir pkg` did, byte for byte
# (wasm-opt included, as Cargo.toml configures it), without needing wasm-pack: a first run of
# `bash scripts/main.sh` then installs only wasm-bindgen-cli (wasm-pack, which takes minutes
# to build with cargo, is a test tool: `wasm-pack test`).
set -euo pipefail

cd "$(dirname "${BASH_SOURCE[0]}")/.."
export PATH="$HOME/.cargo/bin:$PATH"

TARGET_DIR=${CARGO_TARGET_DIR:-target}
cargo build --lib --release --target wasm32-unknown-unknown
mkdir -p pkg
wasm-bindgen --target web --typescript --out-dir pkg "$TARGET_DIR/wasm32-unknown-unknown/release/delmesh.wasm"
# wasm-opt as wasm-pack would run it: the `wasm-opt` of Cargo.toml's
# [package.metadata.wasm-pack.profile.release] (false: not run; an array: its arguments;
# true or absent: -O). Off today (DEVELOPERS.md: Debian's binaryen 108).
OPT=$(awk '/^\[package\.metadata\.wasm-pack\.profile\.release\]/ { on = 1; next }
    /^\[/ { on = 0 } on && /^wasm-opt *=/ { sub(/^wasm-opt *= */, ""); print; exit }' Cargo.toml)
if [ "$OPT" != false ]; then
    args=(-O)
    if [[ $OPT == \[* ]]; then
        read -r -a args <<<"$(echo "$OPT" | tr -d "[]'\",")"
    fi
    command -v wasm-opt >/dev/null 2>&1 || { echo "build-wasm: Cargo.toml asks for wasm-opt, which is not installed (bash scripts/setup.sh installs binaryen)" >&2; exit 1; }
    wasm-opt "${args[@]}" pkg/delmesh_bg.wasm -o pkg/delmesh_bg.wasm
fi
# The manifest wasm-pack wrote beside the files (benches/run.sh looks for it); the package's
# own manifest is the repository's package.json.
node -e '
const root = require("./package.json");
const m = { name: root.name, type: "module", version: root.version, license: root.license,
  files: ["delmesh_bg.wasm", "delmesh.js", "delmesh.d.ts"], main: "delmesh.js", types: "delmesh.d.ts" };
require("fs").writeFileSync("pkg/package.json", JSON.stringify(m, null, 2) + "\n");'
node scripts/prepack.mjs
