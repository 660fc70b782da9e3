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
cd "$(dirname "$0")/../../.."
here=docs/results/2026-12-24-street-test-grid
out=runs/street-grid
mkdir -p "$here/summaries" "$out"
for f in "$here"/summaries/*.json docs/results/2026-12-24-street-chosen-test/summaries/*.json docs/results/2026-12-24-street-s015-test/summaries/*.json; do
  [ -e "$f" ] || continue
  n=$(basename "$f" .json)
  mkdir -p "$out/$n"
  [ -f "$out/$n/summary.json" ] || cp "$f" "$out/$n/summary.json"
done
"${QHEBB_BIN:-${CARGO_TARGET_DIR:-target}/release}"/supervisor suite --quiet --config config/experiments/siphon-chosen.toml --out "$out" "$@" > "$out.log" 2>&1 &
suite=$!
while kill -0 $suite 2>/dev/null; do
  sleep 30
  for f in "$out"/*/summary.json; do
    [ -e "$f" ] || continue
    n=$(basename "$(dirname "$f")")
    cmp -s "$f" "$here/summaries/$n.json" || cp "$f" "$here/summaries/$n.json"
  done
  for f in suite.md suite.json suite-completed.png; do
    [ -f "$out/$f" ] && cp "$out/$f" "$here/$f"
  done
done
