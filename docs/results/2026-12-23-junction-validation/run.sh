#!/usr/bin/env bash
# The validation runs of the junction-town round, in order; resumable: a
# finished run (summary.json) is skipped. Only one runs at a time.
cd "$(dirname "$0")/../.."
exec 9>runs/val-new/.queue.lock
flock 9
for c in val-k9r03k16 val-thesis val-k9r05k16 val-k15r1k8 $(cat runs/val-new/extra.txt 2>/dev/null); do
  [ -f runs/val-new/$c/summary.json ] && continue
  ./target/release/supervisor run --config runs/val-new/$c.toml --out runs/val-new/$c --force > runs/val-new/$c.log 2>&1
done
