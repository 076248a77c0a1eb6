#!/usr/bin/env bash
# Times one realization (fine and bimodal1, case I std, seed 1, fast engine, no analyses) on
# domains of side L = 1, 2, 3 with N = 256 L voxels, with the paper's F and with F scaled by
# L³ (--fail-limit-scales-with-volume): the README's "Larger domains" table. Each row gives
# blocks, wall seconds and peak resident MiB (/usr/bin/time -v) and the touched fraction.
#
#   scripts/domains.sh               # builds the release binary first
#   BIN=path/to/sweep scripts/domains.sh
# Without BIN the script builds the release binary and runs $CARGO_TARGET_DIR/release/sweep
# (target/release/sweep when CARGO_TARGET_DIR is unset); see scripts/sweep-bin.sh.
set -euo pipefail
# A failed run inside $(...) must stop the script, not leave a stale row.
shopt -s inherit_errexit
cd "$(dirname "$0")/.."
source scripts/sweep-bin.sh domains.sh
[[ -x /usr/bin/time ]] || { echo "domains.sh needs GNU time at /usr/bin/time (apt-get install time)" >&2; exit 2; }
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT
one() { # powder L [extra flags]: "blocks, s, MiB, φ"
  local powder=$1 l=$2
  shift 2
  rm -f "$out/r/result.json"
  /usr/bin/time -f "%e %M" -o "$out/time" "$BIN" single --powder "$powder" --case I --seed 1 --domain "$l" \
    --voxels $((256 * l)) --out "$out/r" --no-rdf --no-correlation --no-orientation --no-kinetics "$@" >/dev/null 2>&1
  python3 - "$out/r/result.json" "$out/time" <<'PY'
import json, sys
r = json.load(open(sys.argv[1]))
wall, kib = open(sys.argv[2]).read().split()
print(f"{sum(r['counts']):,}, {float(wall):.2f} s, {int(kib) / 1024:.0f}, {100 * r['phi_touched']:.1f}%", end="")
PY
}
echo "| L | F | fine: blocks, s, MiB, φ | bimodal1: blocks, s, MiB, φ |"
echo "| --- | --- | --- | --- |"
for l in 1 2 3; do
  fine=$(one fine $l)
  bimodal1=$(one bimodal1 $l)
  echo "| $l | 200,000 | $fine | $bimodal1 |"
done
for l in 2 3; do
  fine=$(one fine $l --fail-limit-scales-with-volume)
  bimodal1=$(one bimodal1 $l --fail-limit-scales-with-volume)
  echo "| $l | 200,000 · $((l * l * l)) (scaled) | $fine | $bimodal1 |"
done
