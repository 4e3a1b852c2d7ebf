#!/usr/bin/env bash
# Every static-calibrated run, one row each: HC002D's walk and turn labelled with the template of their static
# trial, and OpenSim's subject01 walk with the template of their T-pose static; clean and soma, each rotation,
# for each seed of SEEDS (an `eval --seed` list, default 1-10). The README's static-calibrated tables are means of
# these; this lists every run, for seeing which ones fall and for comparing two builds run by run
# (`scripts/summarise_runs.py`). Usage: scripts/standing_runs.sh [SEEDS] > runs.md
set -euo pipefail
cd "$(dirname "$0")/.."
data=${SWARMLABEL_DATA:-../shared/data}
seeds=${1:-1-10}
cargo build --release -q -p swarmlabel
bin=target/release/swarmlabel
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
t="$data/trials"
"$bin" calibrate "$t/biomechzoo-mcgill--HC002D__Static__HC002D02.c3d" -o "$tmp/hc002d.toml" >/dev/null 2>&1
"$bin" calibrate "$t/opensim-models--Pipelines__Gait2392_Simbody__subject01_static.trc" -o "$tmp/subject01.toml" >/dev/null 2>&1
{
  "$bin" eval "$t/biomechzoo-mcgill--HC002D__Straight__HC002D06.c3d" "$t/biomechzoo-mcgill--HC002D__Turn__HC002D25.c3d" \
    --template "$tmp/hc002d.toml" --rename LD1M0=LD1M,RD1M0=RD1M --protocol clean,soma --rotate none,yaw,so3 \
    --seed "$seeds" 2>/dev/null
  "$bin" eval "$t/opensim-models--Pipelines__Gait2392_Simbody__subject01_walk1.trc" --template "$tmp/subject01.toml" \
    --protocol clean,soma --rotate none,yaw,so3 --seed "$seeds" 2>/dev/null
} | grep '^|' | grep -v -- '---' | awk 'NR == 1 || !/^\| trial/'
