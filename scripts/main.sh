#!/usr/bin/env bash
# The README's main command: installs what building and serving need and is missing
# (scripts/setup.sh --for main: no browser, no test tools), builds the wasm package (npm run
# build, into pkg/), serves the demo page at http://localhost:8080/ (or $PORT) until Ctrl-C,
# and meanwhile builds the delmesh CLI in release and prints a quick check (200,000 random
# points triangulated: its JSON summary and one line for humans).
#
# PORT=N chooses the port; HOST=0.0.0.0 makes the page reachable from other machines (by
# default it listens on 127.0.0.1 only). SKIP_CHECK=1 skips the CLI check.
set -euo pipefail

cd "$(dirname "${BASH_SOURCE[0]}")/.."
export PATH="$HOME/.cargo/bin:$PATH"

PORT=${PORT:-8080}
HOST=${HOST:-127.0.0.1}
N=200000

bash scripts/setup.sh --for main

echo "[main] building the wasm package (npm run build: cargo for wasm32 and wasm-bindgen into pkg/)"
mkdir -p target
if ! npm run --silent build >target/main-build.log 2>&1; then
    echo "[main] error: npm run build failed; last lines of target/main-build.log:" >&2
    tail -n 40 target/main-build.log >&2
    exit 1
fi
echo "[main] pkg/ built ($(du -k pkg/delmesh_bg.wasm | cut -f1) KiB of wasm)"

# The demo page: www/ with the package's js/ and pkg/, and the samples of tests/data/. It is
# served as soon as pkg/ is built; the CLI is built and checked while the page is up. Ctrl-C
# (or a kill of this script) stops the server.
echo "[main] demo page: open the URL below (Ctrl-C stops the server)"
node scripts/serve.mjs --demo --port "$PORT" --host "$HOST" &
SERVER=$!
trap 'kill "$SERVER" 2>/dev/null || true' EXIT
trap 'exit 130' INT TERM
sleep 0.5
kill -0 "$SERVER" 2>/dev/null || { wait "$SERVER" || true; echo "[main] error: the server did not start" >&2; exit 1; }

if [ "${SKIP_CHECK:-0}" != 1 ]; then
    echo "[main] building the delmesh CLI (cargo build --release --bin delmesh)"
    cargo build --release --bin delmesh

    echo "[main] quick check: delmesh delaunay --random $N --stats"
    json=$(target/release/delmesh delaunay --random "$N" --stats)
    echo "$json"
    case "$json" in
        "{"*"}") ;;
        *)
            echo "[main] error: 'delmesh delaunay --stats' printed no JSON summary" >&2
            exit 1
            ;;
    esac

    node -e '
const s = JSON.parse(process.argv[1]);
const rss = s.peak_rss_mb == null ? "" : `, peak RSS ${s.peak_rss_mb.toFixed(0)} MiB`;
console.log(`[main] triangulated ${s.points} random points: ${s.vertices} vertices, ` +
    `${s.cells} tetrahedra in ${s.seconds.toFixed(2)} s ` +
    `(${(s.points_per_s / 1e6).toFixed(2)} M points/s${rss})`);' "$json"
    echo "[main] the demo page is served at http://$HOST:$PORT/ (Ctrl-C stops it)"
fi


wait "$SERVER"
