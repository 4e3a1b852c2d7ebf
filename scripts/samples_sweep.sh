#!/usr/bin/env bash
# A generalisation check beyond the trials the labeller was developed on: every C3D file of the c3d.org sample
# collection in ../shared/data/c3d-samples (other labs, other systems, other marker sets; many are test files for
# readers rather than captures), each labelled against a template calibrated from itself, under clean + yaw and
# soma + yaw, for each seed of SEEDS (default 1). One row per file and run; a file eval cannot take (no labelled
# markers, two subjects in one file, no vertical) gets one `ERR` line with the reason.
# Usage: scripts/samples_sweep.sh [SEEDS] > sweep.md
set -euo pipefail
cd "$(dirname "$0")/.."
data=${SWARMLABEL_DATA:-../shared/data}
seeds=${1:-1}
cargo build --release -q -p swarmlabel
bin=target/release/swarmlabel
for f in "$data"/c3d-samples/*.c3d "$data"/c3d-samples/*.C3D; do
  [ -e "$f" ] || continue
  if out=$("$bin" eval "$f" --protocol clean,soma --rotate yaw --seed "$seeds" 2>&1); then
    echo "$out" | grep '^| '
  else
    echo "ERR $(basename "$f"): $(echo "$out" | tail -n 1)"
  fi
done | awk '/^\| trial/ { if (seen++) next } 1'
