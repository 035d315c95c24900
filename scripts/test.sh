#!/usr/bin/env bash
# Runs every test of delmesh (the README's test command; .ci/run calls it): installs what is
# missing, tests' tools included (scripts/setup.sh --for test), then runs each stage in order and stops at the first failure.
#
# `bash scripts/test.sh` runs every stage; `bash scripts/test.sh js browser` runs only the named
# stages (after setup, which always runs: each stage relies on it for its tools).
#
# To add a stage: write a function `stage_NAME` below and add a `run_stage NAME "what it does"`
# line at the bottom.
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
    bash scripts/setup.sh --for test
}

# Native unit and integration tests. The test profile in Cargo.toml is optimised already.
stage_native() {
    python3 scripts/layers.py --self-test --quiet --fail-on all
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

# The bindings in headless Chromium through Debian's chromedriver (tests/wasm_browser.rs).
stage_wasm_browser() {
    wasm-pack test --headless --chrome --chromedriver /usr/bin/chromedriver --release -- --test wasm_browser
}

# The npm package's wasm: scripts/build-wasm.sh into pkg/ (package.json "build").
PKG_BUILT=0
stage_npm_build() {
    npm run --silent build
    PKG_BUILT=1
}

# need_pkg: the stages that test pkg/ build it first when npm_build did not run before them
# (bash scripts/test.sh js): a stale pkg/ would not match the native CLI.
need_pkg() {
    if [ "$PKG_BUILT" -eq 0 ]; then
        echo "(building pkg/ first: npm run build)"
        stage_npm_build
    fi
}

# node:test tests of the JavaScript API (tests/js/), in-thread and in worker_threads, plus
# npm pack + install + tsc. native.test.mjs runs the release CLI, sizing.test.mjs
# examples/sizing_field.rs, to compare them with wasm: they are built first so that their build
# time is not counted against a test's.
stage_js() {
    need_pkg
    cargo build --release --quiet --bin delmesh --example sizing_field
    node --test tests/js/
}

# The packed package (one .wasm fetch per page) and the Vite example app (built, from the dev
# server, and its SSR entry in Node) in headless Chromium (tests/browser/).
stage_browser() {
    need_pkg
    node --test tests/browser/
}

# The demo page (www/) in headless Chromium, served as scripts/main.sh serves it: a sphere
# run and its statistics, pixels and downloads, the cut view, a long run past 500k tetrahedra
# with no main-thread task over 100 ms and Cancel acknowledged within 200 ms, no stale state,
# the layout at 1400x900, the gallery (under 10 s an entry), a bad function, a broken file,
# settings from the URL, a million tetrahedra, a cancel during optimization that keeps the
# mesh (tests/browser/demo.spec.mjs; screenshots in target/demo-screenshots/; with
# DEMO_SCREENSHOT=1 it rewrites the README's picture, docs/demo.png).
stage_demo() {
    need_pkg
    node --test tests/browser/demo.spec.mjs
}

# The code blocks of README.md and docs/*.md marked `js runnable` or `sh runnable`, run with
# node against pkg/ and with the release CLI (tests/docs/blocks.test.mjs); the `ts` blocks are
# compiled by the js stage (tests/js/pack.test.mjs).
stage_docs() {
    need_pkg
    cargo build --release --quiet --bin delmesh
    node --test tests/docs/
}

# Every fuzz target briefly (fuzz/README.md): 3 s each with the seeded mutation engine, which
# needs no tool beyond cargo; the JavaScript options target runs over pkg/. A crash fails the
# stage and leaves its input in fuzz/artifacts/.
stage_fuzz() {
    need_pkg
    bash scripts/fuzz.sh 3
}

# --- run ------------------------------------------------------------------------------------

# stage_selected NAME: true when NAME was asked for on the command line (or nothing was).
stage_selected() {
    [ ${#SELECTED[@]} -eq 0 ] && return 0
    local s
    for s in "${SELECTED[@]}"; do
        [ "$s" = "$1" ] && return 0
    done
    return 1
}

SELECTED=("$@")
STAGES=(native wasm_build wasm_node wasm_browser npm_build js browser demo docs fuzz)
for s in "${SELECTED[@]}"; do
    case " ${STAGES[*]} " in
        *" $s "*) ;;
        *) echo "unknown stage '$s' (stages: ${STAGES[*]})" >&2; exit 2 ;;
    esac
done

run_stage setup "install missing tools (scripts/setup.sh --for test)"
if stage_selected native; then run_stage native "cargo test (native unit and integration tests)"; fi
if stage_selected wasm_build; then run_stage wasm_build "cargo build --lib --target wasm32-unknown-unknown --release"; fi
if stage_selected wasm_node; then run_stage wasm_node "wasm-pack test --node --release -- --test wasm (tests/wasm.rs in node)"; fi
if stage_selected wasm_browser; then run_stage wasm_browser "wasm-pack test --headless --chrome (tests/wasm_browser.rs in Chromium)"; fi
if stage_selected npm_build; then run_stage npm_build "npm run build (scripts/build-wasm.sh: cargo for wasm32, wasm-bindgen into pkg/)"; fi
if stage_selected js; then run_stage js "node --test tests/js/ (JavaScript API, worker_threads, native vs wasm, npm pack, tsc)"; fi
if stage_selected browser; then run_stage browser "node --test tests/browser/ (packed package and Vite app in Chromium)"; fi
if stage_selected demo; then run_stage demo "node --test tests/browser/demo.spec.mjs (the demo page in Chromium)"; fi
if stage_selected docs; then run_stage docs "node --test tests/docs/ (the runnable code blocks of README.md and docs/)"; fi
if stage_selected fuzz; then run_stage fuzz "bash scripts/fuzz.sh 3 (every fuzz target, 3 s each)"; fi

echo
echo "=== timings"
printf '  %s\n' "${TIMINGS[@]}"
printf '  %-12s %5d s\n' total $((SECONDS - START))
echo "all tests passed"
