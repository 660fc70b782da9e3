#!/usr/bin/env bash
# Luck over 3 variations for the best row of each family beside siphon
# (the street test grid's row with the most completed test segments, ties
# by fewer trained frames; README.md names them and says why): variation
# 0 is the grid's row (seeded from its summary), variations 1 and 2 run
# here, one row after another, each in its own run folder
# runs/street-luck-best/SLUG and results folder best/SLUG/. Resumable.
#   bash docs/results/2026-12-25-street-luck/best.sh &
set -u
. "$(dirname "$0")/../suite-follow.sh"
cd "$(dirname "$0")/../../.."
here=docs/results/2026-12-25-street-luck/best
grid=docs/results/2026-12-24-street-test-grid/summaries
# slug | method label (as in suite.md) | training set
rows='autopilot-tau0.1_4xtown1|autopilot tau 0.1|4xtown1
guided-logistic_4xtown1|guided logistic|4xtown1
noisy-n0.251_town1|noisy N(0,0.251^2)|town1'
while IFS='|' read -r slug label set; do
  out=runs/street-luck-best/$slug
  mkdir -p "$here/$slug/summaries" "$out"
  seed_runs "$out" "$grid/$slug.json" "$here/$slug"/summaries/*.json
  "${QHEBB_BIN:-${CARGO_TARGET_DIR:-target}/release}"/supervisor suite --quiet \
    --config config/experiments/siphon-chosen.toml --methods "$label" --sets "$set" --variations 3 \
    --out "$out" > "$out.log" 2>&1 &
  follow_suite $! "$out" "$here/$slug"
done <<< "$rows"
