#!/usr/bin/env bash
# Every self-calibrated run, one row each: the trials of scripts/results.sh's first table (each labelled against a
# template calibrated from itself), clean and soma, each rotation, for each seed of SEEDS (an `eval --seed` list,
# default 1-10: 1,020 runs). The README's self-calibrated table is the means of seeds 1-3; this lists every run,
# for seeing which fall and for comparing two builds run by run (`scripts/summarise_runs.py`).
# Usage: scripts/self_runs.sh [SEEDS] > runs.md
set -euo pipefail
cd "$(dirname "$0")/.."
data=${SWARMLABEL_DATA:-../shared/data}
seeds=${1:-1-10}
cargo build --release -q -p swarmlabel
t="$data/trials"
source scripts/trials.sh
target/release/swarmlabel eval "${trials[@]}" --protocol clean,soma --rotate none,yaw,so3 --method auto \
  --seed "$seeds" 2>/dev/null | grep '^|' | grep -v -- '---' | awk 'NR == 1 || !/^\| trial/'
