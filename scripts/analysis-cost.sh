#!/usr/bin/env bash
# The cost of the analyses (R13-R16) against generation, one realization at a time on one
# core: `sweep single` for the fine powder, case VI std (its 3,000 blocks per unit volume and
# random angles make the costliest R15), domain sides L = 1 and 2 (N = 256 L voxels), with R13
# and R15 up to the paper's L/2 and up to shorter cutoffs `--r-max`. Prints, per row, the
# medians over seeds 1..S of generation seconds (result.json's elapsed_s), analysis seconds
# (computing and writing the four files, as `sweep single` prints them) and their ratio.
#
#   scripts/analysis-cost.sh            # S = 3; builds the release binary first
#   S=5 BIN=path/to/sweep scripts/analysis-cost.sh
# Without BIN the script builds the release binary and runs $CARGO_TARGET_DIR/release/sweep
# (target/release/sweep when CARGO_TARGET_DIR is unset); see scripts/sweep-bin.sh.
set -euo pipefail
cd "$(dirname "$0")/.."
source scripts/sweep-bin.sh analysis-cost.sh
S=${S:-3}
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT
row() { # L r_max|half
  local l=$1 r=$2 flags=()
  [[ $r == half ]] || flags=(--r-max "$r")
  for seed in $(seq 1 "$S"); do
    "$BIN" single --powder fine --case VI --seed "$seed" --domain "$l" --voxels $((256 * l)) \
      --out "$out/r" "${flags[@]}" 2>&1 | grep -o 'analyses [0-9.]*' | cut -d' ' -f2 > "$out/a"
    python3 -c 'import json,sys; print(json.load(open(sys.argv[1]))["elapsed_s"], open(sys.argv[2]).read().strip())' \
      "$out/r/result.json" "$out/a"
  done | python3 -c '
import statistics, sys
rows = [tuple(map(float, l.split())) for l in sys.stdin]
g = statistics.median(r[0] for r in rows)
a = statistics.median(r[1] for r in rows)
print(f"| {sys.argv[1]} | {sys.argv[2]} | {g:.3f} s | {a:.3f} s | {a / g:.2f} |")' "$l" "$r"
}
echo "| L | r_max | generation | analyses | analyses / generation |"
echo "| --- | --- | --- | --- | --- |"
for r in half 0.35 0.25 0.2 0.15; do row 1 "$r"; done
for r in half 0.5 0.25 0.2; do row 2 "$r"; done
