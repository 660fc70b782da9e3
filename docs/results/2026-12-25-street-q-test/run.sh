#!/usr/bin/env bash
# The test run of the exponent round's winner (docs/protocol.md, "The
# exponent q"): siphon 0.05/0.15 on 4xtown1,town4,town1 with q 5 (../2026-12-25-street-validation-q/q5.toml) on the
# six test towns, once, over 3 variations, in runs/street-q-test: two
# streams on two cores (tasks 0 and 2, task 1), then the suite's tables.
# Resumable (finished experiments are kept; the summaries committed in
# summaries/ seed the run folder); copies summaries and tables here as
# they land.
#   bash docs/results/2026-12-25-street-q-test/run.sh &
set -u
. "$(dirname "$0")/../suite-follow.sh"
cd "$(dirname "$0")/../../.."
here=docs/results/2026-12-25-street-q-test
out=runs/street-q-test
config=docs/results/2026-12-25-street-validation-q/q5.toml
bin="${QHEBB_BIN:-${CARGO_TARGET_DIR:-target}/release}"
mkdir -p "$here/summaries" "$out"
seed_runs "$out" "$here"/summaries/*.json
suite() { "$bin"/supervisor suite --quiet --config "$config" --methods "siphon 0.05/0.15" --sets "(4xtown1,town4,town1)" --variations 3 --out "$out" "$@"; }
(suite --task 0 > "$out.task-0.log" 2>&1; suite --task 2 > "$out.task-2.log" 2>&1) &
a=$!
suite --task 1 > "$out.task-1.log" 2>&1 &
b=$!
follow_suite $a "$out" "$here" &
wait $b
wait $a
suite --status > "$out.status.log" 2>&1
wait; for f in suite.md suite.json suite-completed.png; do [ -f "$out/$f" ] && cp "$out/$f" "$here/$f"; done
for f in "$out"/*/summary.json; do cp "$f" "$here/summaries/$(basename "$(dirname "$f")").json"; done
