#!/bin/bash
# Submits N bake shards as a Slurm job array and the merge after them. Arguments are passed
# to both sbatch calls, ahead of the scripts' #SBATCH lines (which they override): give your
# cluster's sizes, partition or account there.
#   MESH=/shared/assets/ship.obj OUT=/shared/bakes/ship.exr N=16 docs/shards/submit-slurm.sh
#   MESH=… OUT=… docs/shards/submit-slurm.sh --cpus-per-task=8 --mem=4G --partition=cpu
set -euo pipefail
: "${MESH:?}" "${OUT:?}" "${N:=16}"
here=$(dirname "$0")
array=$(sbatch --parsable --export=ALL --array="0-$((N - 1))" "$@" "$here/bake.slurm")
sbatch --export=ALL,N="$N" --dependency="afterok:${array%%;*}" "$@" "$here/merge.slurm"
