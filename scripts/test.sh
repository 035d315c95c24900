#!/usr/bin/env bash
# Runs every test of delmesh (the README's test command; .ci/run calls it): installs what is
# missing (scripts/setup.sh), then runs each stage in order and stops at the first failure.
#
# To add a stage (node:test JS tests, Playwright browser tests, ...): write a function
# `stage_NAME` below and add a `run_stage NAME "what it does"` line at the bottom.
set -euo pipefail

cd "$(dirname "${BASH_SOURCE[0]}")/.."
export PATH="$HOME/.cargo/bin:$PATH"

START=$SECONDS
CURRENT=""
TIMINGS=()

# run_stage NAME DESCRIPTION: runs stage_NAME with a header and records its time.
run_stage() {
    local name=$1 desc=$2 t=$SECONDS
    CURRENT=$name
    echo
    echo "=== [$name] $desc"
    "stage_$name"
    local dt=$((SECONDS - t))
    echo "=== [$name] ok (${dt} s)"
    TIMINGS+=("$(printf '%-12s %5d s' "$name" "$dt")")
    CURRENT=""
}

on_exit() {
    local rc=$?
    if [ $rc -ne 0 ] && [ -n "$CURRENT" ]; then
        echo
        echo "=== [$CURRENT] FAILED (exit code $rc) after $((SECONDS - START)) s" >&2
    fi
}
trap on_exit EXIT

# --- stages ---------------------------------------------------------------------------------

stage_setup() {
    bash scripts/setup.sh
}

# Native unit and integration tests. The test profile in Cargo.toml is optimised already.
stage_native() {
    cargo test
}

# The library must build for the browser target (no wasm-bindgen step, just the compiler).
stage_wasm_build() {
    cargo build --lib --target wasm32-unknown-unknown --release
}

# tests/wasm.rs under node. `--test wasm` limits the build and the run to that target: the
# lib's own #[test] unit tests and tests/delaunay.rs are native-only (on wasm32 they would
# compile, and the runner would only report "no tests to run!" for them).
stage_wasm_node() {
    wasm-pack test --node --release -- --test wasm
}

# --- run ------------------------------------------------------------------------------------

run_stage setup "install missing tools (scripts/setup.sh)"
run_stage native "cargo test (native unit and integration tests)"
run_stage wasm_build "cargo build --lib --target wasm32-unknown-unknown --release"
run_stage wasm_node "wasm-pack test --node --release -- --test wasm (tests/wasm.rs in node)"

echo
echo "=== timings"
printf '  %s\n' "${TIMINGS[@]}"
printf '  %-12s %5d s\n' total $((SECONDS - START))
echo "all tests passed"
