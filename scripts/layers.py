#!/usr/bin/env python3
"""The import graph between the top-level modules of src/, checked against the layer order.

Usage: python3 scripts/layers.py [--root DIR] [--fail-on KINDS] [--strict] [--quiet] [--self-test]

(`--self-test` alone runs only the self-test; with `--fail-on` or `--root` it runs the
self-test, then the check.)

Reads every .rs file under DIR/src (default: the repository holding this script) and finds
which top-level module of the crate each one uses:

  * `crate::x::...` and `$crate::x::...` anywhere in code (a `use` or a path in an expression),
    `use crate::{x::..., y::...}` groups;
  * `super::` chains, resolved from the file's module path (src/domain/build.rs is
    domain::build; inline `mod name { ... }` blocks and `#[path]` modules count) up to the
    crate root, where the next name is the top-level module;
  * in src/bin/** (a separate crate), `delmesh::x::...` paths.

Comments, string and character literals are skipped. A file belongs to the top-level module
of its first path component under src/ (src/criteria.rs is `criteria`, src/domain/** is
`domain`, src/bin/** is `bin`); src/lib.rs (re-exports only) is left out.

It prints the graph (each edge with the number of places), then the findings:

  cycles   a cycle between top-level modules (a strongly connected component of the graph),
           with the edges inside it and the files/lines that make them;
  upward   an import from a module to one in a higher layer of LAYERS below, or to another
           module of its own layer;
  unknown  a top-level module that LAYERS does not place (add it to LAYERS);
  files    files over 1,000 lines in src/ that are not test files (a test file is named
           tests.rs or *_tests.rs or lies in a tests/ directory);
  fns      functions over 150 lines: from the line of `fn` to the line of the brace that
           closes its body (braces matched after removing comments and literals; a nested
           fn is counted on its own and inside its parent; trait method declarations without
           a body are not functions here).

`--fail-on` takes a comma-separated list of these kinds (default: cycles,upward,unknown) and
exits 1 if any finding of those kinds is left; `--fail-on all` means every kind. ALLOWED
below lists edges that are known and owned by a pending change: they are printed but not
counted as cycles or upward imports (empty the list when that change lands; `--strict`
ignores it).

`--self-test` builds small trees in a temporary directory (a clean one, one with a cycle, one
with an upward import, one with a long function) and checks the verdicts.
"""

import os
import re
import sys
import tempfile

# The layer order, lowest first (ARCHITECTURE.md "Layers" draws the same). A module may use
# modules of lower layers only; using a higher one, or another module of its own layer (the
# modules of one layer are siblings: refine and optimize share nothing but what lies below
# them), is an upward import.
LAYERS = [
    ["sys", "rng"],                   # platform helpers, seeded random numbers
    ["util"],                         # shared structures (IndexedHeap, FixedMap, OUTWARD)
    ["warning"],                      # typed warnings (pipeline's, issue 20; std only)
    ["error"],                        # error codes shared by the boundaries
    ["geometry"],                     # exact predicates, approximate constructions
    ["delaunay"],                     # the triangulation (topology)
    ["model"],                        # data domains are built from (surfaces, images, polylines)
    ["domain"],                       # the oracle and its models
    ["criteria"],                     # facet and cell criteria, sizing fields
    ["complex"],                      # the mesh complex (triangulation + restrictions)
    ["mesh"],                         # the output mesh extracted from the complex
    ["elevate"],                      # second-order elements from a mesh (order2's, issue 21)
    ["io"],                           # readers and writers
    ["input"],                        # domains built from files and options (above domain, io)
    ["refine", "optimize"],           # refinement and optimization on the complex
    ["pipeline"],                     # the stages in order, one budget
    ["wasm", "bin"],                  # the bindings and the CLI
]

# Edges tolerated until the change that removes them lands: (from, to) -> who removes them.
ALLOWED = {
    # (from, to): "owner (why)" for a known edge against the order, tolerated until it is
    # fixed. Empty: every edge points down.
}

FILE_LIMIT = 1000
FN_LIMIT = 150
KINDS = ["cycles", "upward", "unknown", "files", "fns"]


def strip_code(text):
    """Returns `text` with comments, string and char literals replaced by spaces (newlines
    kept, so line numbers stay right)."""
    out = []
    i, n = 0, len(text)
    while i < n:
        c = text[i]
        if text.startswith("//", i):
            j = text.find("\n", i)
            j = n if j < 0 else j
            out.append(" " * (j - i))
            i = j
        elif text.startswith("/*", i):
            depth, j = 1, i + 2
            while j < n and depth:
                if text.startswith("/*", j):
                    depth, j = depth + 1, j + 2
                elif text.startswith("*/", j):
                    depth, j = depth - 1, j + 2
                else:
                    j += 1
            out.append(re.sub(r"[^\n]", " ", text[i:j]))
            i = j
        elif c == "r" and re.match(r'r#*"', text[i:i + 260]) and not (
                i > 0 and (text[i - 1].isalnum() or text[i - 1] == "_")
                and not (text[i - 1] == "b" and (i < 2 or not (text[i - 2].isalnum()
                                                             or text[i - 2] == "_")))):
            m = re.match(r'r(#*)"', text[i:])
            close = '"' + m.group(1)
            j = text.find(close, i + len(m.group(0)))
            j = n if j < 0 else j + len(close)
            out.append(re.sub(r"[^\n]", " ", text[i:j]))
            i = j
        elif c == '"':
            j = i + 1
            while j < n and text[j] != '"':
                j += 2 if text[j] == "\\" else 1
            j = min(j + 1, n)
            out.append(re.sub(r"[^\n]", " ", text[i:j]))
            i = j
        elif c == "'":
            # a char literal ('a', '\n', '\u{..}') or a lifetime ('a): only literals are removed
            m = re.match(r"'(\\.[^']*|[^\\'])'", text[i:i + 16])
            if m:
                out.append(" " * len(m.group(0)))
                i += len(m.group(0))
            else:
                out.append(c)
                i += 1
        else:
            out.append(c)
            i += 1
    return "".join(out)


def line_of(starts, pos):
    """1-based line number of offset `pos`, given the offsets where lines start."""
    lo, hi = 0, len(starts)
    while hi - lo > 1:
        mid = (lo + hi) // 2
        if starts[mid] <= pos:
            lo = mid
        else:
            hi = mid
    return lo + 1


def module_path(rel, path_mods):
    """The module path of file `rel` (relative to src/): ['domain', 'build'] for
    domain/build.rs, ['domain'] for domain/mod.rs, [] for lib.rs."""
    if rel in path_mods:
        return path_mods[rel]
    parts = rel[:-3].split("/")
    if parts[-1] == "mod":
        parts = parts[:-1]
    if parts == ["lib"]:
        return []
    return parts


def top_of(rel):
    parts = rel.split("/")
    if parts[0] == "bin":
        return "bin"
    if len(parts) == 1:
        return parts[0][:-3]
    return parts[0]


IDENT = r"[A-Za-z_][A-Za-z0-9_]*"
TOKEN = re.compile(
    r"(?P<mod>\bmod\s+(?P<modname>" + IDENT + r")\s*\{)"
    r"|(?P<open>\{)|(?P<close>\})"
    r"|(?P<crate>(?<![A-Za-z0-9_:])\$?crate\s*::\s*(?P<cratenext>" + IDENT + r"|\{))"
    r"|(?P<ext>(?<![A-Za-z0-9_:])delmesh\s*::\s*(?P<extnext>" + IDENT + r"|\{))"
    r"|(?P<sup>(?<![A-Za-z0-9_:])(?:super\s*::\s*)+(?P<supnext>" + IDENT + r"|\{|\*)?)")


def group_heads(code, pos):
    """The first names inside the `{ ... }` group starting at `pos` (at top level of it)."""
    depth, j, heads, expect = 0, pos, [], True
    while j < len(code):
        c = code[j]
        if c == "{":
            depth += 1
            j += 1
            if depth == 1:
                expect = True
            continue
        if c == "}":
            depth -= 1
            j += 1
            if depth == 0:
                break
            continue
        if depth == 1 and c == ",":
            expect = True
            j += 1
            continue
        m = re.match(IDENT, code[j:])
        if m and depth == 1 and expect:
            heads.append((m.group(0), j))
            expect = False
            j += len(m.group(0))
            continue
        if m:
            j += len(m.group(0))
            continue
        j += 1
    return heads


def scan_imports(rel, code, starts, path_mods, tops):
    """Yields (target top-level module, line) for every use of another module in `code`."""
    base = module_path(rel, path_mods)
    is_bin = top_of(rel) == "bin"
    depth = 0
    inline = []  # (name, brace depth at which its block opened)
    for m in TOKEN.finditer(code):
        if m.group("mod"):
            depth += 1
            inline.append((m.group("modname"), depth))
        elif m.group("open"):
            depth += 1
        elif m.group("close"):
            if inline and inline[-1][1] == depth:
                inline.pop()
            depth -= 1
        elif m.group("crate") or m.group("ext"):
            if m.group("ext") and not is_bin:
                continue
            nxt = m.group("cratenext") or m.group("extnext")
            if nxt == "{":
                for name, at in group_heads(code, m.end() - 1):
                    if name in tops:
                        yield name, line_of(starts, at)
            elif nxt in tops:
                yield nxt, line_of(starts, m.start())
        elif m.group("sup"):
            if is_bin:
                continue
            k = m.group(0).count("super")
            here = base + [name for name, _ in inline]
            if k < len(here):
                continue  # stays inside the file's own top-level module
            nxt = m.group("supnext")
            if nxt == "{":
                for name, at in group_heads(code, m.end() - 1):
                    if name in tops:
                        yield name, line_of(starts, at)
            elif nxt and nxt in tops:
                yield nxt, line_of(starts, m.start())


FN = re.compile(r"\bfn\s+(" + IDENT + r")")


def long_functions(code, starts, limit):
    """(name, first line, number of lines) of every fn whose body spans more than `limit`
    lines."""
    found = []
    for m in FN.finditer(code):
        # the body starts at the first `{` after the signature, unless a `;` comes first
        # (a declaration). Parentheses and brackets in the signature are skipped over; a `{`
        # inside them would be a const generic block, which this code does not have.
        j, paren = m.end(), 0
        while j < len(code):
            c = code[j]
            if c in "([":
                paren += 1
            elif c in ")]":
                paren -= 1
            elif paren == 0 and c == ";":
                j = -1
                break
            elif paren == 0 and c == "{":
                break
            j += 1
        if j < 0 or j >= len(code):
            continue
        depth, k = 0, j
        while k < len(code):
            if code[k] == "{":
                depth += 1
            elif code[k] == "}":
                depth -= 1
                if depth == 0:
                    break
            k += 1
        first, last = line_of(starts, m.start()), line_of(starts, k)
        if last - first + 1 > limit:
            found.append((m.group(1), first, last - first + 1))
    return found


def is_test_file(rel):
    name = os.path.basename(rel)
    return name == "tests.rs" or name.endswith("_tests.rs") or "/tests/" in "/" + rel


def read_tree(src):
    files = {}
    for dirpath, dirnames, filenames in os.walk(src):
        dirnames.sort()
        for f in sorted(filenames):
            if f.endswith(".rs"):
                p = os.path.join(dirpath, f)
                rel = os.path.relpath(p, src).replace(os.sep, "/")
                with open(p, encoding="utf-8") as fh:
                    files[rel] = fh.read()
    return files


def path_modules(files, codes):
    """Module paths of files brought in by `#[path = "..."] mod name;`."""
    out = {}
    for rel, text in files.items():
        for m in re.finditer(r'#\[path\s*=\s*"([^"]+)"\]\s*(?:pub(?:\([^)]*\))?\s+)?mod\s+('
                             + IDENT + r")\s*;", text):
            target = os.path.normpath(os.path.join(os.path.dirname(rel), m.group(1)))
            target = target.replace(os.sep, "/")
            out[target] = module_path(rel, {}) + [m.group(2)]
    return out


def tarjan(nodes, adj):
    index, low, on, stack, comps, counter = {}, {}, set(), [], [], [0]

    def visit(v):
        index[v] = low[v] = counter[0]
        counter[0] += 1
        stack.append(v)
        on.add(v)
        for w in sorted(adj.get(v, ())):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                on.discard(w)
                comp.append(w)
                if w == v:
                    break
            comps.append(sorted(comp))

    for v in sorted(nodes):
        if v not in index:
            visit(v)
    return comps


def analyse(root, layers=None, allowed=None):
    layers = LAYERS if layers is None else layers
    allowed = ALLOWED if allowed is None else allowed
    src = os.path.join(root, "src")
    files = read_tree(src)
    codes = {rel: strip_code(text) for rel, text in files.items()}
    path_mods = path_modules(files, codes)
    tops = set()
    for rel in files:
        if rel != "lib.rs":
            tops.add(top_of(rel))
    tops.discard("bin")
    edges = {}  # (a, b) -> [(file, line)]
    long_fns, long_files = [], []
    for rel in sorted(files):
        code = codes[rel]
        starts = [0] + [i + 1 for i, c in enumerate(code) if c == "\n"]
        nlines = files[rel].count("\n") + (0 if files[rel].endswith("\n") else 1)
        if nlines > FILE_LIMIT and not is_test_file(rel):
            long_files.append((rel, nlines))
        for name, first, n in long_functions(code, starts, FN_LIMIT):
            long_fns.append((rel, name, first, n))
        if rel == "lib.rs":
            continue
        a = top_of(rel)
        for b, line in scan_imports(rel, code, starts, path_mods, tops):
            if b != a:
                edges.setdefault((a, b), []).append(("src/" + rel, line))
    layer_of = {m: i for i, layer in enumerate(layers) for m in layer}
    nodes = tops | {"bin"}
    unknown = sorted(m for m in nodes if m not in layer_of)
    counted = {e: w for e, w in edges.items() if e not in allowed}
    adj = {}
    for a, b in counted:
        adj.setdefault(a, set()).add(b)
    cycles = []
    for comp in tarjan(nodes, adj):
        if len(comp) > 1:
            inside = sorted(e for e in counted if e[0] in comp and e[1] in comp)
            cycles.append((comp, inside))
    upward = sorted(e for e in counted
                    if e[0] in layer_of and e[1] in layer_of and layer_of[e[1]] >= layer_of[e[0]])
    return {
        "edges": edges, "nodes": nodes, "cycles": cycles, "upward": upward,
        "unknown": unknown, "files": long_files, "fns": long_fns, "layers": layers,
        "allowed": allowed,
    }


def where(places, limit=6):
    s = ", ".join("%s:%d" % p for p in places[:limit])
    if len(places) > limit:
        s += ", ... (%d places)" % len(places)
    return s


def report(r, quiet=False, out=sys.stdout):
    p = lambda *a: print(*a, file=out)
    if not quiet:
        p("Layers, lowest first:")
        for i, layer in enumerate(r["layers"]):
            p("  %2d  %s" % (i, "  ".join(layer)))
        p()
        p("Import graph (module -> modules it uses, with the number of places):")
        for a in sorted(r["nodes"]):
            outs = sorted((b, len(w)) for (x, b), w in r["edges"].items() if x == a)
            p("  %-9s -> %s" % (a, ", ".join("%s (%d)" % o for o in outs) or "-"))
        p()
    for e, who in sorted(r["allowed"].items()):
        if e in r["edges"]:
            p("allowed until %s: %s -> %s at %s" % (who, e[0], e[1], where(r["edges"][e])))
    for comp, inside in r["cycles"]:
        p("cycle between %s:" % ", ".join(comp))
        for e in inside:
            p("    %s -> %s at %s" % (e[0], e[1], where(r["edges"][e])))
    for e in r["upward"]:
        p("upward import %s -> %s at %s" % (e[0], e[1], where(r["edges"][e])))
    for m in r["unknown"]:
        p("module %s is not in LAYERS (scripts/layers.py): place it" % m)
    for rel, n in r["files"]:
        p("file over %d lines: src/%s (%d lines)" % (FILE_LIMIT, rel, n))
    for rel, name, first, n in r["fns"]:
        p("function over %d lines: %s at src/%s:%d (%d lines)" % (FN_LIMIT, name, rel, first, n))
    counts = {k: len(r[k]) for k in KINDS}
    p("summary: %s" % ", ".join("%d %s" % (counts[k], k) for k in KINDS))
    return counts


def self_test():
    """Small fixture trees with known verdicts."""
    made = []

    def tree(files):
        d = tempfile.mkdtemp(prefix="layers-selftest-")
        made.append(d)
        for rel, text in files.items():
            p = os.path.join(d, "src", rel)
            os.makedirs(os.path.dirname(p), exist_ok=True)
            with open(p, "w") as fh:
                fh.write(text)
        return d

    layers = [["geometry"], ["delaunay"], ["domain"], ["bin"]]
    clean = {
        "lib.rs": "pub mod geometry; pub mod delaunay; pub mod domain;\n",
        "geometry/mod.rs": "pub mod predicates;\n// use crate::domain::X; (a comment)\n",
        "geometry/predicates.rs": ('pub fn f() -> &\'static str { "crate::domain::x" }\n'
                                   'const R: &[u8] = br#"crate::domain"#; const C: char = \'"\';\n'
                                   '/* crate::domain /* nested */ crate::bin */\n'),
        "delaunay/mod.rs": "use crate::geometry::predicates::f;\nmod tests { use super::*; }\n",
        "domain/mod.rs": "pub mod build;\nuse crate::{delaunay::X, geometry::Y};\n",
        "domain/build.rs": "use super::super::delaunay::Z;\nfn g() { super::h(); }\n",
        "bin/main.rs": "use delmesh::domain::build;\n",
    }
    failures = []

    def check(name, files, expect, layers=layers):
        import io
        r = analyse(tree(files), layers=layers, allowed={})
        counts = report(r, quiet=True, out=io.StringIO())
        got = {k: counts[k] for k in expect}
        if got != expect:
            failures.append("%s: expected %s, got %s (edges %s)" % (name, expect, got,
                                                                    sorted(r["edges"])))
        return r

    r = check("clean", clean, {"cycles": 0, "upward": 0, "unknown": 0, "fns": 0})
    want = {("delaunay", "geometry"), ("domain", "delaunay"), ("domain", "geometry"),
            ("bin", "domain")}
    if set(r["edges"]) != want:
        failures.append("clean: edges %s, expected %s" % (sorted(r["edges"]), sorted(want)))
    cyc = dict(clean)
    cyc["geometry/predicates.rs"] = "pub fn f() { crate::domain::build::g(); }\n"
    r = check("cycle", cyc, {"cycles": 1, "upward": 1})
    if r["cycles"] and r["cycles"][0][0] != ["delaunay", "domain", "geometry"]:
        failures.append("cycle: wrong component %s" % r["cycles"][0][0])
    up = dict(clean)
    up["geometry/mod.rs"] = "pub mod predicates;\nmod tests {\n    use super::super::delaunay::T;\n}\n"
    check("upward", up, {"cycles": 1, "upward": 1})
    longf = dict(clean)
    longf["delaunay/mod.rs"] = "fn big() {\n" + "    let x = '{';\n" * 150 + "}\n"
    check("long function", longf, {"fns": 1, "cycles": 0})
    unk = dict(clean)
    unk["extra.rs"] = "use crate::geometry::P;\n"
    check("unknown module", unk, {"unknown": 1})

    # the CLI: exit status on the cycle tree
    import subprocess
    d = tree(cyc)
    rc = subprocess.run([sys.executable, __file__, "--root", d, "--quiet"],
                        stdout=subprocess.DEVNULL).returncode
    if rc != 1:
        failures.append("cycle tree: exit status %d, expected 1" % rc)
    rc = subprocess.run([sys.executable, __file__, "--root", tree(clean), "--quiet"],
                        stdout=subprocess.DEVNULL).returncode
    if rc != 0:
        failures.append("clean tree: exit status %d, expected 0" % rc)
    side = dict(clean)
    side["bin/main.rs"] = "use delmesh::geometry::P;\n"
    side["domain/build.rs"] = "use super::super::delaunay::Z;\n"
    side["delaunay/mod.rs"] = "use crate::geometry::predicates::f;\n"
    check("sideways", side, {"cycles": 0, "upward": 1},
          layers=[["geometry"], ["delaunay", "domain"], ["bin"]])
    import shutil
    for d in made:
        shutil.rmtree(d, ignore_errors=True)
    for f in failures:
        print("self-test FAILED:", f)
    if not failures:
        print("self-test: ok (clean, cycle, upward, sideways, long function, unknown module, exit status)")
    return 1 if failures else 0


def main(argv):
    root = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    fail_on = ["cycles", "upward", "unknown"]
    quiet, selftest, checkargs = False, False, False
    args = list(argv)
    while args:
        a = args.pop(0)
        if a == "--root":
            root = args.pop(0)
            checkargs = True
        elif a == "--fail-on":
            checkargs = True
            v = args.pop(0)
            fail_on = KINDS if v == "all" else [k for k in v.split(",") if k]
            bad = [k for k in fail_on if k not in KINDS]
            if bad:
                print("unknown kind(s) %s; kinds: %s, all" % (bad, ", ".join(KINDS)))
                return 2
        elif a == "--quiet":
            quiet = True
        elif a == "--strict":
            ALLOWED.clear()
        elif a == "--self-test":
            selftest = True
        elif a in ("-h", "--help"):
            print(__doc__)
            return 0
        else:
            print("unknown argument %r (see --help)" % a)
            return 2
    if selftest:
        rc = self_test()
        if rc or not checkargs:
            return rc
    counts = report(analyse(root), quiet=quiet)
    failed = [k for k in fail_on if counts[k]]
    if failed:
        print("layers: FAILED on %s (--fail-on %s)" % (", ".join(failed), ",".join(fail_on)))
        return 1
    print("layers: ok (--fail-on %s)" % ",".join(fail_on))
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
