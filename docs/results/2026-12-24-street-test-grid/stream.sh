#!/usr/bin/env bash
# One more stream of the grid beside resume.sh (which copies the summaries
# into summaries/ as they land): runs the given task indices in turn with
# `supervisor suite --task`, each skipped when it has finished or another
# process runs it. `supervisor suite --config config/experiments/siphon-chosen.toml
# --out runs/street-grid --status` lists the indices' rows in order.
#   bash docs/results/2026-12-24-street-test-grid/stream.sh 38 37 36 &
set -u
cd "$(dirname "$0")/../../.."
out=runs/street-grid
mkdir -p "$out"
for t in "$@"; do
  "${QHEBB_BIN:-${CARGO_TARGET_DIR:-target}/release}"/supervisor suite --quiet --config config/experiments/siphon-chosen.toml --out "$out" --task "$t" >> "$out.stream-$1.log" 2>&1 || true
done
