#!/usr/bin/env python3
"""Writes N area-weighted surface points of an OBJ in a seeded random order, as the CSV that
`obscurance points --input` reads (x,y,z,nx,ny,nz; the normal is the triangle's unnormalised
winding normal). Deterministic for a given scene, N and seed.
    python3 benches/surface_points.py SCENE.obj N OUT.csv [SEED]
SEED defaults to 11 (the seed benches/points_rate.sh uses). Faces with more than
three corners are split as fans.
"""
import os
import random
import sys


def main(argv):
    if len(argv) not in (3, 4) or not argv[1].isdigit() or (len(argv) == 4 and not argv[3].isdigit()):
        sys.exit("usage: surface_points.py SCENE.obj N OUT.csv [SEED]")
    scene, count, out = argv[0], int(argv[1]), argv[2]
    seed = int(argv[3]) if len(argv) == 4 else 11
    vs, tris = [], []
    with open(scene) as f:
        for line in f:
            if line.startswith("v "):
                vs.append(tuple(map(float, line.split()[1:4])))
            elif line.startswith("f "):
                idx = [int(t.split("/")[0]) - 1 for t in line.split()[1:]]
                tris.extend((idx[0], idx[k], idx[k + 1]) for k in range(1, len(idx) - 1))
    if not tris:
        sys.exit("surface_points.py: %s has no faces" % scene)

    def area(t):
        a, b, c = (vs[i] for i in t)
        e1 = [b[k] - a[k] for k in range(3)]
        e2 = [c[k] - a[k] for k in range(3)]
        n = [e1[1] * e2[2] - e1[2] * e2[1], e1[2] * e2[0] - e1[0] * e2[2],
             e1[0] * e2[1] - e1[1] * e2[0]]
        return n, sum(x * x for x in n) ** 0.5

    normals = [area(t) for t in tris]
    rng = random.Random(seed)
    picked = rng.choices(range(len(tris)), weights=[a for _, a in normals], k=count)
    with open(out + ".tmp", "w") as f:
        for i in picked:
            a, b, c = (vs[j] for j in tris[i])
            u, v = rng.random(), rng.random()
            if u + v > 1:
                u, v = 1 - u, 1 - v
            p = [a[k] + u * (b[k] - a[k]) + v * (c[k] - a[k]) for k in range(3)]
            f.write("%.7g,%.7g,%.7g,%.7g,%.7g,%.7g\n" % (*p, *normals[i][0]))
    os.replace(out + ".tmp", out)


if __name__ == "__main__":
    main(sys.argv[1:])
