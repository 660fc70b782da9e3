#!/usr/bin/env bash
# One more stream beside run.sh (which copies the summaries here as they
# land): runs the given task indices of its suite (suite.sh) in turn with
# `supervisor suite --task`, each skipped when it has finished or another
# process runs it. `luck_suite --tasks` (after sourcing suite.sh) prints
# how many there are.
#   bash docs/results/2026-12-25-street-luck/stream.sh 53 52 51 &
set -u
. "$(dirname "$0")/suite.sh"
cd "$(dirname "$0")/../../.."
mkdir -p "$luck_out"
for t in "$@"; do
  luck_suite --task "$t" >> "$luck_out.stream-$1.log" 2>&1 || true
done
