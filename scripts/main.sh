#!/usr/bin/env bash
# The README's main command: installs what is missing (scripts/setup.sh), builds the delmesh
# command-line tool in release and triangulates 200,000 random points, printing the JSON
# summary and one human-readable line. Runs in the foreground.
#
# TODO: once the demo page exists, build the wasm package here (wasm-pack build into pkg/)
# and serve www/ on http://localhost:8080 instead of (or after) the CLI run.
set -euo pipefail

cd "$(dirname "${BASH_SOURCE[0]}")/.."
export PATH="$HOME/.cargo/bin:$PATH"

N=200000

bash scripts/setup.sh

echo "[main] building the delmesh CLI (cargo build --release --bin delmesh)"
cargo build --release --bin delmesh

echo "[main] delmesh delaunay --random $N --stats"
json=$(target/release/delmesh delaunay --random "$N" --stats)
echo "$json"
case "$json" in
    "{"*"}") ;;
    *)
        echo "[main] error: 'delmesh delaunay --stats' printed no JSON summary" >&2
        exit 1
        ;;
esac

python3 - "$json" <<'EOF'
import json, sys
s = json.loads(sys.argv[1])
rss = s.get("peak_rss_mb")
rss = f", peak RSS {rss:.0f} MiB" if rss is not None else ""
print(f"[main] triangulated {s['points']} random points: {s['vertices']} vertices, "
      f"{s['cells']} tetrahedra in {s['seconds']:.2f} s "
      f"({s['points_per_s'] / 1e6:.2f} M points/s{rss})")
EOF
