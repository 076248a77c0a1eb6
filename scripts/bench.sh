#!/usr/bin/env bash
# Times whole realizations of fine I std, bimodal1 I std, bimodal1 II press and bimodal3 VI
# press with both engines in one run; prints the speed-up and each engine's peak resident
# memory (/usr/bin/time -v). See scripts/bench.py for the method.
#
#   scripts/bench.sh               # 5 seeds per preset and engine
#   RUNS=9 scripts/bench.sh        # more seeds
#   BIN=path/to/sweep scripts/bench.sh
#   ONLY="bimodal3 VI press" scripts/bench.sh   # one preset (or a comma-separated list)
# Without BIN the script builds the release binary and runs $CARGO_TARGET_DIR/release/sweep
# (target/release/sweep when CARGO_TARGET_DIR is unset); see scripts/sweep-bin.sh.
set -euo pipefail
cd "$(dirname "$0")/.."
source scripts/sweep-bin.sh bench.sh
export BIN
[[ -x /usr/bin/time ]] || { echo "bench.sh needs GNU time at /usr/bin/time (apt-get install time)" >&2; exit 2; }
exec python3 scripts/bench.py
