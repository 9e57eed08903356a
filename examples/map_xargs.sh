#!/bin/bash
# A design map split into shards run as separate processes on one machine (or, with GNU
# parallel's --sshlogin, on several), then merged: the same CSV and plots as one run.
#
#   examples/map_xargs.sh [SHARDS] [PARALLEL]     # default 8 shards, 2 at a time
#
# The map is set by X, Y and SPEEDS in the environment (defaults below; `--static` in
# MAP_OPTIONS for geometry and stiffness only). Rerun it after an interruption: each shard
# computes only the cells its file lacks, and the merge gives the whole map.
set -euo pipefail
N=${1:-8}
P=${2:-2}
BIN=${HCR_EXPLORER:-hcr-explorer}
X=${X:-pressure_angle_deg=16:24:30}
Y=${Y:-addendum_coefficient=1.0:1.5:30}
SPEEDS=${SPEEDS:-1000:15000:100}
OUT=${OUT:-map-output}
SHARDS=${SHARDS_DIR:-map-shards}
mkdir -p "$SHARDS"
# shellcheck disable=SC2086 # MAP_OPTIONS is a list of options
seq 1 "$N" | xargs -P "$P" -I{} env RAYON_NUM_THREADS=1 "$BIN" map \
  --x "$X" --y "$Y" ${MAP_OPTIONS:---speeds $SPEEDS} \
  --shard {}/"$N" --out-dir "$SHARDS"
"$BIN" map --merge "$SHARDS" --out-dir "$OUT"
