#!/usr/bin/env python3
"""Independent quality check of a written tetrahedral mesh (Medit .mesh, as CGAL and delmesh
write it): reads the file only, and prints one JSON line with the tetrahedra's dihedral
angles (min, max, counts below 5 and 10 degrees), the number of tetrahedra and vertices, and
the number of inverted or flat tetrahedra. Used by benches/run.sh (WRITE_MESH) to compare
both sides on their output rather than on their own statistics.

    python3 benches/check_mesh.py FILE.mesh [--case NAME --impl IMPL]
"""
import json
import sys

import numpy as np


def read_medit(path):
    with open(path) as f:
        tokens = f.read().split()
    i, n = 0, len(tokens)
    verts = tets = None
    while i < n:
        t = tokens[i]
        i += 1
        if t == "Vertices":
            m = int(tokens[i]); i += 1
            a = np.array(tokens[i:i + 4 * m], dtype=float).reshape(m, 4)
            verts = a[:, :3]
            i += 4 * m
        elif t == "Tetrahedra":
            m = int(tokens[i]); i += 1
            tets = np.array(tokens[i:i + 5 * m], dtype=np.int64).reshape(m, 5)[:, :4] - 1
            i += 5 * m
        elif t in ("Triangles", "Edges", "Corners", "RequiredVertices", "Quadrilaterals"):
            m = int(tokens[i]); i += 1
            per = {"Triangles": 4, "Edges": 3, "Corners": 1, "RequiredVertices": 1, "Quadrilaterals": 5}[t]
            i += per * m
        # MeshVersionFormatted, Dimension and their values, End: skipped token by token.
    if verts is None or tets is None:
        raise SystemExit(f"{path}: no Vertices or no Tetrahedra section")
    return verts, tets


def dihedrals(verts, tets):
    p = verts[tets]  # (m, 4, 3)
    out = []
    # Edge (i, j), opposite edge (k, l): the angle between the faces (i, j, k) and (i, j, l).
    for (i, j, k, l) in [(0, 1, 2, 3), (0, 2, 1, 3), (0, 3, 1, 2), (1, 2, 0, 3), (1, 3, 0, 2), (2, 3, 0, 1)]:
        e = p[:, j] - p[:, i]
        n1 = np.cross(e, p[:, k] - p[:, i])
        n2 = np.cross(e, p[:, l] - p[:, i])
        c = np.einsum("ij,ij->i", n1, n2) / (np.linalg.norm(n1, axis=1) * np.linalg.norm(n2, axis=1))
        out.append(np.degrees(np.arccos(np.clip(c, -1.0, 1.0))))
    return np.stack(out, axis=1)


def main():
    args = sys.argv[1:]
    path = args[0]
    extra = {}
    for k in ("--case", "--impl"):
        if k in args:
            extra[k[2:]] = args[args.index(k) + 1]
    verts, tets = read_medit(path)
    p = verts[tets]
    vol = np.einsum("ij,ij->i", np.cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0]), p[:, 3] - p[:, 0])
    # Orientation conventions differ between writers: count the tetrahedra of the minority sign.
    pos, neg = int((vol > 0).sum()), int((vol < 0).sum())
    d = dihedrals(verts, tets)
    res = dict(extra, file=path, vertices=int(len(verts)), cells=int(len(tets)),
               min_dihedral_deg=float(d.min()), max_dihedral_deg=float(d.max()),
               dihedral_lt_5=int((d < 5).sum()), dihedral_lt_10=int((d < 10).sum()),
               flat=int((vol == 0).sum()), inverted=min(pos, neg))
    print(json.dumps(res))


if __name__ == "__main__":
    main()
