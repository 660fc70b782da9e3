#!/usr/bin/env bash
# The thesis grid on the test towns in the junction towns, resumable across
# sessions and machines: seeds runs/suite with the summaries committed here,
# runs `supervisor suite` (only the unfinished experiments run), and copies
# every summary that lands back into summaries/ (commit them as they come).
#   bash docs/results/2026-12-23-junction-test-grid/resume.sh [SUITE ARGS] &
# (SUITE ARGS, e.g. --variations 3 --vary siphon, go to `supervisor suite`).
set -u
cd "$(dirname "$0")/../../.."
here=docs/results/2026-12-23-junction-test-grid
mkdir -p "$here/summaries" runs/suite
for f in "$here"/summaries/*.json; do
  [ -e "$f" ] || continue
  n=$(basename "$f" .json)
  mkdir -p "runs/suite/$n"
  [ -f "runs/suite/$n/summary.json" ] || cp "$f" "runs/suite/$n/summary.json"
done
"${QHEBB_BIN:-./target/release}"/supervisor suite --quiet "$@" > runs/suite.log 2>&1 &
suite=$!
while kill -0 $suite 2>/dev/null; do
  sleep 30
  for f in runs/suite/*/summary.json; do
    [ -e "$f" ] || continue
    n=$(basename "$(dirname "$f")")
    cmp -s "$f" "$here/summaries/$n.json" || cp "$f" "$here/summaries/$n.json"
  done
  for f in suite.md suite.json suite-completed.png; do
    [ -f "runs/suite/$f" ] && cp "runs/suite/$f" "$here/$f"
  done
done
