#!/usr/bin/env bash
# Runs one sweep as N shards with GNU parallel, on this machine or over ssh on several
# machines that share the results folder (e.g. over NFS), then aggregates.
#
#   scripts/parallel-sweep.sh sweeps/paper-table3.toml 4 [results] [threads-per-shard] [run flags...]
#   # e.g. after the sweep file or the model changed: ... 4 results 1 --rerun-stale
#   # several machines (the binary and the folders at the same paths on each):
#   SSH_HOSTS=node1,node2 scripts/parallel-sweep.sh sweeps/paper-table3.toml 8 /shared/results 4
#
# The recipe is the one line:
#   parallel --line-buffer sweep run SWEEP --results DIR --threads T --shard {}/N ::: $(seq 1 N)
# Rerunning the same command resumes: finished realizations are skipped. Checked locally with
# GNU parallel 20221122 (the same summary.csv as a one-process run); the ssh path is untested.
set -euo pipefail

sweep_file=${1:?usage: scripts/parallel-sweep.sh SWEEP.toml N [RESULTS_DIR] [THREADS_PER_SHARD] [RUN FLAGS...]}
shards=${2:?give the number of shards N}
results=${3:-results}
threads=${4:-1}
shift $(( $# < 4 ? $# : 4 ))
bin=${SWEEP_BIN:-$PWD/target/release/sweep}
hosts=()
if [[ -n "${SSH_HOSTS:-}" ]]; then
  hosts=(--sshlogin "$SSH_HOSTS" --workdir "$PWD")
fi

status=0
parallel --line-buffer --tagstring 'shard {}' "${hosts[@]}" \
  "$bin" run "$sweep_file" --results "$results" --threads "$threads" --shard "{}/$shards" "$@" \
  ::: $(seq 1 "$shards") || status=$?
"$bin" aggregate "$sweep_file" --results "$results"
exit "$status"
