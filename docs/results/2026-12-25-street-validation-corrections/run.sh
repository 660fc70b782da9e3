#!/usr/bin/env bash
# The siphon-corrections round (docs/protocol.md, "Next round:
# siphon-corrections on the mixed sets"): siphon-corrections 0.01/0.15 and
# 0.05/0.15, chosen coding, on town4,4xtown1 and 4xtown1,town4,town1, on
# the sixteen validation towns: one suite of 4 experiments in
# runs/street-validation-corrections. With task indices it runs only
# those, in turn (two streams on two cores: `run.sh 0 1 &` and
# `run.sh 3 2 &`); without, the whole suite. Resumable (only unfinished
# experiments run; the summaries committed in summaries/ seed the run
# folder); copies each summary and the suite's tables here as they land.
#   bash docs/results/2026-12-25-street-validation-corrections/run.sh &
set -u
. "$(dirname "$0")/../suite-follow.sh"
cd "$(dirname "$0")/../../.."
here=docs/results/2026-12-25-street-validation-corrections
out=runs/street-validation-corrections
mkdir -p "$here/summaries" "$out"
seed_runs "$out" "$here"/summaries/*.json
suite() {
  "${QHEBB_BIN:-${CARGO_TARGET_DIR:-target}/release}"/supervisor suite --quiet --split validation \
    --config config/experiments/siphon-chosen.toml --methods siphon-corrections \
    --sets "(town4,4xtown1),(4xtown1,town4,town1)" --out "$out" "$@"
}
if [ $# -eq 0 ]; then
  suite > "$out.log" 2>&1 &
  follow_suite $! "$out" "$here"
fi
for t in "$@"; do
  suite --task "$t" >> "$out.task-$t.log" 2>&1 &
  follow_suite $! "$out" "$here"
done
