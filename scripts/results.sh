#!/usr/bin/env bash
# Regenerates the README's results tables from the shared trials (release build; runs one after the other, so
# frames per second are single-core figures). Usage: scripts/results.sh [SEEDS]
# SEEDS is an `eval --seed` list (default 1-3): one seed's accuracy moves by points per trial, so the headline
# self-calibrated table and the static-calibrated table are run over all of them (cells are means over the seeds,
# with an sd-over-seeds row); the other tables use the list's first seed only, to keep the run short.
set -euo pipefail
cd "$(dirname "$0")/.."
data=${SWARMLABEL_DATA:-../shared/data}
seeds=${1:-1-3}
first=${seeds%%[,-]*}
cargo build --release -q -p swarmlabel
bin=target/release/swarmlabel
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
# Progress lines go to a file, shown only when a run fails (a bad SEEDS list, a missing trial).
run() { "$bin" "$@" 2>"$tmp/stderr" || { tail -n 5 "$tmp/stderr" >&2; exit 1; }; }
t="$data/trials"
source scripts/trials.sh

echo "## Self-calibrated (each trial's template learnt from itself), fragments input, seeds $seeds (cells: mean over seeds)"
run eval "${trials[@]}" --protocol clean,soma --rotate none,yaw,so3 --method auto --seed "$seeds" --wide
echo
echo "## The paper's method under the same protocols, seed $first"
run eval "${trials[@]}" --protocol clean,soma --rotate none,yaw --method paper --seed "$first" --wide
echo
echo "## Per-frame points input (no fragments), auto, seed $first"
run eval "${trials[@]}" --protocol clean,soma --rotate yaw --input points --method auto --seed "$first" --wide
echo
echo "## Static-calibrated: template from HC002D's static trial, labelling their walk and turn, seeds $seeds (cells: mean over seeds)"
run calibrate "$t/biomechzoo-mcgill--HC002D__Static__HC002D02.c3d" -o "$tmp/hc002d.toml" >/dev/null
# The lab named the first metatarsal heads LD1M/RD1M in the static trial and LD1M0/RD1M0 in the walk and the turn
# (the same markers: their distances to five markers of their foot agree within 7 mm); the truth is read the template's way.
run eval "$t/biomechzoo-mcgill--HC002D__Straight__HC002D06.c3d" "$t/biomechzoo-mcgill--HC002D__Turn__HC002D25.c3d" \
  --template "$tmp/hc002d.toml" --rename LD1M0=LD1M,RD1M0=RD1M --protocol clean,soma --rotate none,yaw,so3 --method auto,paper --seed "$seeds" --wide
echo
echo "## Template from another dynamic trial: HC002D's straight walk labelling their turn, seeds $seeds (cells: mean over seeds)"
run calibrate "$t/biomechzoo-mcgill--HC002D__Straight__HC002D06.c3d" -o "$tmp/hc002d06.toml" >/dev/null
run eval "$t/biomechzoo-mcgill--HC002D__Turn__HC002D25.c3d" --template "$tmp/hc002d06.toml" \
  --protocol clean,soma --rotate none,yaw,so3 --method auto,paper --seed "$seeds" --wide
echo
echo "## Static-calibrated from a T-pose: OpenSim's subject01 static trial (arms held out) labelling their walk, seeds $seeds (cells: mean over seeds)"
run calibrate "$t/opensim-models--Pipelines__Gait2392_Simbody__subject01_static.trc" -o "$tmp/subject01.toml" >/dev/null
run eval "$t/opensim-models--Pipelines__Gait2392_Simbody__subject01_walk1.trc" --template "$tmp/subject01.toml" \
  --protocol clean,soma --rotate none,yaw,so3 --method auto,paper --seed "$seeds" --wide
