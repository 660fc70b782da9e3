#!/usr/bin/env bash
# The test run of the exponent round's winner (docs/protocol.md, "The
# exponent q"): siphon 0.05/0.15 on 4xtown1,town4,town1 with q 5 (../2026-12-25-street-validation-q/q5.toml) on the
# six test towns, once, over 3 variations, in runs/street-q-test: two
# streams on two cores (tasks 0 and 2, task 1), then the suite's tables.
# Resumable (finished experiments are kept; the summaries committed in
# summaries/ seed the run folder); copies summaries and tables here as
# they land.
#   bash docs/results/2026-12-25-street-q-test/run.sh &
set -u
. "$(dirname "$0")/../suite-follow.sh"
cd "$(dirname "$0")/../../.."
test_run runs/street-q-test docs/results/2026-12-25-street-q-test \
  docs/results/2026-12-25-street-validation-q/q5.toml "siphon 0.05/0.15" "(4xtown1,town4,town1)"
