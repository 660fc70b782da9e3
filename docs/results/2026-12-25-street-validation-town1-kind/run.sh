#!/usr/bin/env bash
# The round "more towns of town1's kind in training" (docs/protocol.md):
# the choice (chosen.toml here: siphon 0.05/0.15, q 5) trained on its set
# extended by two or four towns of town1's kind, on the 24 validation
# towns (the mark, 4xtown1,town4,town1, is the exponent round's q 5), each
# in its own run folder runs/street-validation-town1-kind-NAME. Give names
# to run only some (two streams on two cores: `run.sh two &` and
# `run.sh four &`). Resumable (only unfinished experiments run; the
# summaries committed in NAME/summaries/ seed the run folder); copies each
# summary and the suite's tables into NAME/ as they land.
#   bash docs/results/2026-12-25-street-validation-town1-kind/run.sh &
set -u
. "$(dirname "$0")/../suite-follow.sh"
cd "$(dirname "$0")/../../.."
here=docs/results/2026-12-25-street-validation-town1-kind
names=("$@")
[ $# -gt 0 ] || names=(two four)
set_of() {
  case $1 in
    two) echo "(4xtown1,town4,town1,town1:601,town1:602)" ;;
    four) echo "(4xtown1,town4,town1,town1:601,town1:602,town1:603,town1:604)" ;;
  esac
}
for n in "${names[@]}"; do
  validation_candidate runs/street-validation-town1-kind-$n "$here/$n" "$here/chosen.toml" "siphon 0.05/0.15" "$(set_of "$n")"
done
