#!/usr/bin/env bash
# A bake's trace rate against the `points` job's on the same mesh and the same surface points,
# for two obscurance binaries, all four runs alternated in every round so that they see the same
# machine load:
#   benches/bake_rate.sh OLD NEW MESH MODE [SAMPLES] [BACKEND] [ROUNDS]
# MODE: `vertex` (a per-vertex bake) or `lightmap:SIZE` (a SIZE lightmap over the mesh's UVs;
# over a new atlas, --unwrap, where an OBJ has no `vt` or with `lightmap:SIZE:unwrap`).
# SAMPLES (default 8x8) Halton samples per point, BACKEND (default embree), ROUNDS (default 5);
# THREADS (default 2) worker threads.
#
# The points are the bake's own work list, written as a `points` CSV by the `bake_points` bench
# binary (built here from this checkout): exactly the positions and hemisphere axes the bake
# traces, one row per traced vertex (welded copies once, unused vertices not) or texel. Rates
# come from the jobs' own timers (the bake line's `bake X s`, the points line's `trace X s`,
# both without loading or the backend's build) and the rays each traced (items x samples).
# Each binary's bake and points run back to back (the order reversed every other round), so
# the median of each round's bake / points is the figure to read on a loaded machine. Prints
# each round, the median Mrays/s of each job and binary, bake / points per binary (the ratio
# of the medians and the median of each round's ratio) and NEW / OLD per job. The bake line's
# seconds have three decimals: choose samples that make each run trace for a second or more. The
# two binaries' outputs must be byte-identical, or the script fails; with VALUES_MAY_DIFFER=1
# it only says which differ.
set -euo pipefail
[ $# -ge 4 ] || {
  echo "usage: benches/bake_rate.sh OLD NEW MESH vertex|lightmap:SIZE[:unwrap] [SAMPLES] [BACKEND] [ROUNDS]" >&2
  exit 2
}
old=$(realpath "$1")
new=$(realpath "$2")
mesh=$(realpath "$3")
mode=$4
samples=${5:-8x8}
backend=${6:-embree}
rounds=${7:-5}
threads=${THREADS:-2}
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
cd "$root"
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT

spp=$(awk -v s="$samples" 'BEGIN { n = split(s, a, "x"); print (n == 2) ? a[1] * a[2] : a[1] }')
case $mode in
  vertex)
    dump=(vertex)
    bake_out() { echo "--per-vertex $1.ply"; }
    ;;
  lightmap:*)
    IFS=: read -r _ size unwrap <<<"$mode"
    dump=(lightmap "$size")
    flags=""
    if [ "$unwrap" = unwrap ] || { [[ $mesh == *.obj ]] && ! grep -q '^vt ' "$mesh"; }; then
      dump+=(--unwrap)
      flags=" --unwrap"
    fi
    bake_out() { echo "--lightmap $size --out $1.exr --no-preview$flags"; }
    ;;
  *) echo "MODE must be vertex or lightmap:SIZE[:unwrap]" >&2; exit 2 ;;
esac

dumper=${BAKE_POINTS:-$(cargo build --release --bench bake_points --message-format=json 2>/dev/null |
  python3 -c '
import json, sys
for line in sys.stdin:
    m = json.loads(line)
    if m.get("reason") == "compiler-artifact" and m["target"]["name"] == "bake_points" and m.get("executable"):
        print(m["executable"])')}
[ -x "$dumper" ] || { echo "cannot build the bake_points bench binary" >&2; exit 1; }
"$dumper" "$mesh" "$work/points.csv" "${dump[@]}" 2>/dev/null
points=$(($(wc -l <"$work/points.csv") - 1))
common=(--samples "$samples" --backend "$backend" --threads "$threads")

# Each prints Mrays/s from its own timer.
bake() {
  local line items secs
  # shellcheck disable=SC2046
  line=$("$1" bake "$mesh" $(bake_out "$2") "${common[@]}" 2>&1 | grep '^wrote')
  items=$(sed -E 's/.*: ([0-9]+) (vertices|texels) of.*/\1/' <<<"$line")
  [ "$items" = "$points" ] || { echo "the bake traced $items items, the CSV has $points points" >&2; exit 1; }
  secs=$(sed -E 's/.* bake ([0-9.]+) s.*/\1/' <<<"$line")
  awk -v n="$items" -v k="$spp" -v s="$secs" 'BEGIN { printf "%.3f", n * k / s / 1e6 }'
}
trace() {
  local secs
  secs=$("$1" points "$mesh" --input "$work/points.csv" --out "$2.csv" "${common[@]}" 2>&1 |
    sed -nE 's/.*; trace ([0-9.]+) s$/\1/p')
  awk -v n="$points" -v k="$spp" -v s="$secs" 'BEGIN { printf "%.3f", n * k / s / 1e6 }'
}

echo "$(basename "$mesh") $mode, $points points, $samples halton, $backend, $threads threads, $rounds rounds (Mrays/s)"
ob=() nb=() op=() np=()
for r in $(seq "$rounds"); do
  # Each binary's bake and points run back to back, so that their ratio sees one load; the
  # order reverses every other round.
  if [ $((r % 2)) = 1 ]; then
    a=$(bake "$old" "$work/old")
    c=$(trace "$old" "$work/old")
    d=$(trace "$new" "$work/new")
    b=$(bake "$new" "$work/new")
  else
    b=$(bake "$new" "$work/new")
    d=$(trace "$new" "$work/new")
    c=$(trace "$old" "$work/old")
    a=$(bake "$old" "$work/old")
  fi
  awk -v r="$r" -v a="$a" -v b="$b" -v c="$c" -v d="$d" 'BEGIN {
    printf "round %d: bake old %s new %s, points old %s new %s, bake/points old %.3f new %.3f\n",
      r, a, b, c, d, a / c, b / d }'
  ob+=("$a") nb+=("$b") op+=("$c") np+=("$d")
done
differ=""
for f in old.ply:new.ply old.exr:new.exr old.csv:new.csv; do
  x=$work/${f%%:*} y=$work/${f##*:}
  [ -f "$x" ] || continue
  cmp -s "$x" "$y" || differ+=" ${x##*.}"
done
if [ -n "$differ" ]; then
  [ "${VALUES_MAY_DIFFER:-0}" = 1 ] || { echo "old and new outputs differ:$differ" >&2; exit 1; }
  echo "old and new outputs differ:$differ"
fi
median() { printf '%s\n' "$@" | sort -g | awk '{a[NR] = $1} END {print (NR % 2) ? a[(NR + 1) / 2] : (a[NR / 2] + a[NR / 2 + 1]) / 2}'; }
old_ratio=() new_ratio=()
for i in "${!ob[@]}"; do
  old_ratio+=("$(awk -v x="${ob[$i]}" -v y="${op[$i]}" 'BEGIN { printf "%.4f", x / y }')")
  new_ratio+=("$(awk -v x="${nb[$i]}" -v y="${np[$i]}" 'BEGIN { printf "%.4f", x / y }')")
done
awk -v ob="$(median "${ob[@]}")" -v nb="$(median "${nb[@]}")" -v op="$(median "${op[@]}")" \
  -v np="$(median "${np[@]}")" -v orr="$(median "${old_ratio[@]}")" -v nr="$(median "${new_ratio[@]}")" 'BEGIN {
  printf "median: old bake %.2f, points %.2f, bake/points %.3f (per round %.3f)\n", ob, op, ob / op, orr
  printf "median: new bake %.2f, points %.2f, bake/points %.3f (per round %.3f)\n", nb, np, nb / np, nr
  printf "new/old: bake %.3f, points %.3f\n", nb / ob, np / op }'
