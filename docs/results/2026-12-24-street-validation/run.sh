#!/usr/bin/env bash
# The validation runs of the street-town round, resumable: a finished run
# (summary.json) is skipped, and each summary is copied into configs/ as it
# lands. Several runners may go at once: each run holds its own lock.
# Usage: bash docs/results/2026-12-24-street-validation/run.sh [config names...]
# (default: the four output codings, then the training sets).
set -u
here="$(cd "$(dirname "$0")" && pwd)"
cd "$here/../../.."
bin="${QHEBB_BIN:-${CARGO_TARGET_DIR:-target}/release}"
mkdir -p runs/val-street
list=("$@")
[ ${#list[@]} -gt 0 ] || list=(val-k9r05k16 val-thesis val-k9r03k16 val-k15r1k8 val-k9r05k16-4xtown1 val-k9r05k16-town4)
for c in "${list[@]}"; do
  (
    flock -n 9 || exit 0
    [ -f runs/val-street/$c/summary.json ] || "$bin/supervisor" run --config "$here/configs/$c.toml" --out runs/val-street/$c --force > runs/val-street/$c.log 2>&1
    [ -f runs/val-street/$c/summary.json ] && cp runs/val-street/$c/summary.json "$here/configs/$c.summary.json"
  ) 9>runs/val-street/$c.lock
done
