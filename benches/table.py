#!/usr/bin/env python3
"""Prints docs/performance.md's criterion tables (Markdown) from criterion's results of the last
`cargo bench --features obvhs` run: target/criterion/*/*/new/{benchmark,estimates}.json.

Samples per second = the benchmark's Throughput::Elements (hemisphere rays) / the median time.
    python3 benches/table.py [TARGET_DIR]
"""
import glob
import json
import os
import sys

target = sys.argv[1] if len(sys.argv) > 1 else os.path.join(os.path.dirname(__file__), "..", "target")
rates = {}   # (group, function) -> samples/s
seconds = {}
for path in glob.glob(os.path.join(target, "criterion", "**", "new", "benchmark.json"), recursive=True):
    with open(path) as f:
        bench = json.load(f)
    with open(os.path.join(os.path.dirname(path), "estimates.json")) as f:
        median = json.load(f)["median"]["point_estimate"] * 1e-9
    key = (bench["group_id"], bench["function_id"])
    seconds[key] = median
    elements = (bench.get("throughput") or {}).get("Elements")
    if elements:
        rates[key] = elements / median

if not rates:
    sys.exit("no criterion results under " + target)

SAMPLERS = ["random", "halton", "systematic", "stratified"]
scenes = sorted({g.split("/", 1)[1] for g, _ in rates if g.startswith("points/")},
                key=lambda s: (s != "box", s))


def m(group, fn):
    r = rates.get((group, fn))
    return f"{r / 1e6:.2f}" if r else "–"


def ratio(a, b):
    return f"{a / b:.2f}" if a and b else "–"


def table(title, group_of, columns):
    print(f"\n{title}\n")
    print("| scene | sampler | " + " | ".join(c[0] for c in columns) + " |")
    print("|---|---|" + "---|" * len(columns))
    for scene in scenes:
        for s in SAMPLERS:
            cells = [c[1](group_of(scene), s) for c in columns]
            print(f"| {scene} | {s} | " + " | ".join(cells) + " |")


def cell(label):
    return lambda group, s: m(group, f"{s}/{label}")


table("Points path, 20,000 surface points in random order, 4x4 samples, ρ = sqrt, 2 threads "
      "(M samples/s):",
      lambda sc: f"points/{sc}",
      [(f"embree {l}", cell(f"embree/{l}")) for l in
       ["single", "packet", "stream", "stream-input-order"]]
      + [(f"obvhs {l}", cell(f"obvhs/{l}")) for l in ["single", "packet", "stream"]])

table("Raw Embree baseline on the same rays, points in Morton order (M rays/s):",
      lambda sc: f"raw/{sc}",
      [("rtcIntersect1", cell("rtcIntersect1")), ("rtcIntersect16", cell("rtcIntersect16"))])

table("Render path, 160x120 (M samples/s over covered pixels):",
      lambda sc: f"render/{sc}",
      [(f"{b} {l}", cell(f"{b}/{l}")) for b in ["embree", "obvhs"]
       for l in ["single", "packet", "stream"]])

print("\nRatios (targets in benches/README.md):\n")
print("| scene | sampler | engine default / raw rtcIntersect16 | best Embree mode / raw "
      "rtcIntersect1 | obvhs / Embree (points, stream) | obvhs / Embree (render, stream) |")
print("|---|---|---|---|---|---|")
for scene in scenes:
    for s in SAMPLERS:
        p, r = f"points/{scene}", f"raw/{scene}"
        default = rates.get((p, f"{s}/embree/stream"))
        modes = [rates.get((p, f"{s}/embree/{l}")) for l in ["stream", "packet"]]
        best = max((x for x in modes if x), default=None)
        print(f"| {scene} | {s} | {ratio(default, rates.get((r, f'{s}/rtcIntersect16')))} | "
              f"{ratio(best, rates.get((r, f'{s}/rtcIntersect1')))} | "
              f"{ratio(rates.get((p, f'{s}/obvhs/stream')), default)} | "
              f"{ratio(rates.get((f'render/{scene}', f'{s}/obvhs/stream')), rates.get((f'render/{scene}', f'{s}/embree/stream')))} |")

print("\nThreads (Halton, stream, points path; M samples/s):\n")
print("| scene | backend | 1 thread | 2 threads | 2 / 1 |")
print("|---|---|---|---|---|")
for scene in scenes:
    for b in ["embree", "obvhs"]:
        g = f"threads/{scene}"
        one, two = rates.get((g, f"halton/{b}/stream/1")), rates.get((g, f"halton/{b}/stream/2"))
        print(f"| {scene} | {b} | {m(g, f'halton/{b}/stream/1')} | "
              f"{m(g, f'halton/{b}/stream/2')} | {ratio(two, one)} |")

builds = sorted(k for k in seconds if k[0].startswith("build/"))
if builds:
    print("\nBVH build, 2 threads (median s; s per million triangles):\n")
    print("| scene | backend | build s | s per M triangles |")
    print("|---|---|---|---|")
    for g, fn in builds:
        tris = rates.get((g, fn), 0) * seconds[(g, fn)]
        per = f"{seconds[(g, fn)] / (tris / 1e6):.3f}" if tris else "–"
        print(f"| {g.split('/', 1)[1]} | {fn} | {seconds[(g, fn)]:.4f} | {per} |")
