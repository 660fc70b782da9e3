#!/usr/bin/env bash
# The gamma round (docs/protocol.md, "Next round: how fast the model
# forgets"): siphon 0.05/0.15 on 4xtown1,town4,town1 with gamma 0.025 and
# 0.1 (gamma-G.toml here), the eight validation towns, one after the
# other, each in its own run folder runs/street-validation-gamma-G.
# Resumable (only unfinished experiments run; the summaries committed in
# gamma-G/summaries/ seed the run folder); copies each summary and the
# suite's tables into gamma-G/ as they land.
#   bash docs/results/2026-12-25-street-validation-gamma/run.sh &
set -u
. "$(dirname "$0")/../suite-follow.sh"
cd "$(dirname "$0")/../../.."
here=docs/results/2026-12-25-street-validation-gamma
for g in 0.025 0.1; do
  validation_candidate runs/street-validation-gamma-$g "$here/gamma-$g" "$here/gamma-$g.toml" "siphon 0.05/0.15" "(4xtown1,town4,town1)"
done
