#!/usr/bin/env bash
# Runs one sweep as a Slurm job array: task K of N runs shard K/N of the plan, all tasks
# writing into one shared results folder (they never write the same realization file; the
# shared sweep.toml and manifest.json are written atomically with identical bytes).
#
#   cargo build --release -p sweep
#   sbatch --array=1-8 scripts/slurm-sweep.sh sweeps/paper-table3.toml [results] [run flags...]
#   # e.g. after the sweep file or the model changed: ... results --rerun-stale
#   # when every task has finished (or as a dependent job):
#   ./target/release/sweep aggregate sweeps/paper-table3.toml --results results
#
# The binary is $CARGO_TARGET_DIR/release/sweep (./target/release/sweep when that is unset), or
# SWEEP_BIN=/path/to/sweep (sbatch passes the environment on).
# Task ids must run from 1 to N (--array=1-N); N is the array's size. A task that is killed
# (time limit, preemption) loses only its running realizations: Slurm's SIGTERM stops it as a
# Ctrl-C does (its summary is written, exit 130). Resubmit the same array (or just the failed
# task ids) and it resumes. Exit code 1 of a task: some of its realizations failed (see
# realizations/<id>/error.json); 2: bad sweep file or flags, or stale results of its shard
# (the sweep file or the model changed) without --rerun-stale.
#SBATCH --job-name=sweep
#SBATCH --cpus-per-task=8
#SBATCH --time=24:00:00
#SBATCH --output=sweep-%A_%a.log
set -euo pipefail

sweep_file=${1:?usage: sbatch --array=1-N scripts/slurm-sweep.sh SWEEP.toml [RESULTS_DIR] [RUN FLAGS...]}
shift
# RESULTS_DIR is optional and ends at the first flag (`... SWEEP.toml --rerun-stale` keeps it).
results=results
if [[ $# -gt 0 && $1 != -* ]]; then results=$1; shift; fi
: "${SLURM_ARRAY_TASK_ID:?run this with sbatch --array=1-N}"
: "${SLURM_ARRAY_TASK_COUNT:?run this with sbatch --array=1-N}"
if [[ "${SLURM_ARRAY_TASK_MIN:-1}" != 1 || "${SLURM_ARRAY_TASK_MAX:-$SLURM_ARRAY_TASK_COUNT}" != "$SLURM_ARRAY_TASK_COUNT" ]]; then
  echo "error: use --array=1-N (task ids 1..N without gaps); got ${SLURM_ARRAY_TASK_MIN:-?}-${SLURM_ARRAY_TASK_MAX:-?}" >&2
  exit 2
fi

bin=${SWEEP_BIN:-${CARGO_TARGET_DIR:-./target}/release/sweep}
if [[ ! -x $bin ]]; then
  echo "error: no sweep binary at $bin: run \`cargo build --release -p sweep\` or set SWEEP_BIN" >&2
  exit 127
fi
exec "$bin" run "$sweep_file" \
  --results "$results" \
  --shard "${SLURM_ARRAY_TASK_ID}/${SLURM_ARRAY_TASK_COUNT}" \
  --threads "${SLURM_CPUS_PER_TASK:-1}" \
  "$@"
