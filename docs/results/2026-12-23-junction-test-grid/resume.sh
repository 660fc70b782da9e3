#!/usr/bin/env bash
# The thesis grid on the test towns in the junction towns, resumable across
# sessions and machines: seeds runs/suite with the summaries committed here,
# runs `supervisor suite` (only the unfinished experiments run), and copies
# every summary that lands back into summaries/ (commit them as they come).
#   bash docs/results/2026-12-23-junction-test-grid/resume.sh [SUITE ARGS] &
# (SUITE ARGS, e.g. --variations 3 --vary siphon, go to `supervisor suite`).
set -u
. "$(dirname "$0")/../suite-follow.sh"
cd "$(dirname "$0")/../../.."
here=docs/results/2026-12-23-junction-test-grid
mkdir -p "$here/summaries" runs/suite
seed_runs "runs/suite" "$here"/summaries/*.json
"${QHEBB_BIN:-./target/release}"/supervisor suite --quiet "$@" > runs/suite.log 2>&1 &
follow_suite $! runs/suite "$here"
