#!/usr/bin/env bash
# One more stream beside run.sh (which copies the summaries here as they
# land): runs the given task indices of its suite in turn with `supervisor
# suite --task`, each skipped when it has finished or another process runs
# it. `--tasks` with run.sh's arguments prints how many there are.
#   bash docs/results/2026-12-25-street-luck/stream.sh 53 52 51 &
set -u
cd "$(dirname "$0")/../../.."
out=runs/street-luck
mkdir -p "$out"
for t in "$@"; do
  "${QHEBB_BIN:-${CARGO_TARGET_DIR:-target}/release}"/supervisor suite --quiet \
    --config config/experiments/siphon-chosen.toml --methods siphon,siphon-corrections --variations 3 \
    --out "$out" --task "$t" >> "$out.stream-$1.log" 2>&1 || true
done
