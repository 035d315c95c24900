#!/usr/bin/env bash
# Runs every fuzz target (fuzz/, see fuzz/README.md) for SECONDS each, one after the other:
#
#   bash scripts/fuzz.sh SECONDS [TARGET...]
#
# Rust targets: off stl obj ply inr nrrd gzip triangulation cli_options; the JavaScript
# target: js_options (node, over the built wasm package in pkg/).
#
# ENGINE=mutate (the default) runs the seeded mutation engine (fuzz/src/bin/mutate.rs,
# stable Rust, no other tool: what CI runs). ENGINE=afl runs AFL++, coverage-guided, through
# cargo-afl (installed with `cargo install cargo-afl` if missing; it builds AFL++ itself) and
# prints afl-fuzz's execs, coverage (bitmap %, edges) and crashes per target; js_options
# always uses the mutation engine.
#
# Exit code 1 if any target crashed; the inputs are in fuzz/artifacts/TARGET/ (make each a
# named regression test with its input in tests/data/bad/).
set -euo pipefail

cd "$(dirname "${BASH_SOURCE[0]}")/.."
export PATH="$HOME/.cargo/bin:$PATH"

SECS=${1:?usage: bash scripts/fuzz.sh SECONDS [TARGET...]}
shift
ALL=(off stl obj ply inr nrrd gzip triangulation cli_options js_options)
TARGETS=("$@")
[ ${#TARGETS[@]} -gt 0 ] || TARGETS=("${ALL[@]}")
ENGINE=${ENGINE:-mutate}

failed=()
rust_built=0

build_mutate() {
    if [ $rust_built -eq 0 ]; then
        (cd fuzz && cargo build --release --quiet --bin mutate)
        rust_built=1
    fi
}

build_afl() {
    if ! cargo afl --version >/dev/null 2>&1; then
        echo "[fuzz] installing cargo-afl (first run only, a few minutes)"
        cargo install cargo-afl --locked >/dev/null 2>&1 || cargo install cargo-afl
    fi
    if [ $rust_built -eq 0 ]; then
        (cd fuzz && cargo afl build --release --quiet --features afl --bin afl_target)
        rust_built=1
    fi
}

run_afl() {
    local t=$1 out="fuzz/afl-out/$t"
    rm -rf "$out"
    mkdir -p "$out"
    # No core dumps to configure, no CPU governor to set inside a container, no UI.
    AFL_SKIP_CPUFREQ=1 AFL_I_DONT_CARE_ABOUT_MISSING_CRASHES=1 AFL_NO_UI=1 AFL_NO_AFFINITY=1 \
        DELMESH_FUZZ_TARGET=$t \
        cargo afl fuzz -V "$SECS" -i "fuzz/corpus/$t" -o "$out" -- fuzz/target/release/afl_target \
        >"$out/log.txt" 2>&1 || true
    local stats="$out/default/fuzzer_stats"
    if [ ! -f "$stats" ]; then
        echo "$t: afl-fuzz did not start; see $out/log.txt"
        tail -n 20 "$out/log.txt"
        failed+=("$t")
        return
    fi
    local v
    v() { awk -v k="$1" '$1 == k { print $3 }' "$stats"; }
    echo "$t: $(v execs_done) execs ($(v execs_per_sec)/s), coverage $(v bitmap_cvg) ($(v edges_found) of $(v total_edges) edges), corpus $(v corpus_count), $(v saved_crashes) crashes, $(v saved_hangs) hangs (afl++)"
    if [ "$(v saved_crashes)" != "0" ]; then
        mkdir -p "fuzz/artifacts/$t"
        cp "$out"/default/crashes/id:* "fuzz/artifacts/$t/" 2>/dev/null || true
        failed+=("$t")
    fi
}

for t in "${TARGETS[@]}"; do
    case " ${ALL[*]} " in
        *" $t "*) ;;
        *) echo "unknown fuzz target '$t' (targets: ${ALL[*]})" >&2; exit 2 ;;
    esac
    if [ "$t" = js_options ]; then
        if [ ! -f pkg/delmesh_bg.wasm ]; then
            echo "js_options needs the wasm package: npm run build" >&2
            exit 2
        fi
        node fuzz/js_options.mjs "$SECS" || failed+=("$t")
    elif [ "$ENGINE" = afl ]; then
        build_afl
        run_afl "$t"
    else
        build_mutate
        fuzz/target/release/mutate "$t" "$SECS" || failed+=("$t")
    fi
done

if [ ${#failed[@]} -gt 0 ]; then
    echo "fuzz: crashes in: ${failed[*]} (inputs in fuzz/artifacts/)" >&2
    exit 1
fi
echo "fuzz: ${#TARGETS[@]} targets, no crash"
