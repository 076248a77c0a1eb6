# Sourced (not run) by domains.sh, analysis-cost.sh and bench.sh from the repository root:
# `source scripts/sweep-bin.sh NAME` leaves in BIN the sweep binary they run.
# Without BIN it builds the release binary and takes $CARGO_TARGET_DIR/release/sweep
# (target/release/sweep when CARGO_TARGET_DIR is unset), as parallel-sweep.sh and
# slurm-sweep.sh do; a relative BIN or CARGO_TARGET_DIR is taken from the repository root.
# A BIN without a slash is looked up on PATH. With no executable there it stops the script
# with a one-line error naming NAME and exit status 127.
if [[ -z ${BIN:-} ]]; then
  cargo build --release -p sweep >&2
  BIN=${CARGO_TARGET_DIR:-target}/release/sweep
fi
if ! command -v -- "$BIN" >/dev/null; then
  echo "$1: no sweep binary at $BIN (run \`cargo build --release -p sweep\` or set BIN)" >&2
  exit 127
fi
