#!/bin/bash
# A fine design map on a Slurm cluster: one array task per shard, then one merge.
#
#   mkdir -p map-shards && sbatch --array=1-64 examples/map_slurm.sh   # 64 shards, any order
#   hcr-explorer map --merge map-shards --out-dir map-output   # once every task has finished
#
# Each task writes map-shards/map_shard_K_of_64.csv (and its .json); a task that dies is
# simply submitted again (sbatch --array=K ...): it computes only the cells its file lacks.
# For another number of shards set MAP_SHARDS and --array=1-MAP_SHARDS alike.
# The folder must be on a file system every node sees. Adjust the axes, speeds and study.
#SBATCH --job-name=hcr-map
#SBATCH --cpus-per-task=4
#SBATCH --time=04:00:00
#SBATCH --output=map-shards/slurm-%A_%a.log
set -euo pipefail
# The number of shards, fixed: a task resubmitted alone (sbatch --array=K) is still K of N.
N=${MAP_SHARDS:-64}
K=${SLURM_ARRAY_TASK_ID:?run this with sbatch --array=1-N}
mkdir -p map-shards
export RAYON_NUM_THREADS=${SLURM_CPUS_PER_TASK:-4}
hcr-explorer map \
  --x pressure_angle_deg=14:28:200 \
  --y addendum_coefficient=0.8:1.6:200 \
  --speeds 1000:15000:50 \
  --shard "$K/$N" \
  --out-dir map-shards
