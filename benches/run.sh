#!/usr/bin/env bash
# delmesh vs CGAL benchmark harness (see benches/README.md).
#
#   bash benches/run.sh                 # every case, REPS=3
#   REPS=5 bash benches/run.sh          # more repetitions
#   bash benches/run.sh 'sphere|dt3'    # only the cases whose name matches the regex
#   IMPLS=delmesh bash benches/run.sh   # only some implementations (default: cgal delmesh wasm)
#
# Every run is a fresh process (so peak RSS is per run) with a timeout of $TIMEOUT s (900).
# Within each repetition the cases are interleaved and, for each case, CGAL runs right
# before delmesh, so that noise on this shared machine hits both sides alike.
#
# stdout: one JSON line per run, {"case","impl","rep","kind","run",...the tool's keys...},
#         also appended to benches/out/results.jsonl; failed runs give {"...","error":"..."}.
# stderr: progress, notes, and at the end the summary table (medians of this invocation),
#         also written to benches/out/summary.md.
#
# Environment:
#   REPS        repetitions (default 3)
#   TIMEOUT     per-run timeout in seconds (default 900)
#   IMPLS       implementations to run, any of "cgal delmesh wasm" (default all three;
#               wasm is skipped with a note while it is not available)
#   CGAL_BENCH  folder with CGAL's driver sources and build.sh (default ../shared/cgal-bench
#               next to the repository); only used to build the drivers when missing
#   BENCH_OUT   folder of CGAL's built drivers (default /tmp/delmesh-cgal-bench)
#   CGAL_DATA   input data (elephant.off, liver.inr.gz, ...) for the file cases (CGAL reads them there)
#               (default $CGAL_BENCH/../data)
#   WRITE_MESH  when set, CGAL and delmesh also write their mesh (--out benches/out/meshes/
#               CASE.IMPL.mesh, Medit), inside the measured time and peak RSS
set -uo pipefail

ROOT=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
cd "$ROOT"
export PATH="$HOME/.cargo/bin:$PATH"

FILTER=${1:-}
REPS=${REPS:-3}
TIMEOUT=${TIMEOUT:-900}
IMPLS=${IMPLS:-cgal delmesh wasm}
CGAL_BENCH=${CGAL_BENCH:-$(cd "$ROOT/.." && pwd)/shared/cgal-bench}
BENCH_OUT=${BENCH_OUT:-/tmp/delmesh-cgal-bench}
CGAL_DATA=${CGAL_DATA:-$(dirname "$CGAL_BENCH")/data}
OUT=$ROOT/benches/out
RESULTS=$OUT/results.jsonl
LOGS=$OUT/logs
REPORT=$ROOT/benches/report.py
DELMESH=$ROOT/target/release/delmesh

log() { echo "[bench] $*" >&2; }

# ------------------------------------------------------------------------------- cases
# One line per case:  add_case NAME KIND "CGAL driver + args" "delmesh args"
#   KIND: delaunay | mesh | opt (selects the summary table and the keys compared; opt cases
#   write their mesh and check it with benches/check_mesh.py).
#   The CGAL command is a driver in $BENCH_OUT plus its flags (--case/--rep are appended);
#   the delmesh command is the arguments of target/release/delmesh (and of the wasm runner).
# Helpers below build both sides of a mesh case from one set of criteria.
# An optional fifth argument gives the wasm runner other arguments than the native CLI's;
# "-" as a command skips that side (e.g. a case that only exists in wasm).
CASE_NAME=() CASE_KIND=() CASE_CGAL=() CASE_DM=() CASE_WASM=()
add_case() { CASE_NAME+=("$1"); CASE_KIND+=("$2"); CASE_CGAL+=("$3"); CASE_DM+=("$4"); CASE_WASM+=("${5:-$4}"); }

# implicit NAME DOMAIN FACET_ANGLE FACET_SIZE FACET_DISTANCE RADIUS_EDGE_RATIO CELL_SIZE
# Refinement only on both sides: CGAL --opt none, delmesh --no-perturb --no-exude (the
# optimization cases below compare the default optimization).
implicit() {
  add_case "$1" mesh \
    "mesh_implicit --domain $2 --facet_angle $3 --facet_size $4 --facet_distance $5 --cell_radius_edge_ratio $6 --cell_size $7 --opt none" \
    "mesh --implicit $2 --facet-angle $3 --facet-size $4 --facet-distance $5 --cell-radius-edge-ratio $6 --cell-size $7 --no-perturb --no-exude --stats"
}

# Plain 3D Delaunay triangulation of uniform random points in the unit cube (REFERENCE.md §4).
add_case dt3_range_1M         delaunay "delaunay --mode range --n 1000000"       "delaunay --random 1000000 --stats"
add_case dt3_incremental_200k delaunay "delaunay --mode incremental --n 200000"  "delaunay --random 200000 --incremental --stats"
# Implicit domains, refinement only, criteria of REFERENCE.md §1.
#        name             domain     angle size  dist  rer cell
implicit sphere_s0.05     sphere     30    0.05  0.025 2   0.05
implicit sphere_s0.025    sphere     30    0.025 0.025 2   0.025
implicit tanglecube_s0.1  tanglecube 30    0.1   0.01  2   0.1
implicit tanglecube_s0.05 tanglecube 30    0.05  0.01  2   0.05
implicit torus_s0.05      torus      30    0.05  0.01  2   0.05
implicit torus_s0.025     torus      30    0.025 0.01  2   0.025
# The unit sphere through a JavaScript `batch` oracle (wasm only): compared with the built-in
# sphere in wasm (goal: within 2x).
add_case sphere_batch_s0.05 mesh - - \
  "mesh --js-batch sphere --facet-angle 30 --facet-size 0.05 --facet-distance 0.025 --cell-radius-edge-ratio 2 --cell-size 0.05 --no-perturb --no-exude --stats"
# Polyhedral (elephant) and labeled image (liver) cases of REFERENCE.md §1. delmesh reads its
# own copies in tests/data (identical to CGAL's data).
poly() {
  add_case "$1" mesh \
    "mesh_polyhedral --file $CGAL_DATA/elephant.off --facet_angle 25 --facet_size $2 --facet_distance $3 --cell_radius_edge_ratio 3 --cell_size $2 --opt none" \
    "mesh --input $ROOT/tests/data/elephant.off --facet-angle 25 --facet-size $2 --facet-distance $3 --cell-radius-edge-ratio 3 --cell-size $2 --no-perturb --no-exude --stats"
}
image() {
  add_case "$1" mesh \
    "mesh_image --file $CGAL_DATA/liver.inr.gz --facet_angle 30 --facet_size $2 --facet_distance $3 --cell_radius_edge_ratio 3 --cell_size $2 --opt none" \
    "mesh --image $ROOT/tests/data/liver.inr.gz --facet-angle 30 --facet-size $2 --facet-distance $3 --cell-radius-edge-ratio 3 --cell-size $2 --no-perturb --no-exude --stats"
}
# Polyhedral domains with sharp features (CGAL: detect_features(60), edge protection).
# feat NAME FILE(in tests/data) EDGE SIZE DIST
feat() {
  add_case "$1" mesh \
    "mesh_features --file $ROOT/tests/data/$2 --feature_angle 60 --edge_size $3 --facet_angle 25 --facet_size $4 --facet_distance $5 --cell_radius_edge_ratio 3 --cell_size $4 --opt none" \
    "mesh --input $ROOT/tests/data/$2 --features --edge-size $3 --facet-angle 25 --facet-size $4 --facet-distance $5 --cell-radius-edge-ratio 3 --cell-size $4 --no-perturb --no-exude --stats"
}
feat fandisk_ex    fandisk.off 0.025 0.05  0.005
feat fandisk_s0.01 fandisk.off 0.005 0.01  0.001
feat gear_s0.02    gear.off    0.01  0.02  0.002
poly  elephant_s0.01  0.01  0.002
poly  elephant_s0.006 0.006 0.002
image liver_s3        3     1
image liver_s2        2     0.5

# Mesh optimization (issue 12): CGAL's default optimisation (make_mesh_3's perturb then exude,
# with their reference time limits) against delmesh's default one (perturb then exude, on by
# default), refinement + optimization. Both sides write their mesh (Medit) and
# benches/check_mesh.py measures the dihedral angles on the written file; wasm is not run.
# optcase NAME "CGAL refinement command" "delmesh arguments"
optcase() { add_case "$1" opt "$2 --opt perturb:tl=ref,exude:tl=ref" "$3" -; }
optcase opt_sphere_s0.05 \
  "mesh_implicit --domain sphere --facet_angle 30 --facet_size 0.05 --facet_distance 0.025 --cell_radius_edge_ratio 2 --cell_size 0.05" \
  "mesh --implicit sphere --facet-angle 30 --facet-size 0.05 --facet-distance 0.025 --cell-radius-edge-ratio 2 --cell-size 0.05 --stats"
optcase opt_elephant_s0.01 \
  "mesh_polyhedral --file $CGAL_DATA/elephant.off --facet_angle 25 --facet_size 0.01 --facet_distance 0.002 --cell_radius_edge_ratio 3 --cell_size 0.01" \
  "mesh --input $ROOT/tests/data/elephant.off --facet-angle 25 --facet-size 0.01 --facet-distance 0.002 --cell-radius-edge-ratio 3 --cell-size 0.01 --stats"
optcase opt_liver_s3 \
  "mesh_image --file $CGAL_DATA/liver.inr.gz --facet_angle 30 --facet_size 3 --facet_distance 1 --cell_radius_edge_ratio 3 --cell_size 3" \
  "mesh --image $ROOT/tests/data/liver.inr.gz --facet-angle 30 --facet-size 3 --facet-distance 1 --cell-radius-edge-ratio 3 --cell-size 3 --stats"
optcase opt_fandisk_s0.01 \
  "mesh_features --file $ROOT/tests/data/fandisk.off --feature_angle 60 --edge_size 0.005 --facet_angle 25 --facet_size 0.01 --facet_distance 0.001 --cell_radius_edge_ratio 3 --cell_size 0.01" \
  "mesh --input $ROOT/tests/data/fandisk.off --features --edge-size 0.005 --facet-angle 25 --facet-size 0.01 --facet-distance 0.001 --cell-radius-edge-ratio 3 --cell-size 0.01 --stats"

# ------------------------------------------------------------------------------- setup
mkdir -p "$OUT" "$LOGS"
want() { [[ " $IMPLS " == *" $1 "* ]]; }

SELECTED=()
for i in "${!CASE_NAME[@]}"; do
  [[ -n "$FILTER" && ! "${CASE_NAME[$i]}" =~ $FILTER ]] && continue
  SELECTED+=("$i")
done
if [[ ${#SELECTED[@]} -eq 0 ]]; then
  log "no case matches '$FILTER'; cases: ${CASE_NAME[*]}"
  exit 2
fi

DM_MISSING=""
if want delmesh || want wasm; then
  log "cargo build --release"
  if ! cargo build --release --bin delmesh >&2; then
    DM_MISSING="cargo build --release failed"
  elif [[ ! -x "$DELMESH" ]]; then
    DM_MISSING="$DELMESH not found after the build"
  fi
  [[ -n "$DM_MISSING" ]] && log "delmesh column missing: $DM_MISSING"
fi

# CGAL's drivers: use $BENCH_OUT; (re)build them there with $CGAL_BENCH/build.sh when its
# sources and libcgal-dev are available (build.sh only rebuilds what is out of date).
cgal_drivers() { for i in "${SELECTED[@]}"; do [[ "${CASE_CGAL[$i]}" == - ]] || echo "${CASE_CGAL[$i]%% *}"; done | sort -u; }
cgal_have_all() { local d; for d in $(cgal_drivers); do [[ -x "$BENCH_OUT/$d" ]] || return 1; done; }
CGAL_MISSING=""
if want cgal; then
  if [[ -f "$CGAL_BENCH/build.sh" && -f /usr/include/CGAL/version.h ]]; then
    log "CGAL drivers: BENCH_OUT=$BENCH_OUT bash $CGAL_BENCH/build.sh"
    BENCH_OUT=$BENCH_OUT bash "$CGAL_BENCH/build.sh" >&2 || log "CGAL build failed"
  elif ! cgal_have_all; then
    [[ -f "$CGAL_BENCH/build.sh" ]] || log "no $CGAL_BENCH/build.sh (set CGAL_BENCH)"
    [[ -f /usr/include/CGAL/version.h ]] || log "libcgal-dev is not installed (apt-get install -y libcgal-dev libgmp-dev libmpfr-dev zlib1g-dev)"
  fi
  if ! cgal_have_all; then
    CGAL_MISSING="CGAL drivers not found in $BENCH_OUT and could not be built"
    log "CGAL column missing: $CGAL_MISSING; running delmesh only"
  fi
else
  CGAL_MISSING="not requested (IMPLS=$IMPLS)"
fi

# wasm column: benches/wasm.mjs runs the same work with the WebAssembly build (pkg/, built
# by `npm run build`) in node; it takes the native CLI's arguments and prints the same
# one-line JSON as `delmesh ... --stats`. report.py shows it as impl "wasm".
wasm_status() {
  if ! want wasm; then echo "not requested (IMPLS=$IMPLS)"
  elif [[ ! -f "$ROOT/pkg/package.json" ]]; then echo "not available (no pkg/ node bindings)"
  elif [[ ! -f "$ROOT/benches/wasm.mjs" ]]; then echo "not available (no benches/wasm.mjs runner)"
  elif ! command -v node >/dev/null; then echo "not available (node not found)"
  else echo ok
  fi
}
WASM=$(wasm_status)
[[ "$WASM" != ok ]] && log "wasm column: $WASM"
WASM_CMD=(node "$ROOT/benches/wasm.mjs")

COMMIT=$(git rev-parse --short HEAD 2>/dev/null || echo unknown)
[[ -n "$(git status --porcelain -- src Cargo.toml Cargo.lock 2>/dev/null)" ]] && COMMIT="$COMMIT-dirty"
RUN_ID=$(date -u +%Y%m%dT%H%M%SZ)-$$
export BENCH_RUN_ID=$RUN_ID BENCH_COMMIT=$COMMIT
log "run $RUN_ID, commit $COMMIT, REPS=$REPS, cases: $(for i in "${SELECTED[@]}"; do printf '%s ' "${CASE_NAME[$i]}"; done)"

# ------------------------------------------------------------------------------- runs
# run_one CASE_INDEX IMPL REP COMMAND...: one fresh process under the timeout; prints the
# merged JSON line on stdout and appends it to results.jsonl.
run_one() {
  local i=$1 impl=$2 rep=$3; shift 3
  local name=${CASE_NAME[$i]} kind=${CASE_KIND[$i]}
  local base="$LOGS/$name.$impl.$rep"
  local t0=$EPOCHREALTIME rc t1 line
  timeout "$TIMEOUT" "$@" >"$base.out" 2>"$base.err"
  rc=$?
  t1=$EPOCHREALTIME
  # Optimization cases: the written mesh measured by the independent checker, then deleted.
  local check=()
  if [[ "$kind" == opt ]]; then
    local mesh="$OUT/meshes/$name.$impl.mesh"
    if [[ $rc -eq 0 && -f "$mesh" ]]; then
      python3 "$ROOT/benches/check_mesh.py" "$mesh" >"$base.check" 2>>"$base.err" && check=(--check "$base.check")
    fi
    rm -f "$mesh"
  fi
  line=$(python3 "$REPORT" record --case "$name" --impl "$impl" --rep "$rep" --kind "$kind" \
           --rc "$rc" --t0 "$t0" --t1 "$t1" --timeout "$TIMEOUT" --stdout "$base.out" --stderr "$base.err" \
           --cmd "$*" "${check[@]}")
  [[ "$line" == \{* ]] || line="{\"case\":\"$name\",\"impl\":\"$impl\",\"rep\":$rep,\"kind\":\"$kind\",\"run\":\"$RUN_ID\",\"error\":\"rc=$rc; report.py record failed\"}"
  echo "$line"
  echo "$line" >> "$RESULTS"
  printf '[bench] rep %s/%s %-22s %-8s rc=%-3s %7.1f s\n' "$rep" "$REPS" "$name" "$impl" "$rc" \
    "$(python3 -c "print($t1 - $t0)")" >&2
}

# --out arguments for WRITE_MESH runs (mesh cases only).
out_args() {
  if [[ "${CASE_KIND[$1]}" == opt ]]; then
    # Optimization cases always write their mesh: it is what check_mesh.py measures.
    mkdir -p "$OUT/meshes"
    echo "--out $OUT/meshes/${CASE_NAME[$1]}.$2.mesh"
    return 0
  fi
  [[ -n "${WRITE_MESH:-}" && "${CASE_KIND[$1]}" == mesh ]] || return 0
  mkdir -p "$OUT/meshes"
  echo "--out $OUT/meshes/${CASE_NAME[$1]}.$2.mesh"
}

for rep in $(seq 1 "$REPS"); do
  for i in "${SELECTED[@]}"; do
    name=${CASE_NAME[$i]}
    if want cgal && [[ -z "$CGAL_MISSING" && "${CASE_CGAL[$i]}" != - ]]; then
      read -r -a cg <<< "${CASE_CGAL[$i]}"
      # shellcheck disable=SC2046
      run_one "$i" cgal "$rep" "$BENCH_OUT/${cg[0]}" "${cg[@]:1}" --case "$name" --rep "$rep" $(out_args "$i" cgal)
    fi
    read -r -a dm <<< "${CASE_DM[$i]}"
    if want delmesh && [[ -z "$DM_MISSING" && "${CASE_DM[$i]}" != - ]]; then
      # shellcheck disable=SC2046
      run_one "$i" delmesh "$rep" "$DELMESH" "${dm[@]}" $(out_args "$i" delmesh)
    fi
    read -r -a wa <<< "${CASE_WASM[$i]}"
    if [[ "$WASM" == ok && "${CASE_WASM[$i]}" != - ]]; then
      run_one "$i" wasm "$rep" "${WASM_CMD[@]}" "${wa[@]}"
    fi
  done
done

# ------------------------------------------------------------------------------- summary
NOTES=()
[[ -n "$CGAL_MISSING" ]] && NOTES+=(--note "CGAL column missing: $CGAL_MISSING")
[[ -n "$DM_MISSING" ]] && NOTES+=(--note "delmesh column missing: $DM_MISSING")
[[ "$WASM" != ok ]] && NOTES+=(--note "wasm column: $WASM")
python3 "$REPORT" summary --run "$RUN_ID" --results "$RESULTS" --reps "$REPS" "${NOTES[@]}" \
  > "$OUT/summary.md"
rc=$?
cat "$OUT/summary.md" >&2
log "wrote $OUT/summary.md; raw runs appended to $RESULTS (run \"$RUN_ID\")"
exit $rc
