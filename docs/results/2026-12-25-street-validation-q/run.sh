#!/usr/bin/env bash
# The exponent round (docs/protocol.md, "The exponent q"): siphon
# 0.05/0.15 on 4xtown1,town4,town1 with the chosen coding on the 24
# validation towns, q 5 and q 9 (q5.toml, q9.toml here; the mark, q 7, is
# the output-coding round's), each in its own run folder
# runs/street-validation-q-NAME, one after the other. Give names to run
# only some (two streams on two cores: `run.sh q5 &` and `run.sh q9 &`).
# Resumable (only unfinished experiments run; the summaries committed in
# NAME/summaries/ seed the run folder); copies each summary and the
# suite's tables into NAME/ as they land.
#   bash docs/results/2026-12-25-street-validation-q/run.sh &
set -u
. "$(dirname "$0")/../suite-follow.sh"
cd "$(dirname "$0")/../../.."
here=docs/results/2026-12-25-street-validation-q
names=("$@")
[ $# -gt 0 ] || names=(q5 q9)
for n in "${names[@]}"; do
  validation_candidate runs/street-validation-q-$n "$here/$n" "$here/$n.toml" "siphon 0.05/0.15" "(4xtown1,town4,town1)"
done
