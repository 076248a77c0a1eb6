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
# Rerunning the same command resumes: finished realizations are skipped. Checked with GNU
# parallel 20221122 (the same summary.csv as a one-process run), locally and with SSH_HOSTS
# through a stand-in ssh that runs each shard on this machine (PARALLEL_SSH; the test in
# crates/sweep/tests/scripts.rs): the shards' arguments and working folder, not a network.
#
# SIGTERM or SIGINT (Ctrl-C) to the script: it sends parallel one SIGTERM, which gives each
# running shard one SIGTERM and 30 s to stop cleanly (see --termseq below), then aggregates
# what finished, and exits 128 + the signal's number.
#
# Exit status: 0 every shard finished, and so did the final aggregate; else the highest exit
# code of the shards that ended (1: some realizations failed, each has an error.json; 2: bad
# sweep file or flags, or stale results without --rerun-stale; 130: a shard was interrupted
# on its own; 128 + n: one was killed by signal n), not parallel's count of failed shards;
# 143 (130) the script got SIGTERM (SIGINT), whatever the shards' codes; 255 parallel itself
# failed, or was stopped by a signal sent to it alone (it logs none of the shards it stops, so
# their codes are unknown); 127 parallel or the binary is missing; the final aggregate's code
# when it fails. After a stop, run the same command again to resume.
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

# Each shard's exit code, from parallel's job log (parallel's own exit status is the number
# of shards that failed).
joblog=$(mktemp "${TMPDIR:-/tmp}/parallel-sweep.XXXXXX")
trap 'rm -f "$joblog"' EXIT
# A SIGTERM or SIGINT to the script is passed on to parallel as SIGTERM (parallel runs in the
# background, so that the trap runs at once; a script's background child may ignore SIGINT), and
# sets the script's exit status.
signal=0
pid=
stop() {
  signal=$1
  echo "parallel-sweep.sh: stopping (signal $1): the shards get SIGTERM and 30 s to stop cleanly" >&2
  [[ -z $pid ]] || kill -TERM "$pid" 2>/dev/null || true
}
trap 'stop 15' TERM
trap 'stop 2' INT
# -q: each argument reaches sweep as given (spaces too). --termseq: a stopped parallel sends
# each shard one SIGTERM and 30 s to stop cleanly (cancel, write its summary) before SIGKILL;
# its default (TERM, +200 ms TERM, +100 ms TERM, +50 ms KILL) kills a large sweep's shard
# while it aggregates.
parallel -q --line-buffer --joblog "$joblog" --termseq TERM,30000,KILL,25 --tagstring 'shard {}' "${hosts[@]}" \
  "$bin" run "$sweep_file" --results "$results" --threads "$threads" --shard "{}/$shards" "$@" \
  ::: $(seq 1 "$shards") &
pid=$!
# A trapped signal ends `wait` early: wait again until parallel has ended, then once more for
# its exit status (bash keeps it).
while wait "$pid" 2>/dev/null; [[ $? -gt 128 ]] && kill -0 "$pid" 2>/dev/null; do :; done
parallel_status=0
wait "$pid" 2>/dev/null || parallel_status=$?
# The highest exit code among the shards that ended (Exitval, or 128 + Signal), 0 when none
# failed; parallel's own when it failed without a failing shard (255: its error, or stopped).
status=$(awk -F'\t' 'NR > 1 { c = ($8 > 0) ? 128 + $8 : $7; if (c > m) m = c } END { print m + 0 }' "$joblog")
if [[ $status -eq 0 && $parallel_status -ne 0 ]]; then status=$parallel_status; fi
if [[ $signal -ne 0 ]]; then status=$((128 + signal)); fi
# The final aggregate takes the run flags that apply to it (--reference).
aggregate_flags=()
while [[ $# -gt 0 ]]; do
  case $1 in
    --reference) aggregate_flags+=("$1" "${2:-}"); shift $(( $# < 2 ? 1 : 2 )) ;;
    --reference=*) aggregate_flags+=("$1"); shift ;;
    *) shift ;;
  esac
done
aggregate_status=0
"$bin" aggregate "$sweep_file" --results "$results" "${aggregate_flags[@]}" || aggregate_status=$?
if [[ $aggregate_status -ne 0 ]]; then
  # Every shard ended well, yet the aggregate here failed: over ssh, most likely the shards
  # wrote their results somewhere this machine does not see.
  if [[ -n "${SSH_HOSTS:-}" && $status -eq 0 && $signal -eq 0 ]]; then
    echo "parallel-sweep.sh: every shard exited 0, yet the final aggregate failed: with SSH_HOSTS, each host" \
      "must write into the results folder '$results' (from '$PWD') at the same path, on a shared file system" >&2
  fi
  exit "$aggregate_status"
fi
logged=$(( $(wc -l < "$joblog") - 1 ))
if [[ $signal -ne 0 ]]; then
  echo "parallel-sweep.sh: stopped by signal $signal: finished results are kept; run the same command again to resume" >&2
elif [[ $logged -lt $shards ]]; then
  echo "parallel-sweep.sh: parallel ended (exit $parallel_status) with $logged of $shards shard(s) logged" \
    "(stopped by a signal?): finished results are kept; run the same command again to resume" >&2
fi
exit "$status"
