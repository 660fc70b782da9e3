#!/usr/bin/env bash
# The next round's validation runs (docs/protocol.md, "Next round: labels
# of recoveries"): noisy N(0, 0.251²) on the three mixed training sets,
# chosen coding, the eight validation towns. Resumable (only unfinished
# experiments run; the summaries committed here seed the run folder);
# copies each summary and the suite's tables here as they land.
#   bash docs/results/2026-12-24-street-validation-noisy/run.sh &
set -u
. "$(dirname "$0")/../suite-follow.sh"
cd "$(dirname "$0")/../../.."
here=docs/results/2026-12-24-street-validation-noisy
out=runs/street-validation-noisy
mkdir -p "$here/summaries" "$out"
seed_runs "$out" "$here"/summaries/*.json
"${QHEBB_BIN:-${CARGO_TARGET_DIR:-target}/release}"/supervisor suite --quiet --split validation \
  --config config/experiments/siphon-chosen.toml --methods "noisy N(0,0.251^2)" \
  --sets "(town4,4xtown1),(town1,town4,town1),(4xtown1,town4,town1)" --out "$out" "$@" > "$out.log" 2>&1 &
follow_suite $! "$out" "$here"
