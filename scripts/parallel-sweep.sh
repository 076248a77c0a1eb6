#!/usr/bin/env bash
# Runs one sweep as N shards with GNU parallel, on this machine or over ssh on several
# machines that share the results folder (e.g. over NFS), then aggregates.
#
#   scripts/parallel-sweep.sh sweeps/paper-table3.toml 4 [results] [threads-per-shard] [run flags...]
#   # e.g. after the sweep file or the model changed: ... 4 results 1 --rerun-stale
#   # several machines (the binary and the folders at the same paths on each):
#   SSH_HOSTS=node1,node2 scripts/parallel-sweep.sh sweeps/paper-table3.toml 8 /shared/results 4
#
# Needs GNU parallel (Debian/Ubuntu: apt-get install parallel) and a built binary:
# `cargo build --release -p sweep` puts it in $CARGO_TARGET_DIR/release (target/release when
# that is unset); SWEEP_BIN=/path/to/sweep picks another.
#
# The recipe is the one line:
#   parallel --line-buffer sweep run SWEEP --results DIR --threads T --shard {}/N ::: $(seq 1 N)
# Rerunning the same command resumes: finished realizations are skipped. Checked locally with
# GNU parallel 20221122 (the same summary.csv as a one-process run); the ssh path is untested.
set -euo pipefail

usage="usage: scripts/parallel-sweep.sh SWEEP.toml N [RESULTS_DIR] [THREADS_PER_SHARD] [RUN FLAGS...]"
sweep_file=${1:?$usage}
shards=${2:?$usage}
shift 2
# The optional positions end at the first flag (so `... 4 --rerun-stale` keeps the defaults).
results=results
threads=1
if [[ $# -gt 0 && $1 != -* ]]; then results=$1; shift; fi
if [[ $# -gt 0 && $1 != -* ]]; then threads=$1; shift; fi
bin=${SWEEP_BIN:-${CARGO_TARGET_DIR:-$PWD/target}/release/sweep}
if ! command -v parallel >/dev/null; then
  echo "error: GNU parallel is not installed (Debian/Ubuntu: apt-get install parallel)" >&2
  exit 127
fi
if [[ ! -x $bin ]]; then
  echo "error: no sweep binary at $bin: run \`cargo build --release -p sweep\` or set SWEEP_BIN" >&2
  exit 127
fi
hosts=()
if [[ -n "${SSH_HOSTS:-}" ]]; then
  hosts=(--sshlogin "$SSH_HOSTS" --workdir "$PWD")
fi

status=0
# -q: each argument reaches sweep as given (spaces too). --termseq: a stopped parallel sends
# each shard one SIGTERM and 30 s to stop cleanly (cancel, write its summary) before SIGKILL;
# its default (TERM, +200 ms TERM, +100 ms TERM, +50 ms KILL) kills a large sweep's shard
# while it aggregates.
parallel -q --line-buffer --termseq TERM,30000,KILL,25 --tagstring 'shard {}' "${hosts[@]}" \
  "$bin" run "$sweep_file" --results "$results" --threads "$threads" --shard "{}/$shards" "$@" \
  ::: $(seq 1 "$shards") || status=$?
# The final aggregate takes the run flags that apply to it (--reference).
aggregate_flags=()
while [[ $# -gt 0 ]]; do
  case $1 in
    --reference) aggregate_flags+=("$1" "${2:-}"); shift $(( $# < 2 ? 1 : 2 )) ;;
    --reference=*) aggregate_flags+=("$1"); shift ;;
    *) shift ;;
  esac
done
"$bin" aggregate "$sweep_file" --results "$results" "${aggregate_flags[@]}"
exit "$status"
