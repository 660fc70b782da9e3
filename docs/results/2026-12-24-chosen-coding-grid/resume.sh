#!/usr/bin/env bash
# The thesis grid on the test towns with the output coding chosen on the
# validation towns (config/experiments/siphon-chosen.toml: K 9 over
# [-0.5, 0.5], kappa 16) for every method; resumable across sessions and
# machines: seeds runs/suite-chosen with the summaries committed here (and
# the chosen siphon's own run, docs/results/2026-12-23-junction-chosen-test/),
# runs `supervisor suite` (only the unfinished experiments run), and copies
# every summary that lands back into summaries/ (commit them as they come).
#   QHEBB_BIN=runs/bin bash docs/results/2026-12-24-chosen-coding-grid/resume.sh [SUITE ARGS] &
set -u
. "$(dirname "$0")/../suite-follow.sh"
cd "$(dirname "$0")/../../.."
here=docs/results/2026-12-24-chosen-coding-grid
out=runs/suite-chosen
mkdir -p "$here/summaries" "$out"
seed_runs "$out" "$here"/summaries/*.json docs/results/2026-12-23-junction-chosen-test/summaries/*.json
"${QHEBB_BIN:-./target/release}"/supervisor suite --quiet --config config/experiments/siphon-chosen.toml --out "$out" "$@" > "$out.log" 2>&1 &
follow_suite $! "$out" "$here"
