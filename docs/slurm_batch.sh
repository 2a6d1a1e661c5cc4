#!/bin/sh
# A Slurm job array running `geomhair batch` in shards (see docs/cluster.md):
#   INPUTS=scans/ OUTDIR=out/ sbatch --array=0-15 docs/slurm_batch.sh
# Task I of an array of N runs `geomhair batch INPUTS -o OUTDIR --shard I/N`: the N tasks cover
# the scans exactly once, on whichever nodes Slurm picks. Rerunning the array (or one task) skips
# finished scans and resumes interrupted ones. Set the memory request from summary.csv's
# peak_memory_mb of a trial run (largest scan + 25%); each task runs one scan at a time here.
#SBATCH --job-name=geomhair-batch
#SBATCH --cpus-per-task=2
#SBATCH --mem=2G
#SBATCH --time=08:00:00
#SBATCH --output=geomhair-batch-%A_%a.log
# Environment: INPUTS (folder or manifest), OUTDIR (on a file system every node sees),
# GEOMHAIR (the executable; default geomhair), GEOMHAIR_OPTIONS (reconstruct's options for every
# scan), SHARDS (default: the array's size).
set -eu
shards=${SHARDS:-${SLURM_ARRAY_TASK_COUNT:?run this script as a job array (sbatch --array=0-N-1)}}
# shellcheck disable=SC2086 # GEOMHAIR_OPTIONS is a list of options
exec "${GEOMHAIR:-geomhair}" batch "$INPUTS" -o "$OUTDIR" --shard "$SLURM_ARRAY_TASK_ID/$shards" \
  --threads "${SLURM_CPUS_PER_TASK:-1}" ${GEOMHAIR_OPTIONS:-}
