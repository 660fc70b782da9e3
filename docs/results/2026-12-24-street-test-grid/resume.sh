#!/usr/bin/env bash
# The thesis grid on the test towns with the output coding chosen on the
# validation towns (config/experiments/siphon-chosen.toml: K 9 over
# [-0.5, 0.5], kappa 16) for every method, in the street towns; resumable across sessions and
# machines: seeds runs/street-grid with the summaries committed here (and
# the siphon rows run on their own: docs/results/2026-12-24-street-chosen-test/
# and 2026-12-24-street-s015-test/),
# runs `supervisor suite` (only the unfinished experiments run), and copies
# every summary that lands back into summaries/ (commit them as they come).
#   bash docs/results/2026-12-24-street-test-grid/resume.sh [SUITE ARGS] &
set -u
. "$(dirname "$0")/../suite-follow.sh"
cd "$(dirname "$0")/../../.."
here=docs/results/2026-12-24-street-test-grid
out=runs/street-grid
mkdir -p "$here/summaries" "$out"
seed_runs "$out" "$here"/summaries/*.json docs/results/2026-12-24-street-chosen-test/summaries/*.json docs/results/2026-12-24-street-s015-test/summaries/*.json
"${QHEBB_BIN:-${CARGO_TARGET_DIR:-target}/release}"/supervisor suite --quiet --config config/experiments/siphon-chosen.toml --out "$out" "$@" > "$out.log" 2>&1 &
follow_suite $! "$out" "$here"
