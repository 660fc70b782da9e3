#!/usr/bin/env bash
# Luck over 3 variations for every siphon row of the street test grid
# (docs/results/2026-12-24-street-test-grid/), chosen coding: variation 0
# is the grid's row (seeded from its summaries, and from the two siphon
# folders that already ran their 4 x town1 variations), variations 1 and
# 2 run here. Resumable (only unfinished experiments run; the summaries
# committed here seed the run folder); copies each summary and the
# suite's tables here as they land.
#   bash docs/results/2026-12-25-street-luck/run.sh &
set -u
. "$(dirname "$0")/../suite-follow.sh"
. "$(dirname "$0")/suite.sh"
cd "$(dirname "$0")/../../.."
here=docs/results/2026-12-25-street-luck
out=$luck_out
mkdir -p "$here/summaries" "$out"
seed_runs "$out" "$here"/summaries/*.json docs/results/2026-12-24-street-test-grid/summaries/siphon*.json \
  docs/results/2026-12-24-street-chosen-test/summaries/*.json docs/results/2026-12-24-street-s015-test/summaries/*.json
luck_suite "$@" > "$out.log" 2>&1 &
follow_suite $! "$out" "$here"
