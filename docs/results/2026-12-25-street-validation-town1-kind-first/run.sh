#!/usr/bin/env bash
# The round "the towns of town1's kind before town4" (docs/protocol.md):
# the choice (../2026-12-25-street-validation-town1-kind/chosen.toml:
# siphon 0.05/0.15, q 5) trained on its set with two or four towns of
# town1's kind before town4, on the 24 validation towns (the mark, 4xtown1,town4,town1, is the exponent round's q 5), each
# in its own run folder runs/street-validation-town1-kind-first-NAME. Give names
# to run only some (two streams on two cores: `run.sh two &` and
# `run.sh four &`). Resumable (only unfinished experiments run; the
# summaries committed in NAME/summaries/ seed the run folder); copies each
# summary and the suite's tables into NAME/ as they land.
#   bash docs/results/2026-12-25-street-validation-town1-kind-first/run.sh &
set -u
. "$(dirname "$0")/../suite-follow.sh"
cd "$(dirname "$0")/../../.."
here=docs/results/2026-12-25-street-validation-town1-kind-first
names=("$@")
[ $# -gt 0 ] || names=(two four)
set_of() {
  case $1 in
    two) echo "(4xtown1,town1:601,town1:602,town4,town1)" ;;
    four) echo "(4xtown1,town1:601,town1:602,town1:603,town1:604,town4,town1)" ;;
  esac
}
for n in "${names[@]}"; do
  validation_candidate runs/street-validation-town1-kind-first-$n "$here/$n" docs/results/2026-12-25-street-validation-town1-kind/chosen.toml "siphon 0.05/0.15" "$(set_of "$n")"
done
