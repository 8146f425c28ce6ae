#!/usr/bin/env bash
# The obvhs backend's trace time against Embree's, per scene, path and sampler, for one or more
# obscurance binaries timed in the same rounds:
#   benches/backend_ratio.sh [--bin NAME=PATH]... [--scenes LIST] [--points N] [--rounds R]
#                            [--samplers LIST] [--render WxH] [--threads T] [--quick]
# For every scene, every round runs, for each configuration, every (binary, backend) pair one
# after the other (round-robin), so a shared machine's load falls on all alike:
#   points: `obscurance points SCENE --input CSV --samples 8x8 --rho linear --threads T
#            --sampler S --backend B` on N (default 200,000) area-weighted surface points in a
#            seeded random order (benches/surface_points.py, seed 11);
#   render: `obscurance render SCENE --width W --height H` with the same options, from the
#            scene's sidecar camera (default 256x192: 3.1 million rays at 8x8).
# It times what each job's summary line reports as `trace X s` (the trace alone: no load, no
# BVH build), takes the median over R rounds (default 3), and prints one row per scene, path
# and sampler: each (binary, backend) median and obvhs/embree as a rate ratio (above 1: obvhs
# is faster); with more than one binary, each binary's rate against the first's too. Then per
# scene the BVH build seconds and memory of each backend (`obscurance info --json`, R rounds).
# Round 1's points outputs are cross-checked: each backend's mean obscurance must match
# Embree's (first binary) within 1e-3, or a warning names the row.
#
# --bin NAME=PATH  a binary (repeatable; default: this=target/release/obscurance); each must
#                  have both backends (cargo build --release --features obvhs)
# --scenes LIST    comma-separated OBJ paths or variant names of scenes/make_variants.py
#                  (generated once into target/scenes-cache/); default: scenes/box.obj,
#                  scenes/kitchen.obj,box-grid100,box-grid8,box-clutter,kitchen-575k,scan-room
# --samplers LIST  default: random,halton,sobol,systematic,stratified
# --quick          a smoke run: 5,000 points, 1 round, a 64x48 render, scenes box and box-grid8
#                  (unless --scenes or --points say otherwise)
# The full default run takes about 20 minutes per binary on 2 shared cores.
set -euo pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
die() { echo "backend_ratio.sh: $*" >&2; exit 1; }

bins=()
scenes=""
points=""
rounds=""
samplers="random,halton,sobol,systematic,stratified"
render=""
threads=2
quick=0
while [ $# -gt 0 ]; do
  case $1 in
    --bin) [ $# -ge 2 ] || die "--bin needs NAME=PATH"; bins+=("$2"); shift 2 ;;
    --scenes) [ $# -ge 2 ] || die "--scenes needs a list"; scenes=$2; shift 2 ;;
    --points) [ $# -ge 2 ] || die "--points needs a number"; points=$2; shift 2 ;;
    --rounds) [ $# -ge 2 ] || die "--rounds needs a number"; rounds=$2; shift 2 ;;
    --samplers) [ $# -ge 2 ] || die "--samplers needs a list"; samplers=$2; shift 2 ;;
    --render) [ $# -ge 2 ] || die "--render needs WxH"; render=$2; shift 2 ;;
    --threads) [ $# -ge 2 ] || die "--threads needs a number"; threads=$2; shift 2 ;;
    --quick) quick=1; shift ;;
    -h|--help) sed -n '2,/^set -euo/p' "${BASH_SOURCE[0]}" | sed '$d; s/^# \{0,1\}//'; exit 0 ;;
    *) die "unknown argument $1 (see --help)" ;;
  esac
done
if [ "$quick" = 1 ]; then
  scenes=${scenes:-scenes/box.obj,box-grid8}
  points=${points:-5000}
  rounds=${rounds:-1}
  render=${render:-64x48}
fi
scenes=${scenes:-scenes/box.obj,scenes/kitchen.obj,box-grid100,box-grid8,box-clutter,kitchen-575k,scan-room}
points=${points:-200000}
rounds=${rounds:-3}
render=${render:-256x192}
[[ $points =~ ^[1-9][0-9]*$ ]] || die "--points must be a positive whole number, not $points"
[[ $rounds =~ ^[1-9][0-9]*$ ]] || die "--rounds must be a positive whole number, not $rounds"
[[ $threads =~ ^[1-9][0-9]*$ ]] || die "--threads must be a positive whole number, not $threads"
[[ $render =~ ^([1-9][0-9]*)x([1-9][0-9]*)$ ]] || die "--render must be WxH, not $render"
width=${BASH_REMATCH[1]}
height=${BASH_REMATCH[2]}
[ ${#bins[@]} -gt 0 ] || bins=("this=$root/target/release/obscurance")

names=()
paths=()
for spec in "${bins[@]}"; do
  [[ $spec == *=* ]] || die "--bin takes NAME=PATH, not $spec"
  name=${spec%%=*}
  path=${spec#*=}
  [[ $name =~ ^[A-Za-z0-9_.-]+$ ]] || die "--bin name '$name' must be letters, digits, _ . -"
  [ -x "$path" ] || die "binary $path (--bin $name) is missing or not executable"
  path=$(realpath "$path")
  for b in embree obvhs; do
    "$path" info "$root/scenes/box.obj" --backend "$b" --json >/dev/null 2>&1 \
      || die "binary $path (--bin $name) has no $b backend (cargo build --release --features obvhs)"
  done
  names+=("$name")
  paths+=("$path")
done
IFS=, read -r -a sampler_list <<<"$samplers"
for s in "${sampler_list[@]}"; do
  case $s in random|halton|sobol|systematic|stratified) ;; *) die "unknown sampler $s" ;; esac
done

cache="$root/target/scenes-cache"
mkdir -p "$cache/points"
IFS=, read -r -a scene_specs <<<"$scenes"
scene_files=()
scene_names=()
for spec in "${scene_specs[@]}"; do
  case $spec in
    box-grid100|box-grid8|box-clutter|kitchen-575k|scan-room)
      file="$cache/$spec.obj"
      if [ ! -f "$file" ] || [ "$root/scenes/make_variants.py" -nt "$file" ] \
        || { [ "$spec" = kitchen-575k ] && [ "$root/scenes/make_kitchen.py" -nt "$file" ]; }; then
        echo "generating $file" >&2
        python3 "$root/scenes/make_variants.py" "$spec" "$file" >/dev/null
      fi
      name=$spec ;;
    *)
      file=$spec
      [[ $file = /* ]] || file="$root/$file"
      if [ ! -f "$file" ] && [ "$file" = "$root/scenes/kitchen.obj" ]; then
        echo "generating scenes/kitchen.obj" >&2
        python3 "$root/scenes/make_kitchen.py" >/dev/null
      fi
      [ -f "$file" ] || die "scene $spec not found (an OBJ path or one of box-grid100, box-grid8, box-clutter, kitchen-575k, scan-room)"
      name=$(basename "$file" .obj) ;;
  esac
  pts="$cache/points/$name-$(printf '%s' "$file" | cksum | cut -d' ' -f1)-$points.csv"
  if [ ! -f "$pts" ] || [ "$file" -nt "$pts" ]; then
    echo "drawing $points points on $name" >&2
    python3 "$root/benches/surface_points.py" "$file" "$points" "$pts"
  fi
  scene_files+=("$file")
  scene_names+=("$name")
  scene_points+=("$pts")
done

work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
results="$work/results.tsv"
: >"$results"

# One job; prints its trace seconds. Fails the script, showing the job's error, if it fails.
trace_secs() {
  local err="$work/err" t
  if ! "$@" >/dev/null 2>"$err"; then
    cat "$err" >&2
    die "failed: $*"
  fi
  t=$(grep -o 'trace [0-9.]* s' "$err" | tail -n 1 | awk '{print $2}')
  [ -n "$t" ] || die "no 'trace X s' in the summary of: $*"
  echo "$t"
}

start=$(date +%s)
for r in $(seq "$rounds"); do
  for si in "${!scene_files[@]}"; do
    file=${scene_files[$si]}
    name=${scene_names[$si]}
    for bi in "${!names[@]}"; do
      for b in embree obvhs; do
        "${paths[$bi]}" info "$file" --backend "$b" --threads "$threads" --json >"$work/info.json" \
          || die "failed: ${paths[$bi]} info $file --backend $b"
        python3 - "$work/info.json" "$name" "${names[$bi]}" "$b" "$r" >>"$results" <<'PY'
import json, sys
j = json.load(open(sys.argv[1]))
print("build\t%s\t-\t-\t%s\t%s\t%s\t%r\t%d\t%d" % (sys.argv[2], sys.argv[3], sys.argv[4], sys.argv[5],
      j["backend"]["build_secs"], j["backend"]["memory_bytes"], j["triangles"]))
PY
      done
    done
    for path in points render; do
      for s in "${sampler_list[@]}"; do
        for bi in "${!names[@]}"; do
          for b in embree obvhs; do
            common=(--samples 8x8 --rho linear --threads "$threads" --sampler "$s" --backend "$b")
            if [ "$path" = points ]; then
              t=$(trace_secs "${paths[$bi]}" points "$file" --input "${scene_points[$si]}" \
                --output "$work/out.csv" "${common[@]}")
              mean=-
              [ "$r" != 1 ] || mean=$(awk -F, 'NR > 1 {s += $7; n++} END {printf "%.6f", s / n}' "$work/out.csv")
            else
              t=$(trace_secs "${paths[$bi]}" render "$file" --out "$work/out.exr" --no-preview \
                --width "$width" --height "$height" "${common[@]}")
              mean=-
            fi
            printf 'trace\t%s\t%s\t%s\t%s\t%s\t%s\t%s\n' "$name" "$path" "$s" "${names[$bi]}" "$b" \
              "$r" "$t" >>"$results"
            [ "$mean" = - ] || printf 'mean\t%s\t%s\t%s\t%s\t%s\t%s\t%s\n' "$name" "$path" "$s" \
              "${names[$bi]}" "$b" "$r" "$mean" >>"$results"
          done
        done
      done
    done
    echo "round $r/$rounds: $name done ($(( $(date +%s) - start )) s)" >&2
  done
done

python3 - "$results" "$points" "${width}x$height" "$threads" "${names[@]}" <<'PY'
import statistics, sys
results, points, size, threads, bins = sys.argv[1], int(sys.argv[2]), sys.argv[3], sys.argv[4], sys.argv[5:]
trace, build, mean, tris, scenes, rows = {}, {}, {}, {}, [], []
for line in open(results):
    kind, scene, path, sampler, b, backend, rnd, value, *rest = line.rstrip("\n").split("\t")
    if scene not in scenes:
        scenes.append(scene)
    if kind == "trace":
        trace.setdefault((scene, path, sampler, b, backend), []).append(float(value))
        if (scene, path, sampler) not in rows:
            rows.append((scene, path, sampler))
    elif kind == "mean":
        mean[(scene, path, sampler, b, backend)] = float(value)
    else:
        build.setdefault((scene, b, backend), []).append((float(value), int(rest[0])))
        tris[scene] = int(rest[1])
med = statistics.median
cols = ["scene", "path", "sampler"]
for b in bins:
    cols += ["%s embree s" % b, "%s obvhs s" % b, "%s obvhs/embree" % b]
for b in bins[1:]:
    cols += ["%s/%s embree" % (b, bins[0]), "%s/%s obvhs" % (b, bins[0])]
print("trace seconds, median of %d rounds; %d points or a %s render, 8x8 samples, rho linear, %s threads"
      % (len(next(iter(trace.values()))), points, size, threads))
print("ratios are rates (above 1: the second named is faster)\n")
print("| " + " | ".join(cols) + " |")
print("|" + "---|" * len(cols))
worst = {b: (9e9, None) for b in bins}
warnings = []
for scene, path, sampler in rows:
    cells = [scene, path, sampler]
    t = {(b, k): med(trace[(scene, path, sampler, b, k)]) for b in bins for k in ("embree", "obvhs")}
    for b in bins:
        ratio = t[(b, "embree")] / t[(b, "obvhs")]
        cells += ["%.3f" % t[(b, "embree")], "%.3f" % t[(b, "obvhs")], "%.3f" % ratio]
        if ratio < worst[b][0]:
            worst[b] = (ratio, "%s %s %s" % (scene, path, sampler))
    for b in bins[1:]:
        cells += ["%.3f" % (t[(bins[0], k)] / t[(b, k)]) for k in ("embree", "obvhs")]
    print("| " + " | ".join(cells) + " |")
    ref = mean.get((scene, path, sampler, bins[0], "embree"))
    for b in bins:
        for k in ("embree", "obvhs"):
            m = mean.get((scene, path, sampler, b, k))
            if ref is not None and m is not None and abs(m - ref) > 1e-3:
                warnings.append("%s %s %s: %s %s mean %.6f, %s embree %.6f"
                                % (scene, path, sampler, b, k, m, bins[0], ref))
print()
for b in bins:
    print("%s: lowest obvhs/embree rate %.3f (%s)" % (b, worst[b][0], worst[b][1]))
print("\nBVH build, median of the rounds (obscurance info --threads %s)\n" % threads)
cols = ["scene", "triangles"]
for b in bins:
    cols += ["%s embree s" % b, "%s obvhs s" % b, "%s obvhs time / embree" % b,
             "%s embree MiB" % b, "%s obvhs MiB" % b]
print("| " + " | ".join(cols) + " |")
print("|" + "---|" * len(cols))
for scene in scenes:
    cells = [scene, "{:,}".format(tris[scene])]
    for b in bins:
        e, o = build[(scene, b, "embree")], build[(scene, b, "obvhs")]
        es, os_ = med(x for x, _ in e), med(x for x, _ in o)
        cells += ["%.4f" % es, "%.4f" % os_, "%.2fx" % (os_ / es),
                  "%.1f" % (e[0][1] / 2 ** 20), "%.1f" % (o[0][1] / 2 ** 20)]
    print("| " + " | ".join(cells) + " |")
if warnings:
    print("\nCROSS-CHECK: mean obscurance differs by more than 1e-3:")
    for w in warnings:
        print("  " + w)
PY
echo "total $(( $(date +%s) - start )) s" >&2
