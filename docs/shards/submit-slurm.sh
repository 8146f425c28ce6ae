#!/bin/bash
# Submits N bake shards as a Slurm job array and the merge after them.
#   MESH=/shared/assets/ship.obj OUT=/shared/bakes/ship.exr N=16 docs/shards/submit-slurm.sh
set -euo pipefail
: "${MESH:?}" "${OUT:?}" "${N:=16}"
here=$(dirname "$0")
array=$(sbatch --parsable --export=ALL --array="0-$((N - 1))" "$here/bake.slurm")
sbatch --export=ALL,N="$N" --dependency="afterok:${array%%;*}" "$here/merge.slurm"
