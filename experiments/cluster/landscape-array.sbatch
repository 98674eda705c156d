#!/usr/bin/env bash
# An embarrassingly parallel landscape as a Slurm job array, no MPI: array task I of N evaluates
# every N-th grid point (`swarmtune landscape --shard I/N`) into OUT.shard-I-of-N.csv, resuming
# it if a requeued task finds it half done. Merge afterwards with landscape-merge.sh (the same
# flags), e.g. as a dependent job:
#
#   j=$(sbatch --parsable --array=0-15 experiments/cluster/landscape-array.sbatch OUT.csv --trials 100)
#   sbatch --dependency=afterok:$j experiments/cluster/landscape-merge.sh 16 OUT.csv --trials 100
#
# Flags after OUT.csv are `swarmtune landscape`'s ([PROTOCOL.toml] --theta --log10-rho --trials
# --seed --engine); give the merge step the same ones.
#SBATCH --job-name=swarmtune-landscape
#SBATCH --ntasks=1
#SBATCH --cpus-per-task=16
#SBATCH --time=12:00:00
#SBATCH --requeue
#SBATCH --open-mode=append
#SBATCH --output=swarmtune-landscape-%A_%a.log
set -euo pipefail

out=${1:?usage: sbatch --array=0-(N-1) landscape-array.sbatch OUT.csv [landscape flags...]}
shift
bin=${SWARMTUNE:-${SLURM_SUBMIT_DIR:-.}/build/experiments/swarmtune}
n=${SLURM_ARRAY_TASK_COUNT:?run as a job array: sbatch --array=0-(N-1)}
i=$(( SLURM_ARRAY_TASK_ID - ${SLURM_ARRAY_TASK_MIN:-0} ))
exec "$bin" landscape "$@" --threads "${SLURM_CPUS_PER_TASK:-0}" --shard "$i/$n" \
  --out "$out.shard-$i-of-$n.csv"
