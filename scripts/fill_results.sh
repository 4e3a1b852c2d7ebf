#!/usr/bin/env bash
# Regenerates the README's gap-filling table: `swarmlabel fill-eval` (30 hidden known stretches of 0.1-1 s,
# seed 1) on every labelled trial of ../shared/data/trials, then the mean over trials of each method's per-gap
# RMSE, RMSE over all filled points, and pooled RMSE on gaps of 0.5 s or more. Usage: scripts/fill_results.sh
set -euo pipefail
cd "$(dirname "$0")/.."
data=${SWARMLABEL_DATA:-../shared/data}
cargo build --release -q -p swarmlabel
bin=target/release/swarmlabel
out=$(mktemp)
log=$(mktemp)
trap 'rm -f "$out" "$log"' EXIT
for f in "$data"/trials/*; do
  case "$f" in
    *S09_KneeltoRun02*) continue ;; # raw, unlabelled: no truth to hide
  esac
  if ! "$bin" fill-eval "$f" --json 2>"$log" | tail -1 >>"$out"; then
    echo "fill-eval failed on $f:" >&2
    cat "$log" >&2
    exit 1
  fi
done
python3 - "$out" <<'PY'
import json, sys
rows = [json.loads(l) for l in open(sys.argv[1]) if l.strip()]
methods = ["auto", "rigid", "pca", "pattern", "spline"]
print(f"{len(rows)} labelled trials, seed 1\n")
print("| method | per-gap RMSE, mm | RMSE over all filled points, mm | gaps ≥ 0.5 s, mm |")
print("|---|---:|---:|---:|")
for m in methods:
    vals = [r["methods"][m] for r in rows if m in r["methods"]]
    def mean(key):
        xs = [v[key] for v in vals if v.get(key) is not None]
        return sum(xs) / len(xs) if xs else float("nan")
    print(f"| {m} | {mean('mean_gap_rmse_mm'):.1f} | {mean('rmse_mm'):.1f} | {mean('long_rmse_mm'):.1f} |")
PY
