#!/usr/bin/env bash
# The recovery-starts round (docs/protocol.md, "Recovery starts"): siphon
# 0.05/0.15 on 4xtown1,town4,town1, the chosen coding, on the sixteen
# validation towns: the mark (config/experiments/siphon-chosen.toml) and
# the starts-*.toml candidates here, each in its own run folder
# runs/street-validation-recovery-NAME, one after the other. Give names
# to run only some (two streams on two cores: `run.sh mark &` and
# `run.sh starts-1.0m-6deg starts-1.2m-10deg &`). Resumable (only
# unfinished experiments run; the summaries committed in NAME/summaries/
# seed the run folder); copies each summary and the suite's tables into
# NAME/ as they land.
#   bash docs/results/2026-12-25-street-validation-recovery/run.sh &
set -u
. "$(dirname "$0")/../suite-follow.sh"
cd "$(dirname "$0")/../../.."
here=docs/results/2026-12-25-street-validation-recovery
names=("$@")
[ $# -gt 0 ] || names=(mark starts-1.0m-6deg starts-1.2m-10deg)
for n in "${names[@]}"; do
  config=$here/$n.toml
  [ "$n" = mark ] && config=config/experiments/siphon-chosen.toml
  validation_candidate runs/street-validation-recovery-$n "$here/$n" "$config" "siphon 0.05/0.15" "(4xtown1,town4,town1)"
done
