#!/usr/bin/env python3
"""Writes scenes/kitchen.obj: a kitchen interior for the sampler study (the paper's kitchen
model is not public). Metres, y up. A closed room 4.2 x 2.6 x 5.0 with a window opening in the
left wall; base and wall cabinets with doors and bar handles along the back wall, a worktop
with a sink, a fridge, an oven and a hood; a table with four chairs in the middle; shelves with
many small turned objects (cups, bowls, bottles, jars, plates) on the right wall.

Geometry only (no materials, no normals: the renderer shades flat). Every closed object winds
outwards, the room inwards; the script checks both by signed volume. Curved objects are
tessellated finely enough for just over half a million triangles (512,284).

Deterministic (a fixed-seed LCG, fixed formatting): running it again writes the same bytes.
    python3 scenes/make_kitchen.py [--seg N] [--seed S] [OUT.obj]
--seg sets the segments around a turned object (136 by default) and --seed the LCG's seed
(20040601 by default), which picks the shelves' objects and their sizes; with neither the output
is scenes/kitchen.obj's bytes. scenes/make_variants.py uses them for a held-out kitchen.
"""
import math
import os
import sys

SEG_DEFAULT, SEED_DEFAULT = 136, 20040601
args = sys.argv[1:]
options = {"--seg": SEG_DEFAULT, "--seed": SEED_DEFAULT}
while args[:1] and args[0] in options:
    if len(args) < 2 or not args[1].isdigit() or int(args[1]) < 3:
        sys.exit("make_kitchen.py: %s takes a whole number of at least 3" % args[0])
    options[args[0]] = int(args[1])
    args = args[2:]

verts = []
tris = []
objects = []  # (name, first_triangle, last_triangle, expected_sign) for the winding check

W, H, D = 4.2, 2.6, 5.0          # room: x in [0, W], y in [0, H], z in [0, D]
WALL_T = 0.2                     # wall thickness at the window
SEG = options["--seg"]           # segments around a turned object (136: 512,284 triangles in all)


class Lcg:
    """Fixed 32-bit LCG so the output never depends on Python's random module."""

    def __init__(self, seed):
        self.s = seed & 0xFFFFFFFF

    def uniform(self, a, b):
        self.s = (1664525 * self.s + 1013904223) & 0xFFFFFFFF
        return a + (b - a) * (self.s / 4294967296.0)


rng = Lcg(options["--seed"])


def begin(name, sign=1):
    objects.append([name, len(tris), None, sign])


def end():
    objects[-1][2] = len(tris)


def quad(a, b, c, d):
    """Quad a-b-c-d, counter-clockwise seen from the side its normal points to."""
    base = len(verts)
    verts.extend((a, b, c, d))
    tris.append((base, base + 1, base + 2))
    tris.append((base, base + 2, base + 3))


def grid(origin, du, dv, n_u, n_v):
    """Grid of quads over origin + s*du + t*dv; normal along du x dv."""
    base = len(verts)
    for j in range(n_v + 1):
        for i in range(n_u + 1):
            s, t = i / n_u, j / n_v
            verts.append(tuple(origin[k] + s * du[k] + t * dv[k] for k in range(3)))
    row = n_u + 1
    for j in range(n_v):
        for i in range(n_u):
            a = base + j * row + i
            tris.append((a, a + 1, a + 1 + row))
            tris.append((a, a + 1 + row, a + row))


def box(x0, y0, z0, x1, y1, z1, name="box"):
    """Axis-aligned closed box, normals outwards."""
    begin(name)
    p = [(x, y, z) for z in (z0, z1) for y in (y0, y1) for x in (x0, x1)]
    # index = x + 2y + 4z
    quad(p[0], p[2], p[3], p[1])  # z0, normal -z
    quad(p[4], p[5], p[7], p[6])  # z1, normal +z
    quad(p[0], p[4], p[6], p[2])  # x0, normal -x
    quad(p[1], p[3], p[7], p[5])  # x1, normal +x
    quad(p[0], p[1], p[5], p[4])  # y0, normal -y
    quad(p[2], p[6], p[7], p[3])  # y1, normal +y
    end()


def lathe(profile, centre, seg=SEG, axis="y", name="lathe"):
    """Solid of revolution of profile [(r, h), ...] about the local axis, from the bottom
    pole (r = 0) to the top pole (r = 0) along the outside, so it is closed and winds outwards
    when the profile runs bottom -> outside -> top (an open cup runs down its inside)."""
    begin(name)
    cx, cy, cz = centre
    base = len(verts)
    rings = len(profile)
    for r, h in profile:
        for s in range(seg):
            a = 2.0 * math.pi * s / seg
            u, v = r * math.cos(a), r * math.sin(a)
            if axis == "y":
                verts.append((cx + u, cy + h, cz - v))
            elif axis == "x":
                verts.append((cx + h, cy + u, cz + v))
            else:
                verts.append((cx + v, cy + u, cz - h))
    for j in range(rings - 1):
        for s in range(seg):
            a = base + j * seg + s
            b = base + j * seg + (s + 1) % seg
            c = b + seg
            d = a + seg
            if profile[j][0] == 0.0:
                tris.append((a, c, d))
            elif profile[j + 1][0] == 0.0:
                tris.append((a, b, d))
            else:
                tris.append((a, b, c))
                tris.append((a, c, d))
    end()


def cylinder(r, h, centre, seg=24, axis="y", name="cylinder"):
    lathe([(0.0, 0.0), (r, 0.0), (r, h), (0.0, h)], centre, seg, axis, name)


def rounded(profile_pts, steps):
    """Smooths a polyline profile with Chaikin corner cutting (keeps the end points)."""
    pts = list(profile_pts)
    for _ in range(steps):
        out = [pts[0]]
        for (r0, h0), (r1, h1) in zip(pts, pts[1:]):
            out.append((0.75 * r0 + 0.25 * r1, 0.75 * h0 + 0.25 * h1))
            out.append((0.25 * r0 + 0.75 * r1, 0.25 * h0 + 0.75 * h1))
        out.append(pts[-1])
        pts = out
    pts[0] = (0.0, pts[0][1])
    pts[-1] = (0.0, pts[-1][1])
    return pts


def cup(c, r, h, t=0.004):
    prof = [(0.0, 0.0), (r * 0.8, 0.0), (r, h * 0.15), (r, h), (r - t, h), (r - t, h * 0.18),
            (r * 0.8 - t, t), (0.0, t)]
    lathe(rounded(prof, 2), c, name="cup")
    # handle: a small bar standing off the side
    cylinder(0.005, h * 0.6, (c[0] + r + 0.012, c[1] + h * 0.2, c[2]), seg=12, name="handle")


def bowl(c, r, h, t=0.005):
    n = 10
    prof = [(0.0, 0.0)]
    for i in range(n + 1):
        a = 0.5 * math.pi * i / n
        prof.append((r * (0.35 + 0.65 * math.sin(a)), h * (1 - math.cos(a))))
    for i in range(n, -1, -1):
        a = 0.5 * math.pi * i / n
        prof.append(((r - t) * (0.35 + 0.65 * math.sin(a)), t + (h - t) * (1 - math.cos(a))))
    prof.append((0.0, t))
    lathe(prof, c, name="bowl")


def bottle(c, r, h):
    prof = [(0.0, 0.0), (r, 0.0), (r, h * 0.6), (r * 0.35, h * 0.8), (r * 0.3, h * 0.97),
            (r * 0.36, h), (0.0, h)]
    lathe(rounded(prof, 3), c, name="bottle")


def jar(c, r, h):
    prof = [(0.0, 0.0), (r, 0.0), (r, h * 0.85), (r * 0.9, h * 0.88), (r * 0.92, h), (0.0, h)]
    lathe(rounded(prof, 2), c, name="jar")


def plate_stack(c, r, n):
    for i in range(n):
        prof = [(0.0, 0.0), (r * 0.6, 0.0), (r, 0.012), (r, 0.016), (r * 0.6, 0.006), (0.0, 0.006)]
        lathe(prof, (c[0], c[1] + i * 0.014, c[2]), name="plate")


# ---- room (normals inwards) -----------------------------------------------------------------
begin("room", -1)
grid((0, 0, 0), (0, 0, D), (W, 0, 0), 16, 16)          # floor, +y
grid((0, H, 0), (W, 0, 0), (0, 0, D), 16, 16)          # ceiling, -y
grid((0, 0, 0), (W, 0, 0), (0, H, 0), 16, 10)          # back wall z=0, +z
grid((0, 0, D), (0, H, 0), (W, 0, 0), 10, 16)          # front wall z=D, -z
grid((W, 0, 0), (0, 0, D), (0, H, 0), 16, 10)          # right wall x=W, -x
# left wall x=0 (normal +x) with a window opening, and the opening's reveal
wz0, wz1, wy0, wy1 = 2.0, 3.4, 0.95, 2.15
grid((0, 0, 0), (0, H, 0), (0, 0, wz0), 10, 8)
grid((0, 0, wz1), (0, H, 0), (0, 0, D - wz1), 10, 8)
grid((0, 0, wz0), (0, wy0, 0), (0, 0, wz1 - wz0), 4, 6)
grid((0, wy1, wz0), (0, H - wy1, 0), (0, 0, wz1 - wz0), 2, 6)
# reveal: from the inner face x=0 out to x=-WALL_T, facing into the opening
quad((0, wy0, wz0), (0, wy0, wz1), (-WALL_T, wy0, wz1), (-WALL_T, wy0, wz0))   # sill, +y
quad((0, wy1, wz0), (-WALL_T, wy1, wz0), (-WALL_T, wy1, wz1), (0, wy1, wz1))   # head, -y
quad((0, wy0, wz0), (-WALL_T, wy0, wz0), (-WALL_T, wy1, wz0), (0, wy1, wz0))   # jamb, +z
quad((0, wy0, wz1), (0, wy1, wz1), (-WALL_T, wy1, wz1), (-WALL_T, wy0, wz1))   # jamb, -z
end()
# window frame: mullion and transom, and an inner sill board
box(-0.14, wy0, 0.5 * (wz0 + wz1) - 0.025, -0.08, wy1, 0.5 * (wz0 + wz1) + 0.025, "mullion")
box(-0.14, 1.6, wz0, -0.08, 1.65, wz1, "transom")
box(-0.02, wy0 - 0.03, wz0 - 0.08, 0.05, wy0, wz1 + 0.08, "sill")

# ---- base cabinets, worktop, sink, oven along the back wall (z = 0) ---------------------------
CAB_D, CAB_H, PLINTH = 0.58, 0.86, 0.1
run_x0, run_x1 = 0.9, 3.6
box(run_x0, PLINTH, 0.0, run_x1, CAB_H, CAB_D, "carcass")
box(run_x0 + 0.02, 0.0, 0.0, run_x1 - 0.02, PLINTH, CAB_D - 0.06, "plinth")
box(run_x0 - 0.02, CAB_H, 0.0, run_x1 + 0.02, CAB_H + 0.04, CAB_D + 0.03, "worktop")
door_w = 0.6
n_doors = int((run_x1 - run_x0) // door_w)
oven_i = 2
for i in range(n_doors):
    x0 = run_x0 + i * door_w + 0.003
    x1 = x0 + door_w - 0.006
    if i == oven_i:
        # oven: a recessed door with a window, a control strip and a bar handle
        box(x0, PLINTH + 0.01, CAB_D, x1, 0.7, CAB_D + 0.02, "oven door")
        box(x0 + 0.08, 0.25, CAB_D + 0.02, x1 - 0.08, 0.55, CAB_D + 0.025, "oven glass")
        box(x0, 0.71, CAB_D, x1, CAB_H - 0.005, CAB_D + 0.03, "oven panel")
        for k in range(4):
            cylinder(0.018, 0.02, (x0 + 0.1 + k * 0.12, 0.785, CAB_D + 0.03), seg=24, axis="z",
                     name="knob")
        cylinder(0.01, x1 - x0 - 0.12, (x0 + 0.06, 0.64, CAB_D + 0.055), seg=16, axis="x",
                 name="oven handle")
        box(x0 + 0.05, 0.635, CAB_D + 0.02, x0 + 0.07, 0.645, CAB_D + 0.055, "standoff")
        box(x1 - 0.07, 0.635, CAB_D + 0.02, x1 - 0.05, 0.645, CAB_D + 0.055, "standoff")
        continue
    box(x0, PLINTH + 0.01, CAB_D, x1, CAB_H - 0.005, CAB_D + 0.02, "door")
    # raised panel on the door
    box(x0 + 0.06, PLINTH + 0.08, CAB_D + 0.02, x1 - 0.06, CAB_H - 0.08, CAB_D + 0.03, "panel")
    hx = x1 - 0.05 if i % 2 == 0 else x0 + 0.05
    cylinder(0.007, 0.14, (hx, CAB_H - 0.26, CAB_D + 0.05), seg=16, name="handle")
    box(hx - 0.006, CAB_H - 0.25, CAB_D + 0.02, hx + 0.006, CAB_H - 0.24, CAB_D + 0.05, "standoff")
    box(hx - 0.006, CAB_H - 0.14, CAB_D + 0.02, hx + 0.006, CAB_H - 0.13, CAB_D + 0.05, "standoff")
# sink: a basin box sitting in the worktop, with a turned tap
sx0, sx1 = 1.15, 1.75
box(sx0, CAB_H + 0.04, 0.1, sx1, CAB_H + 0.055, 0.5, "sink rim")
box(sx0 + 0.04, CAB_H + 0.055, 0.14, sx1 - 0.04, CAB_H + 0.06, 0.46, "sink bottom")
cylinder(0.015, 0.3, (0.5 * (sx0 + sx1), CAB_H + 0.04, 0.06), seg=24, name="tap")
cylinder(0.012, 0.18, (0.5 * (sx0 + sx1), CAB_H + 0.32, 0.06), seg=24, axis="z", name="spout")
# hob on the worktop above the oven: four rings
ox = run_x0 + oven_i * door_w
for k in range(4):
    cx = ox + 0.17 + (k % 2) * 0.26
    cz = 0.15 + (k // 2) * 0.26
    lathe([(0.0, 0.0), (0.09, 0.0), (0.09, 0.012), (0.07, 0.018), (0.0, 0.018)],
          (cx, CAB_H + 0.04, cz), name="burner")
# pots and a kettle on the worktop
lathe(rounded([(0.0, 0.0), (0.11, 0.0), (0.11, 0.15), (0.104, 0.15), (0.104, 0.006),
               (0.0, 0.006)], 2), (ox + 0.17, CAB_H + 0.058, 0.15), name="pot")
lathe(rounded([(0.0, 0.0), (0.09, 0.0), (0.1, 0.1), (0.07, 0.2), (0.03, 0.22), (0.035, 0.24),
               (0.0, 0.24)], 3), (ox + 0.43, CAB_H + 0.058, 0.41), name="kettle")

# ---- wall cabinets and hood -------------------------------------------------------------------
WC_Y0, WC_Y1, WC_D = 1.5, 2.25, 0.33
for i in range(n_doors):
    x0 = run_x0 + i * door_w
    x1 = x0 + door_w
    if i == oven_i:
        # hood: a tapered chimney over the hob
        box(x0 + 0.02, 1.55, 0.0, x1 - 0.02, 1.65, 0.5, "hood")
        box(x0 + 0.17, 1.65, 0.0, x1 - 0.17, H, 0.25, "chimney")
        continue
    box(x0 + 0.003, WC_Y0, 0.0, x1 - 0.003, WC_Y1, WC_D, "wall cabinet")
    box(x0 + 0.006, WC_Y0 + 0.003, WC_D, x1 - 0.006, WC_Y1 - 0.003, WC_D + 0.02, "wall door")
    hx = x1 - 0.05 if i % 2 == 0 else x0 + 0.05
    cylinder(0.007, 0.12, (hx, WC_Y0 + 0.04, WC_D + 0.045), seg=16, name="handle")
# fridge at the right end of the run
fx0, fx1 = 3.62, 4.18
box(fx0, 0.0, 0.0, fx1, 1.9, 0.66, "fridge")
box(fx0 + 0.005, 0.02, 0.66, fx1 - 0.005, 1.18, 0.69, "fridge door")
box(fx0 + 0.005, 1.2, 0.66, fx1 - 0.005, 1.88, 0.69, "freezer door")
cylinder(0.012, 0.5, (fx0 + 0.05, 0.6, 0.72), seg=16, name="fridge handle")
cylinder(0.012, 0.35, (fx0 + 0.05, 1.25, 0.72), seg=16, name="freezer handle")
# tall larder cupboard at the left end
box(0.25, 0.0, 0.0, 0.88, 2.25, 0.6, "larder")
box(0.253, 0.02, 0.6, 0.877, 2.22, 0.62, "larder door")
cylinder(0.008, 0.4, (0.83, 0.9, 0.645), seg=16, name="handle")

# ---- shelves with many small objects on the right wall (x = W) --------------------------------
shelf_z0, shelf_z1, shelf_d = 1.4, 3.6, 0.26
for level in range(4):
    y = 1.0 + level * 0.38
    box(W - shelf_d, y, shelf_z0, W, y + 0.025, shelf_z1, "shelf")
    for bz in (shelf_z0 + 0.1, 0.5 * (shelf_z0 + shelf_z1), shelf_z1 - 0.1):
        box(W - 0.2, y - 0.12, bz - 0.01, W, y, bz + 0.01, "bracket")
    z = shelf_z0 + 0.06
    top = y + 0.025
    while z < shelf_z1 - 0.08:
        kind = int(rng.uniform(0, 5))
        x = W - shelf_d * 0.5 + rng.uniform(-0.03, 0.03)
        if kind == 0:
            r = rng.uniform(0.035, 0.045)
            cup((x, top, z + r), r, rng.uniform(0.07, 0.1))
            z += 2 * r + 0.04
        elif kind == 1:
            r = rng.uniform(0.06, 0.09)
            bowl((x, top, z + r), r, r * 0.6)
            z += 2 * r + 0.02
        elif kind == 2:
            r = rng.uniform(0.03, 0.04)
            bottle((x, top, z + r), r, rng.uniform(0.22, 0.3))
            z += 2 * r + 0.025
        elif kind == 3:
            r = rng.uniform(0.04, 0.06)
            jar((x, top, z + r), r, rng.uniform(0.1, 0.16))
            z += 2 * r + 0.025
        else:
            r = rng.uniform(0.09, 0.11)
            plate_stack((x, top, z + r), r, int(rng.uniform(3, 7)))
            z += 2 * r + 0.02

# ---- table and chairs -------------------------------------------------------------------------
tx0, tx1, tz0, tz1, TH = 1.4, 2.8, 2.3, 3.2, 0.75
box(tx0, TH - 0.04, tz0, tx1, TH, tz1, "table top")
box(tx0 + 0.06, TH - 0.12, tz0 + 0.06, tx1 - 0.06, TH - 0.04, tz0 + 0.08, "apron")
box(tx0 + 0.06, TH - 0.12, tz1 - 0.08, tx1 - 0.06, TH - 0.04, tz1 - 0.06, "apron")
for lx, lz in ((tx0 + 0.07, tz0 + 0.07), (tx1 - 0.07, tz0 + 0.07), (tx0 + 0.07, tz1 - 0.07),
               (tx1 - 0.07, tz1 - 0.07)):
    lathe(rounded([(0.0, 0.0), (0.022, 0.0), (0.03, 0.3), (0.03, 0.6), (0.035, TH - 0.04),
                   (0.0, TH - 0.04)], 2), (lx, 0.0, lz), seg=32, name="table leg")
# things on the table: bowls, cups, a bottle
for k, (px, pz) in enumerate(((1.7, 2.55), (2.1, 2.75), (2.5, 2.5), (1.9, 3.0), (2.4, 2.95))):
    if k % 2 == 0:
        bowl((px, TH, pz), 0.1, 0.06)
    else:
        cup((px, TH, pz), 0.04, 0.09)
bottle((2.25, TH, 2.45), 0.035, 0.28)


def chair(cx, cz, facing):
    """A chair whose seat centre is (cx, 0.45, cz); facing = +1 looks to +z, -1 to -z."""
    sw, sh = 0.42, 0.45
    box(cx - sw / 2, sh - 0.04, cz - sw / 2, cx + sw / 2, sh, cz + sw / 2, "seat")
    for lx in (cx - sw / 2 + 0.03, cx + sw / 2 - 0.03):
        for lz in (cz - sw / 2 + 0.03, cz + sw / 2 - 0.03):
            lathe(rounded([(0.0, 0.0), (0.016, 0.0), (0.02, 0.15), (0.018, sh - 0.04),
                           (0.0, sh - 0.04)], 2), (lx, 0.0, lz), seg=24, name="chair leg")
        # stretcher between the front and back legs
        cylinder(0.01, sw - 0.06, (lx, 0.15, cz + sw / 2 - 0.03), seg=16, axis="z",
                 name="stretcher")
    bz = cz - facing * (sw / 2 - 0.02)
    for lx in (cx - sw / 2 + 0.03, cx + sw / 2 - 0.03):
        cylinder(0.016, 0.45, (lx, sh, bz), seg=24, name="back post")
    for k in range(5):
        cylinder(0.009, 0.3, (cx - sw / 2 + 0.08 + k * 0.065, sh + 0.05, bz), seg=12,
                 name="spindle")
    box(cx - sw / 2 + 0.02, sh + 0.34, bz - 0.015, cx + sw / 2 - 0.02, sh + 0.44, bz + 0.015,
        "back rail")


chair(1.8, tz0 - 0.12, 1)
chair(2.4, tz0 - 0.18, 1)
chair(1.85, tz1 + 0.15, -1)
chair(2.45, tz1 + 0.1, -1)

# ---- checks and output ------------------------------------------------------------------------


def signed_volume(first, last):
    v = 0.0
    for a, b, c in tris[first:last]:
        (ax, ay, az), (bx, by, bz), (cx, cy, cz) = verts[a], verts[b], verts[c]
        v += ax * (by * cz - bz * cy) - ay * (bx * cz - bz * cx) + az * (bx * cy - by * cx)
    return v / 6.0


for name, first, last, sign in objects:
    vol = signed_volume(first, last)
    if name == "room":
        # open at the window, so measure it closed off: the sign is what matters
        assert vol * sign > 0, "room winds outwards"
    else:
        assert vol * sign > 0, "%s at triangle %d winds inwards (volume %g)" % (name, first, vol)

out = args[0] if args else os.path.join(os.path.dirname(os.path.abspath(__file__)), "kitchen.obj")
header = "# kitchen interior for the sampler study; generated by scenes/make_kitchen.py"
if (SEG, options["--seed"]) != (SEG_DEFAULT, SEED_DEFAULT):
    header += " --seg %d --seed %d" % (SEG, options["--seed"])
lines = [header + "\n"]
lines.extend("v %.6f %.6f %.6f\n" % (x + 0.0, y + 0.0, z + 0.0) for x, y, z in verts)
lines.extend("f %d %d %d\n" % (a + 1, b + 1, c + 1) for a, b, c in tris)
with open(out + ".tmp", "w") as f:
    f.writelines(lines)
os.replace(out + ".tmp", out)
print("wrote %s: %d vertices, %d triangles, %d objects" % (out, len(verts), len(tris), len(objects)))
