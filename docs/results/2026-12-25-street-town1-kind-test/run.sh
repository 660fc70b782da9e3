#!/usr/bin/env bash
# The test run of the round "the towns of town1's kind before town4"
# (docs/protocol.md): its winner, siphon 0.05/0.15 with q 5
# (../2026-12-25-street-validation-town1-kind/chosen.toml) on
# 4xtown1,town1:601,town1:602,town4,town1, on the six test towns, once, over
# 3 variations, in runs/street-town1-kind-test (suite-follow.sh's
# test_run: two streams on two cores, then the suite's tables).
# Resumable (finished experiments are kept; the summaries committed in
# summaries/ seed the run folder); copies summaries and tables here as
# they land.
#   bash docs/results/2026-12-25-street-town1-kind-test/run.sh &
set -u
. "$(dirname "$0")/../suite-follow.sh"
cd "$(dirname "$0")/../../.."
test_run runs/street-town1-kind-test docs/results/2026-12-25-street-town1-kind-test \
  docs/results/2026-12-25-street-validation-town1-kind/chosen.toml "siphon 0.05/0.15" "(4xtown1,town1:601,town1:602,town4,town1)"
