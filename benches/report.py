#!/usr/bin/env python3
"""Helpers of benches/run.sh (standard library only).

  report.py record  --case C --impl I --rep K --kind KIND --rc RC --t0 T --t1 T
                    --timeout S --stdout FILE --stderr FILE --cmd "..."
      One JSON line for one run: {"case","impl","rep","kind","run","commit","wall_s",
      ...the tool's own keys...}, or with "error" when the run failed. With --check FILE
      (benches/check_mesh.py's line for the mesh the run wrote), its keys are added with the
      prefix "check_".

  report.py summary --results results.jsonl [--run RUN_ID] [--reps N] [--note TEXT]...
      Markdown summary (medians per case and implementation) of one invocation of run.sh
      (default: the last one in the file).
"""
import argparse
import json
import os
import platform
import statistics
import subprocess
import sys
import time

# Goals (benches/README.md).
DT_RATIO_GOAL = 1.5  # delmesh points/s over CGAL's, bulk and incremental
DT_BYTES_PER_TET_GOAL = 60  # delmesh peak RSS per tetrahedron, at 1M points
DT_BYTES_MIN_POINTS = 1_000_000
MESH_VERTEX_RATIO = (0.75, 1.33)  # delmesh vertices over CGAL's
MESH_TIME_GOAL = 2.0  # CGAL refinement time over delmesh's
MESH_RSS_GOAL = 3.0  # CGAL peak RSS over delmesh's
OPT_DIHEDRAL_MARGIN = 2.0  # optimized min dihedral (degrees): delmesh >= CGAL's + this

# The keys compared, per implementation family ("wasm" prints delmesh's keys).
KEYS = {
    "delaunay": {
        "cgal": {"pps": "pts_per_s", "s": "t_insert", "rss": "rss_peak_mb", "cells": "nc", "n": "n"},
        "delmesh": {"pps": "points_per_s", "s": "seconds", "rss": "peak_rss_mb", "cells": "cells", "n": "points"},
    },
    "mesh": {
        "cgal": {"nv": "nv", "t": "t_refine", "rss": "rss_peak_mb", "dih": "dih_min", "fang": "fang_min",
                 "lt10": "dih_lt10", "nc": "nc"},
        "delmesh": {"nv": "vertices", "t": "refine_s", "rss": "peak_rss_mb", "dih": "min_dihedral_deg",
                    "fang": "min_facet_angle_deg", "lt10": "dihedral_lt_10", "nc": "cells"},
    },
}


def family(impl):
    return "cgal" if impl == "cgal" else "delmesh"


# --------------------------------------------------------------------------- record
def record(a):
    head = {
        "case": a.case,
        "impl": a.impl,
        "rep": a.rep,
        "kind": a.kind,
        "run": os.environ.get("BENCH_RUN_ID", ""),
        "commit": os.environ.get("BENCH_COMMIT", ""),
        "wall_s": round(float(a.t1) - float(a.t0), 3),
    }
    out = open(a.stdout, errors="replace").read() if os.path.exists(a.stdout) else ""
    err = open(a.stderr, errors="replace").read() if os.path.exists(a.stderr) else ""
    tool = None
    for ln in reversed(out.splitlines()):
        ln = ln.strip()
        if ln.startswith("{"):
            try:
                tool = json.loads(ln)
            except json.JSONDecodeError:
                pass
            break
    rc = int(a.rc)
    if rc == 0 and isinstance(tool, dict):
        for k, v in tool.items():
            if k not in head:
                head[k] = v
    else:
        if rc == 124:
            why = f"timeout after {a.timeout} s"
        elif rc > 128:
            why = f"killed by signal {rc - 128}"
        elif rc == 0:
            why = "no JSON line on stdout"
        else:
            why = f"exit code {rc}"
        tail = " ".join(err.strip().splitlines()[-3:])[-300:]
        head["error"] = f"{why}: {tail}" if tail else why
        head["cmd"] = a.cmd
        if isinstance(tool, dict):  # e.g. a budget stop (exit 3) still prints its stats
            head["partial"] = tool
    if a.check and os.path.exists(a.check):
        try:
            chk = json.loads(open(a.check).read().strip().splitlines()[-1])
            for k, v in chk.items():
                if k not in ("file", "case", "impl"):
                    head["check_" + k] = v
        except (json.JSONDecodeError, IndexError):
            head.setdefault("error", "check_mesh.py gave no JSON line")
    print(json.dumps(head, separators=(",", ":")))


def total_s(r):
    """Refinement + optimization seconds: CGAL's t_total, delmesh's refine_s + optimize_s."""
    if r["impl"] == "cgal":
        return r.get("t_total")
    a, b = r.get("refine_s"), r.get("optimize_s")
    return a + b if isinstance(a, (int, float)) and isinstance(b, (int, float)) else None


# --------------------------------------------------------------------------- summary
def med(rows, key):
    vals = [r[key] for r in rows if isinstance(r.get(key), (int, float))]
    return statistics.median(vals) if vals else None


def spread(rows, key):
    """(max - min) / median of a metric over the repetitions, in percent."""
    vals = [r[key] for r in rows if isinstance(r.get(key), (int, float))]
    if len(vals) < 2 or not statistics.median(vals):
        return None
    return 100.0 * (max(vals) - min(vals)) / statistics.median(vals)


def paired(A, B, ka, kb):
    """Median over the repetitions of A[rep][ka] / B[rep][kb]: the two runs of a pair ran back
    to back, so slow changes of the machine's load cancel out of each ratio."""
    a = {r["rep"]: r.get(ka) for r in A}
    b = {r["rep"]: r.get(kb) for r in B}
    vals = [a[k] / b[k] for k in a if k in b and isinstance(a[k], (int, float))
            and isinstance(b[k], (int, float)) and b[k]]
    return statistics.median(vals) if vals else None


def fmt(x, nd=None, thousands=False):
    if x is None:
        return "missing"
    if thousands:
        return f"{x:,.0f}"
    if nd is not None:
        return f"{x:.{nd}f}"
    ax = abs(x)
    if ax >= 100:
        return f"{x:.0f}"
    if ax >= 10:
        return f"{x:.1f}"
    if ax >= 1:
        return f"{x:.2f}"
    return f"{x:.3g}"


def ratio(a, b):
    if a is None or b is None or b == 0:
        return None
    return a / b


class Goals:
    def __init__(self):
        self.met, self.total, self.failed, self.missing = 0, 0, [], []

    def mark(self, what, value, ok):
        """'met' or '**not met**'; 'n/a' (not counted) when a side is missing."""
        if value is None:
            self.missing.append(what)
            return "n/a"
        self.total += 1
        if ok:
            self.met += 1
            return "met"
        self.failed.append(what)
        return "**not met**"


def load(path, run):
    rows = []
    with open(path) as f:
        for ln in f:
            ln = ln.strip()
            if not ln:
                continue
            try:
                rows.append(json.loads(ln))
            except json.JSONDecodeError:
                continue
    if run is None:
        runs = [r.get("run") for r in rows if r.get("run")]
        run = runs[-1] if runs else None
    return run, [r for r in rows if r.get("run") == run]


def machine():
    cpu = platform.processor() or platform.machine()
    try:
        for ln in open("/proc/cpuinfo"):
            if ln.startswith("model name"):
                cpu = ln.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    mem = ""
    try:
        for ln in open("/proc/meminfo"):
            if ln.startswith("MemTotal"):
                mem = f", {int(ln.split()[1]) / 2**20:.1f} GiB RAM"
                break
    except OSError:
        pass
    return f"{os.cpu_count()} CPUs ({cpu}){mem}, {platform.system()} {platform.release()}"


def summary(a):
    run, rows = load(a.results, a.run)
    out = []
    p = out.append
    if not rows:
        p(f"No runs found in {a.results}" + (f" for run {run}" if run else "") + ".")
        print("\n".join(out))
        return 1
    commit = next((r.get("commit") for r in rows if r.get("commit")), "unknown")
    cgal_ver = next((r.get("cgal") for r in rows if r.get("cgal")), None)
    try:
        started = time.strftime("%Y-%m-%d %H:%M UTC", time.strptime(run[:16], "%Y%m%dT%H%M%SZ"))
    except (TypeError, ValueError):
        started = "start unknown"
    p(f"Benchmark run `{run}` (started {started}), delmesh commit `{commit}`"
      + (f", CGAL {cgal_ver}" if cgal_ver else "") + ".")
    p(f"Machine: {machine()}.")
    reps = max((r.get("rep", 0) for r in rows), default=0)
    p(f"Medians over {reps} repetition(s) per case and implementation, runs interleaved "
      "(CGAL then delmesh for each case, cases in turn).")
    for n in a.note or []:
        p(f"Note: {n}.")
    p("")

    cases = []
    for r in rows:
        if r["case"] not in cases:
            cases.append(r["case"])
    by = {}
    for r in rows:
        by.setdefault((r["case"], r["impl"]), []).append(r)
    kind_of = {r["case"]: r.get("kind", "mesh") for r in rows}
    goals = Goals()
    errors = []
    warnings = []

    def ok_rows(c, impl):
        rs = by.get((c, impl), [])
        for r in rs:
            if "error" in r:
                errors.append(f"{c} / {impl} rep {r.get('rep')}: {r['error']}")
        return [r for r in rs if "error" not in r]

    def nruns(c):
        parts = []
        for impl in ("delmesh", "cgal", "wasm"):
            rs = by.get((c, impl), [])
            if rs:
                parts.append(f"{sum('error' not in r for r in rs)}/{len(rs)}")
            elif impl != "wasm":
                parts.append("0")
        return " ".join(parts)

    # ---- Delaunay
    dt = [c for c in cases if kind_of[c] == "delaunay"]
    if dt:
        p("### Delaunay triangulation (uniform random points in the unit cube)")
        p("")
        p(f"| case | points/s delmesh | points/s CGAL | ratio delmesh/CGAL (goal >= {DT_RATIO_GOAL}) "
          "| s delmesh | s CGAL | peak RSS MB delmesh | peak RSS MB CGAL "
          f"| B/tet delmesh (goal <= {DT_BYTES_PER_TET_GOAL} at 1M) | B/tet CGAL | tets delmesh / CGAL "
          "| paired ratio | time spread % d / C | ok runs d C |")
        p("|---|---|---|---|---|---|---|---|---|---|---|---|---|---|")
        for c in dt:
            D, C = ok_rows(c, "delmesh"), ok_rows(c, "cgal")
            kd, kc = KEYS["delaunay"]["delmesh"], KEYS["delaunay"]["cgal"]
            dp, cp = med(D, kd["pps"]), med(C, kc["pps"])
            rt = ratio(dp, cp)
            rt_s = f"{fmt(rt, 2)} ({goals.mark(f'{c}: throughput ratio', rt, rt is not None and rt >= DT_RATIO_GOAL)})"
            drss, crss = med(D, kd["rss"]), med(C, kc["rss"])
            dcells, ccells = med(D, kd["cells"]), med(C, kc["cells"])
            bpt = drss * 2**20 / dcells if drss is not None and dcells else None
            cbpt = crss * 2**20 / ccells if crss is not None and ccells else None
            npts = med(D, kd["n"]) or med(C, kc["n"]) or 0
            bpt_s = fmt(bpt, 1)
            if npts >= DT_BYTES_MIN_POINTS:
                bpt_s += f" ({goals.mark(f'{c}: bytes per tet', bpt, bpt is not None and bpt <= DT_BYTES_PER_TET_GOAL)})"
            sd, sc = spread(D, kd["s"]), spread(C, kc["s"])
            p(f"| {c} | {fmt(dp, thousands=True)} | {fmt(cp, thousands=True)} | {rt_s} "
              f"| {fmt(med(D, kd['s']))} | {fmt(med(C, kc['s']))} | {fmt(drss, 1)} | {fmt(crss, 1)} "
              f"| {bpt_s} | {fmt(cbpt, 1)} | {fmt(dcells, thousands=True)} / {fmt(ccells, thousands=True)} "
              f"| {fmt(paired(D, C, kd['pps'], kc['pps']), 2)} | {fmt(sd, 0)} / {fmt(sc, 0)} | {nruns(c)} |")
            for r in D:
                if r.get("duplicates") or r.get("hidden"):
                    warnings.append(f"{c} rep {r['rep']}: delmesh reports {r.get('duplicates')} duplicates, "
                                    f"{r.get('hidden')} hidden points")
        p("")

    # ---- meshing
    # Cases run only in wasm (the JavaScript batch oracle) have their own line below.
    ms = [c for c in cases if kind_of[c] == "mesh" and (by.get((c, "delmesh")) or by.get((c, "cgal")))]
    if ms:
        lo, hi = MESH_VERTEX_RATIO
        p("### Mesh generation, refinement only (CGAL `--opt none`)")
        p("")
        p(f"| case | vertices delmesh | vertices CGAL | ratio d/C (goal {lo}-{hi}) "
          f"| refine s delmesh | refine s CGAL | time ratio CGAL/d (goal >= {MESH_TIME_GOAL:g}) "
          f"| peak RSS MB delmesh | peak RSS MB CGAL | RSS ratio CGAL/d (goal >= {MESH_RSS_GOAL:g}) "
          "| min dihedral ° d / C | #dihedral<10° d / C | facet angle min ° d / C "
          "| paired time ratio | time spread % d / C | ok runs d C |")
        p("|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|")
        for c in ms:
            D, C = ok_rows(c, "delmesh"), ok_rows(c, "cgal")
            kd, kc = KEYS["mesh"]["delmesh"], KEYS["mesh"]["cgal"]
            dnv, cnv = med(D, kd["nv"]), med(C, kc["nv"])
            vr = ratio(dnv, cnv)
            vr_s = f"{fmt(vr, 2)} ({goals.mark(f'{c}: vertex ratio', vr, vr is not None and lo <= vr <= hi)})"
            dt_, ct = med(D, kd["t"]), med(C, kc["t"])
            tr = ratio(ct, dt_)
            tr_s = f"{fmt(tr, 2)} ({goals.mark(f'{c}: time ratio', tr, tr is not None and tr >= MESH_TIME_GOAL)})"
            drss, crss = med(D, kd["rss"]), med(C, kc["rss"])
            rr = ratio(crss, drss)
            rr_s = f"{fmt(rr, 2)} ({goals.mark(f'{c}: memory ratio', rr, rr is not None and rr >= MESH_RSS_GOAL)})"
            p(f"| {c} | {fmt(dnv, thousands=True)} | {fmt(cnv, thousands=True)} | {vr_s} "
              f"| {fmt(dt_)} | {fmt(ct)} | {tr_s} | {fmt(drss, 1)} | {fmt(crss, 1)} | {rr_s} "
              f"| {fmt(med(D, kd['dih']), 3)} / {fmt(med(C, kc['dih']), 3)} "
              f"| {fmt(med(D, kd['lt10']), thousands=True)} / {fmt(med(C, kc['lt10']), thousands=True)} "
              f"| {fmt(med(D, kd['fang']), 2)} / {fmt(med(C, kc['fang']), 2)} "
              f"| {fmt(paired(C, D, kc['t'], kd['t']), 2)} "
              f"| {fmt(spread(D, kd['t']), 0)} / {fmt(spread(C, kc['t']), 0)} | {nruns(c)} |")
            for impl, rs, key in (("delmesh", D, kd["nv"]), ("cgal", C, kc["nv"])):
                vals = {r.get(key) for r in rs}
                if len(vals) > 1:
                    warnings.append(f"{c}: {impl}'s vertex count differs between repetitions: {sorted(vals)}")
            for r in D:
                if r.get("complete") is False:
                    warnings.append(f"{c} rep {r['rep']}: delmesh stopped on a budget (complete=false)")
        p("")

    # ---- optimization: CGAL's default perturb + exude against delmesh's default stages,
    # measured on the written meshes (check_* keys from benches/check_mesh.py).
    op = [c for c in cases if kind_of[c] == "opt"]
    if op:
        p("### Mesh optimization (CGAL `--opt perturb:tl=ref,exude:tl=ref` vs delmesh's default perturb + exude), measured on the written meshes")
        p("")
        p(f"| case | vertices d / C | refine s d / C | optimize s d / C | total s d / C "
          "| total ratio CGAL/d (goal >= 1) "
          f"| min dihedral ° d / C (goal d >= C + {OPT_DIHEDRAL_MARGIN:g}) "
          "| #dihedral<10° d / C (goal d <= C) | #dihedral<5° d / C | max dihedral ° d / C "
          "| inverted d / C | paired total ratio | ok runs d C |")
        p("|---|---|---|---|---|---|---|---|---|---|---|---|---|")
        for c in op:
            D, C = ok_rows(c, "delmesh"), ok_rows(c, "cgal")
            for rs in (D, C):
                for r in rs:
                    r["total_s"] = total_s(r)
            dtot, ctot = med(D, "total_s"), med(C, "total_s")
            tr = ratio(ctot, dtot)
            tr_s = f"{fmt(tr, 2)} ({goals.mark(f'{c}: total time', tr, tr is not None and tr >= 1.0)})"
            dd, cd = med(D, "check_min_dihedral_deg"), med(C, "check_min_dihedral_deg")
            margin = dd - cd if dd is not None and cd is not None else None
            dd_s = (f"{fmt(dd, 2)} / {fmt(cd, 2)} (+{fmt(margin, 2)}: "
                    f"{goals.mark(f'{c}: min dihedral', margin, margin is not None and margin >= OPT_DIHEDRAL_MARGIN)})")
            dl, cl = med(D, "check_dihedral_lt_10"), med(C, "check_dihedral_lt_10")
            ok10 = dl is not None and cl is not None and dl <= cl
            dl_s = (f"{fmt(dl, thousands=True)} / {fmt(cl, thousands=True)} "
                    f"({goals.mark(f'{c}: angles below 10', dl if cl is not None else None, ok10)})")
            p(f"| {c} | {fmt(med(D, 'check_vertices'), thousands=True)} / {fmt(med(C, 'check_vertices'), thousands=True)} "
              f"| {fmt(med(D, 'refine_s'))} / {fmt(med(C, 't_refine'))} "
              f"| {fmt(med(D, 'optimize_s'))} / {fmt(med(C, 't_opt'))} "
              f"| {fmt(dtot)} / {fmt(ctot)} | {tr_s} | {dd_s} | {dl_s} "
              f"| {fmt(med(D, 'check_dihedral_lt_5'), thousands=True)} / {fmt(med(C, 'check_dihedral_lt_5'), thousands=True)} "
              f"| {fmt(med(D, 'check_max_dihedral_deg'), 1)} / {fmt(med(C, 'check_max_dihedral_deg'), 1)} "
              f"| {fmt(med(D, 'check_inverted'))} / {fmt(med(C, 'check_inverted'))} "
              f"| {fmt(paired(C, D, 'total_s', 'total_s'), 2)} | {nruns(c)} |")
            for r in D:
                s_ = r.get("min_dihedral_deg")
                k_ = r.get("check_min_dihedral_deg")
                if isinstance(s_, (int, float)) and isinstance(k_, (int, float)) and abs(s_ - k_) > 0.01:
                    warnings.append(f"{c} rep {r['rep']}: delmesh's own min dihedral {s_} differs from the written mesh's {k_}")
                if "check_min_dihedral_deg" not in r:
                    warnings.append(f"{c} rep {r['rep']}: delmesh's mesh was not checked")
            for r in C:
                if "check_min_dihedral_deg" not in r:
                    warnings.append(f"{c} rep {r['rep']}: CGAL's mesh was not checked")
        p("")
        p("Optimization columns: refine = delmesh `refine_s` / CGAL `t_refine`; optimize = delmesh "
          "`optimize_s` / CGAL `t_opt` (perturb_mesh_3 + exude_mesh_3); total = their sum. Angles, "
          "vertices (of the written file) and inverted tetrahedra are measured by "
          "benches/check_mesh.py on the Medit files both sides wrote, not taken from the tools.")
        p("")

    # ---- wasm (when the hook is enabled, benches/wasm.mjs prints delmesh's keys)
    wasm_cases = [c for c in cases if by.get((c, "wasm"))]
    if wasm_cases:
        p("### WebAssembly (node) vs native delmesh")
        p("")
        p("| case | wasm s | native s | wasm/native | wasm points/s vs CGAL native (goal >= 0.8) | peak RSS MB wasm | ok runs |")
        p("|---|---|---|---|---|---|---|")
        p_rows = []
        for c in wasm_cases:
            W, D = ok_rows(c, "wasm"), [r for r in by.get((c, "delmesh"), []) if "error" not in r]
            k = "seconds" if kind_of[c] == "delaunay" else "refine_s"
            w, d = med(W, k), med(D, k)
            r = ratio(w, d)
            verdict = goals.mark(f"{c} wasm/native <= 1.6", r, r is not None and r <= 1.6) if kind_of[c] == "mesh" and D else ""
            vs_cgal = ""
            if kind_of[c] == "delaunay":
                C = [r for r in by.get((c, "cgal"), []) if "error" not in r]
                rc = ratio(med(W, "points_per_s"), med(C, "pts_per_s")) if C else None
                vs_cgal = f"{fmt(rc, 2)} ({goals.mark(f'{c} wasm vs CGAL native >= 0.8', rc, rc is not None and rc >= 0.8)})"
            p_rows.append(f"| {c} | {fmt(w)} | {fmt(d)} | {fmt(r, 2)} {verdict} | {vs_cgal} | {fmt(med(W, 'peak_rss_mb'), 1)} "
                          f"| {len(W)}/{len(by[(c, 'wasm')])} |")
        for row in p_rows:
            p(row)
        p("")
        # A JavaScript batch oracle against the built-in shape, both in wasm.
        if by.get(("sphere_batch_s0.05", "wasm")) and by.get(("sphere_s0.05", "wasm")):
            b = med(ok_rows("sphere_batch_s0.05", "wasm"), "refine_s")
            s0 = med(ok_rows("sphere_s0.05", "wasm"), "refine_s")
            r = ratio(b, s0)
            p(f"JavaScript `batch` sphere vs built-in sphere (wasm, s0.05): {fmt(b)} s vs {fmt(s0)} s, "
              f"ratio {fmt(r, 2)} ({goals.mark('batch sphere <= 2x built-in', r, r is not None and r <= 2.0)}).")
            p("")

    p(f"Goals met: {goals.met} of {goals.total}."
      + (" Not met: " + "; ".join(goals.failed) + "." if goals.failed else "")
      + (" Not measured (a side missing): " + "; ".join(goals.missing) + "." if goals.missing else ""))
    p("")
    p("Columns: medians of each metric over the repetitions; ratios of those medians. "
      "Delaunay: seconds of the insertion only (point generation excluded); B/tet = peak RSS "
      "(whole process, points included) x 2^20 / finite tetrahedra. Meshing: delmesh `refine_s` "
      "vs CGAL `t_refine` (make_mesh_3 without optimisation); peak RSS of the whole process "
      "(`peak_rss_mb` vs CGAL `rss_peak_mb`); vertices = vertices of cells in the complex. "
      "Paired ratio = median over the repetitions of the same ratio taken within each "
      "repetition (the two runs were back to back), less sensitive to slow load changes; the "
      "goals are judged on the ratio of the medians. "
      "Time spread = (max - min) / median over the repetitions: a large spread means a noisy "
      "machine during the run.")
    if warnings or errors:
        p("")
        for w in warnings:
            p(f"- warning: {w}")
        for e in errors:
            p(f"- error: {e}")
    print("\n".join(out))
    return 0


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = ap.add_subparsers(dest="action", required=True)
    r = sub.add_parser("record")
    for k in ("case", "impl", "kind", "rc", "t0", "t1", "timeout", "stdout", "stderr", "cmd"):
        r.add_argument("--" + k, required=True)
    r.add_argument("--rep", type=int, required=True)
    r.add_argument("--check")
    s = sub.add_parser("summary")
    s.add_argument("--results", required=True)
    s.add_argument("--run")
    s.add_argument("--reps", type=int)
    s.add_argument("--note", action="append")
    a = ap.parse_args()
    if a.action == "record":
        record(a)
        return 0
    return summary(a)


if __name__ == "__main__":
    sys.exit(main())
