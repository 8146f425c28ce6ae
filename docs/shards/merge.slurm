#!/bin/bash
# Merges the shards of bake.slurm into OUT (and OUT's .png preview, or CSV for per-vertex
# bakes with CSV=path). Queued by submit-slurm.sh with --dependency=afterok:<array job>.
#SBATCH --job-name=obscurance-merge
#SBATCH --cpus-per-task=1
#SBATCH --mem=8G
#SBATCH --time=00:30:00
#SBATCH --output=obscurance-merge-%j.log
set -euo pipefail
: "${OUT:?set OUT}" "${N:?set N, the number of shards}"
parts=()
for ((k = 0; k < N; k++)); do parts+=("$OUT.shard-$k-of-$N"); done
extra=()
[[ -n "${CSV:-}" ]] && extra=(--csv "$CSV")
obscurance merge "${parts[@]}" --out "$OUT" "${extra[@]}"
# The parts are no longer needed once the output is in place.
rm -f -- "${parts[@]}"
