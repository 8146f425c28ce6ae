#!/usr/bin/env bash
# Whole-process `points` rate of two obscurance binaries on the same input, run alternately so
# that both see the same machine load:
#   benches/points_rate.sh OLD_BINARY NEW_BINARY [POINTS] [ROUNDS]
# Input: POINTS (default 200,000) area-weighted kitchen surface points in a seeded random
# order, 4x4 Halton samples, rho = sqrt, all cores. Prints each round's wall seconds, the
# medians, and NEW / OLD as a rate ratio (above 1: NEW is faster). Both outputs must be
# byte-identical, or the script fails; with VALUES_MAY_DIFFER=1 (comparing across a change of
# values) it counts the rows that differ instead.
set -euo pipefail
[ $# -ge 2 ] || { echo "usage: benches/points_rate.sh OLD NEW [POINTS] [ROUNDS]" >&2; exit 2; }
old=$(realpath "$1")
new=$(realpath "$2")
points=${3:-200000}
rounds=${4:-5}
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
cd "$root"
[ -f scenes/kitchen.obj ] || python3 scenes/make_kitchen.py >/dev/null
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT

python3 benches/surface_points.py scenes/kitchen.obj "$points" "$work/in.csv"

run() {
  local bin=$1 out=$2 t0 t1
  t0=$(date +%s%N)
  "$bin" points scenes/kitchen.obj --input "$work/in.csv" --output "$out" 2>/dev/null
  t1=$(date +%s%N)
  awk -v ns=$((t1 - t0)) 'BEGIN {printf "%.4f", ns / 1e9}'
}
old_times=()
new_times=()
for r in $(seq "$rounds"); do
  o=$(run "$old" "$work/old.csv")
  n=$(run "$new" "$work/new.csv")
  printf 'round %d: old %.3f s, new %.3f s\n' "$r" "$o" "$n"
  old_times+=("$o")
  new_times+=("$n")
done
if ! cmp -s "$work/old.csv" "$work/new.csv"; then
  [ "${VALUES_MAY_DIFFER:-0}" = 1 ] || { echo "outputs differ" >&2; exit 1; }
  echo "rows that differ: $(diff "$work/old.csv" "$work/new.csv" | grep -c '^>') of $points"
fi
median() { printf '%s\n' "$@" | sort -g | awk '{a[NR] = $1} END {print (NR % 2) ? a[(NR + 1) / 2] : (a[NR / 2] + a[NR / 2 + 1]) / 2}'; }
mo=$(median "${old_times[@]}")
mn=$(median "${new_times[@]}")
awk -v o="$mo" -v n="$mn" -v p="$points" 'BEGIN {
  printf "median: old %.3f s (%.0f points/s), new %.3f s (%.0f points/s), new/old rate %.3f\n",
    o, p / o, n, p / n, o / n }'
