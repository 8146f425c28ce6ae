#!/usr/bin/env bash
# Trace rate, BVH build time and peak memory against triangle count: the box of
# scenes/make_box.py subdivided ever finer (same shape, same rays), on both backends:
#   benches/mesh_scale.sh [--bin PATH] [--divs LIST] [--points N] [--rounds R]
#                         [--sampler S] [--threads T] [--quick]
# --divs (default 24,48,96,192,384,560: 9,792 to 5,331,200 triangles) are make_box.py's
# `--divs N`; the meshes are generated once into target/scenes-cache/ (148 MB at 560). Every
# size is traced from the same N (default 200,000) area-weighted surface points of
# scenes/box.obj in a seeded random order (benches/surface_points.py, seed 11): the surface is
# the same at every --divs, so only the triangles change. Per size, each round runs, for
# embree then obvhs (round-robin): `obscurance info --json` (BVH build seconds and memory) and
#   obscurance points MESH --input CSV --samples 8x8 --rho linear --dmax 0.5 --threads T
#                        --sampler S --backend B
# (--dmax 0.5 is box.toml's; the generated meshes have no sidecar) under `/usr/bin/time -v`
# for its peak resident memory, reading the trace seconds from its summary line. Medians over
# R rounds (default 3). Prints one row per size and backend: build seconds (and per million
# triangles), BVH MiB, the points job's peak RSS and its growth per triangle over the smallest
# size's, trace seconds, Mrays/s, the rate over the smallest size's rate, and obvhs/embree.
# --quick: sizes 24,48, 5,000 points, 1 round (a smoke run). The full default run takes about
# 16 minutes on 2 shared cores, plus about half a minute to generate the meshes the first time.
set -euo pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
die() { echo "mesh_scale.sh: $*" >&2; exit 1; }

bin="$root/target/release/obscurance"
divs=""
points=""
rounds=""
sampler=halton
threads=2
quick=0
while [ $# -gt 0 ]; do
  case $1 in
    --bin) [ $# -ge 2 ] || die "--bin needs a path"; bin=$2; shift 2 ;;
    --divs) [ $# -ge 2 ] || die "--divs needs a list"; divs=$2; shift 2 ;;
    --points) [ $# -ge 2 ] || die "--points needs a number"; points=$2; shift 2 ;;
    --rounds) [ $# -ge 2 ] || die "--rounds needs a number"; rounds=$2; shift 2 ;;
    --sampler) [ $# -ge 2 ] || die "--sampler needs a name"; sampler=$2; shift 2 ;;
    --threads) [ $# -ge 2 ] || die "--threads needs a number"; threads=$2; shift 2 ;;
    --quick) quick=1; shift ;;
    -h|--help) sed -n '2,/^set -euo/p' "${BASH_SOURCE[0]}" | sed '$d; s/^# \{0,1\}//'; exit 0 ;;
    *) die "unknown argument $1 (see --help)" ;;
  esac
done
if [ "$quick" = 1 ]; then
  divs=${divs:-24,48}
  points=${points:-5000}
  rounds=${rounds:-1}
fi
divs=${divs:-24,48,96,192,384,560}
points=${points:-200000}
rounds=${rounds:-3}
[[ $points =~ ^[1-9][0-9]*$ ]] || die "--points must be a positive whole number, not $points"
[[ $rounds =~ ^[1-9][0-9]*$ ]] || die "--rounds must be a positive whole number, not $rounds"
[[ $threads =~ ^[1-9][0-9]*$ ]] || die "--threads must be a positive whole number, not $threads"
case $sampler in random|halton|sobol|systematic|stratified) ;; *) die "unknown sampler $sampler" ;; esac
[ -x /usr/bin/time ] || die "/usr/bin/time (GNU time) is missing: apt-get install time"
[ -x "$bin" ] || die "binary $bin is missing or not executable (cargo build --release --features obvhs)"
bin=$(realpath "$bin")
for b in embree obvhs; do
  "$bin" info "$root/scenes/box.obj" --backend "$b" --json >/dev/null 2>&1 \
    || die "binary $bin has no $b backend (cargo build --release --features obvhs)"
done

cache="$root/target/scenes-cache"
mkdir -p "$cache/points"
IFS=, read -r -a div_list <<<"$divs"
meshes=()
for n in "${div_list[@]}"; do
  [[ $n =~ ^[1-9][0-9]*$ ]] && [ $((n % 2)) = 0 ] || die "--divs takes even whole numbers, not $n"
  mesh="$cache/box-divs$n.obj"
  if [ ! -f "$mesh" ] || [ "$root/scenes/make_box.py" -nt "$mesh" ]; then
    echo "generating $mesh" >&2
    python3 "$root/scenes/make_box.py" --divs "$n" "$mesh" >/dev/null
  fi
  meshes+=("$mesh")
done
pts="$cache/points/box-$(printf '%s' "$root/scenes/box.obj" | cksum | cut -d' ' -f1)-$points.csv"
if [ ! -f "$pts" ] || [ "$root/scenes/box.obj" -nt "$pts" ]; then
  echo "drawing $points points on box" >&2
  python3 "$root/benches/surface_points.py" "$root/scenes/box.obj" "$points" "$pts"
fi

work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
results="$work/results.tsv"
: >"$results"
start=$(date +%s)
for i in "${!meshes[@]}"; do
  mesh=${meshes[$i]}
  n=${div_list[$i]}
  for r in $(seq "$rounds"); do
    for b in embree obvhs; do
      "$bin" info "$mesh" --backend "$b" --threads "$threads" --json >"$work/info.json" \
        || die "failed: $bin info $mesh --backend $b"
      if ! /usr/bin/time -v -o "$work/time.txt" "$bin" points "$mesh" --input "$pts" \
        --output "$work/out.csv" --samples 8x8 --rho linear --dmax 0.5 --threads "$threads" \
        --sampler "$sampler" --backend "$b" >/dev/null 2>"$work/err"; then
        cat "$work/err" >&2
        die "failed: $bin points $mesh --backend $b"
      fi
      t=$(grep -o 'trace [0-9.]* s' "$work/err" | tail -n 1 | awk '{print $2}')
      [ -n "$t" ] || die "no 'trace X s' in the summary of the points job on $mesh"
      rss=$(awk -F: '/Maximum resident set size/ {gsub(/ /, "", $2); print $2}' "$work/time.txt")
      python3 - "$work/info.json" "$n" "$b" "$t" "$rss" >>"$results" <<'PY'
import json, sys
j = json.load(open(sys.argv[1]))
print("%s\t%s\t%d\t%r\t%d\t%s\t%s" % (sys.argv[2], sys.argv[3], j["triangles"],
      j["backend"]["build_secs"], j["backend"]["memory_bytes"], sys.argv[4], sys.argv[5]))
PY
    done
  done
  echo "divs $n done ($(( $(date +%s) - start )) s)" >&2
done

python3 - "$results" "$points" "$sampler" "$threads" "$rounds" <<'PY'
import statistics, sys
results, points, sampler, threads, rounds = sys.argv[1], int(sys.argv[2]), sys.argv[3], sys.argv[4], sys.argv[5]
runs, sizes = {}, []
for line in open(results):
    n, b, tris, build, mem, trace, rss = line.split()
    if int(n) not in sizes:
        sizes.append(int(n))
    runs.setdefault((int(n), b), []).append((int(tris), float(build), int(mem), float(trace), int(rss) * 1024))
med = statistics.median
rays = points * 64
row = {}
for (n, b), rs in runs.items():
    row[(n, b)] = dict(tris=rs[0][0], build=med(r[1] for r in rs), mem=rs[0][2],
                       trace=med(r[3] for r in rs), rss=med(r[4] for r in rs))
print("box subdivided; %d points x 8x8 %s samples, rho linear, dmax 0.5, %s threads; medians of %s rounds\n"
      % (points, sampler, threads, rounds))
cols = ["divs", "triangles", "backend", "build s", "build s/Mtri", "BVH MiB", "peak RSS MiB",
        "RSS bytes/added tri", "trace s", "Mrays/s", "rate / smallest", "obvhs/embree rate"]
print("| " + " | ".join(cols) + " |")
print("|" + "---|" * len(cols))
first = sizes[0]
for n in sizes:
    for b in ("embree", "obvhs"):
        r, r0 = row[(n, b)], row[(first, b)]
        rate = rays / r["trace"] / 1e6
        rate0 = rays / r0["trace"] / 1e6
        added = r["tris"] - r0["tris"]
        growth = "%.0f" % ((r["rss"] - r0["rss"]) / added) if added > 0 else "-"
        ratio = "%.3f" % (row[(n, "embree")]["trace"] / r["trace"]) if b == "obvhs" else ""
        print("| " + " | ".join([str(n), "{:,}".format(r["tris"]), b, "%.3f" % r["build"],
              "%.3f" % (r["build"] / r["tris"] * 1e6), "%.1f" % (r["mem"] / 2 ** 20),
              "%.1f" % (r["rss"] / 2 ** 20), growth, "%.3f" % r["trace"], "%.2f" % rate,
              "%.3f" % (rate / rate0), ratio]) + " |")
PY
echo "total $(( $(date +%s) - start )) s" >&2
