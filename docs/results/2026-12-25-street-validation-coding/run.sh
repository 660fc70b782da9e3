#!/usr/bin/env bash
# The output-coding round (docs/protocol.md, "The output coding again"):
# siphon 0.05/0.15 on 4xtown1,town4,town1 on the 24 validation towns: the
# mark (config/experiments/siphon-chosen.toml, K 9 over [-0.5, 0.5]) and
# the k*.toml candidates here, each in its own run folder
# runs/street-validation-coding-NAME, one after the other. Give names to
# run only some (two streams on two cores: `run.sh mark k13-0.5 &` and
# `run.sh k9-0.3 k13-0.3 &`). Resumable (only unfinished experiments run;
# the summaries committed in NAME/summaries/ seed the run folder); copies
# each summary and the suite's tables into NAME/ as they land.
#   bash docs/results/2026-12-25-street-validation-coding/run.sh &
set -u
. "$(dirname "$0")/../suite-follow.sh"
cd "$(dirname "$0")/../../.."
here=docs/results/2026-12-25-street-validation-coding
names=("$@")
[ $# -gt 0 ] || names=(mark k9-0.3 k13-0.5 k13-0.3)
for n in "${names[@]}"; do
  config=$here/$n.toml
  [ "$n" = mark ] && config=config/experiments/siphon-chosen.toml
  validation_candidate runs/street-validation-coding-$n "$here/$n" "$config" "siphon 0.05/0.15" "(4xtown1,town4,town1)"
done
