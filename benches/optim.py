#!/usr/bin/env python3
"""Optimizer comparison of two delmesh binaries (issue 22): the `optcase` cases of
benches/run.sh (refinement + default optimization, the delmesh side's arguments read from
run.sh, so there is one list), each run writing its mesh (Medit) and measured by the
independent checker benches/check_mesh.py (min/max dihedral angle, angles below 10 degrees),
with the run's own total time from --stats (refine + optimize). The binaries alternate
within each repetition (A, B, A, B, ...), so load on this shared machine hits both alike.

    python3 benches/optim.py [--base BIN] [--new BIN] [--reps 3] [--cases REGEX] [--extra ARGS]

stdout: one JSON line per run: {"case", "impl" ("base" or "new"), "rep", "total_s", "refine_s",
        "optimize_s", "min_dihedral_deg", "max_dihedral_deg", "dihedral_lt_10" (checker),
        "fixed_slivers", "delaunay" (the run's --stats when it has them)};
        then one line per case and impl with the medians ("summary": true) and, per case,
        the ratio of the medians' total times (new / base).
Also appended to benches/out/optim.jsonl.
"""
import argparse
import json
import os
import re
import statistics
import subprocess
import sys
import tempfile

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def optcases():
    """(name, delmesh arguments) of every `optcase` in benches/run.sh."""
    text = open(os.path.join(ROOT, "benches", "run.sh")).read().replace("\\\n", " ")
    cases = []
    for m in re.finditer(r'^optcase\s+(\S+)\s+"[^"]*"\s+"([^"]*)"', text, re.M):
        args = m.group(2).replace("$ROOT", ROOT).split()
        cases.append((m.group(1), args))
    return cases


def run(binary, args, out):
    r = subprocess.run([binary] + args + ["--out", out], capture_output=True, text=True)
    if r.returncode != 0:
        return {"error": f"exit {r.returncode}: {r.stderr.strip()[-300:]}"}
    stats = json.loads(r.stdout.strip().splitlines()[-1])
    chk = subprocess.run([sys.executable, os.path.join(ROOT, "benches", "check_mesh.py"), out], capture_output=True, text=True)
    check = json.loads(chk.stdout)
    os.remove(out)
    return {
        "total_s": stats["total_s"],
        "refine_s": stats["refine_s"],
        "optimize_s": stats["optimize_s"],
        "min_dihedral_deg": check["min_dihedral_deg"],
        "max_dihedral_deg": check["max_dihedral_deg"],
        "dihedral_lt_10": check["dihedral_lt_10"],
        "cells": check["cells"],
        "fixed_slivers": stats.get("fixed_slivers"),
        "delaunay": stats.get("delaunay"),
    }


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--base", default="/work/base/target/release/delmesh")
    ap.add_argument("--new", default=os.path.join(ROOT, "target", "release", "delmesh"))
    ap.add_argument("--reps", type=int, default=3)
    ap.add_argument("--cases", default="")
    ap.add_argument("--extra", default="", help="arguments added to the new binary's runs only")
    a = ap.parse_args()
    cases = [c for c in optcases() if re.search(a.cases, c[0])]
    os.makedirs(os.path.join(ROOT, "benches", "out"), exist_ok=True)
    log = open(os.path.join(ROOT, "benches", "out", "optim.jsonl"), "a")
    rows = []
    tmp = tempfile.mkdtemp(prefix="delmesh-optim-")
    for rep in range(1, a.reps + 1):
        for name, args in cases:
            for impl, binary, extra in (("base", a.base, []), ("new", a.new, a.extra.split())):
                r = dict(case=name, impl=impl, rep=rep, **run(binary, [x for x in args if x != "--stats"] + ["--stats"] + extra, os.path.join(tmp, "m.mesh")))
                rows.append(r)
                line = json.dumps(r)
                print(line, flush=True)
                log.write(line + "\n")
                print(f"[optim] rep {rep} {name} {impl}: {r.get('total_s', r.get('error'))}", file=sys.stderr)
    for name, _ in cases:
        med = {}
        for impl in ("base", "new"):
            rs = [r for r in rows if r["case"] == name and r["impl"] == impl and "error" not in r]
            if not rs:
                continue
            m = {k: statistics.median(r[k] for r in rs) for k in ("total_s", "refine_s", "optimize_s", "min_dihedral_deg", "max_dihedral_deg", "dihedral_lt_10")}
            m["worst_min_dihedral_deg"] = min(r["min_dihedral_deg"] for r in rs)
            m["worst_max_dihedral_deg"] = max(r["max_dihedral_deg"] for r in rs)
            med[impl] = m
            line = json.dumps(dict(summary=True, case=name, impl=impl, runs=len(rs), **m))
            print(line)
            log.write(line + "\n")
        if "base" in med and "new" in med:
            line = json.dumps(dict(summary=True, case=name, total_ratio=med["new"]["total_s"] / med["base"]["total_s"]))
            print(line)
            log.write(line + "\n")


if __name__ == "__main__":
    main()
