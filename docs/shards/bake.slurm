#!/bin/bash
# One shard of an obscurance bake per array task; submit with docs/shards/submit-slurm.sh,
# which queues the merge to run once every task has succeeded.
#
#   MESH=/shared/assets/ship.obj OUT=/shared/bakes/ship.exr sbatch --array=0-15 bake.slurm
#
# Every task must see the same MESH (same bytes, same path) and write beside the same OUT on
# a shared file system; task K writes OUT.shard-K-of-N atomically, so a requeued task simply
# rewrites its part.
#SBATCH --job-name=obscurance-bake
#SBATCH --array=0-15
#SBATCH --cpus-per-task=32
#SBATCH --mem=8G
#SBATCH --time=02:00:00
#SBATCH --requeue
#SBATCH --output=obscurance-bake-%A_%a.log
set -euo pipefail
: "${MESH:?set MESH to the OBJ}" "${OUT:?set OUT to the .exr (lightmap) or .ply (per-vertex) output}"
N=${SLURM_ARRAY_TASK_COUNT}
K=$((SLURM_ARRAY_TASK_ID - ${SLURM_ARRAY_TASK_MIN:-0}))
case "$OUT" in
  *.exr) WHAT=(--lightmap "${SIZE:-4096}" --out "$OUT" --padding "${PADDING:-4}") ;;
  *.ply) WHAT=(--per-vertex "$OUT") ;;
  *) echo "OUT must end in .exr or .ply" >&2; exit 1 ;;
esac
# Same seed, sampler and samples in every task: a shard's header records them and merge
# refuses parts that differ.
exec obscurance bake "$MESH" "${WHAT[@]}" \
  --samples "${SAMPLES:-16x16}" --seed "${SEED:-0}" \
  --threads "$SLURM_CPUS_PER_TASK" --quiet --shard "$K/$N"
