#!/usr/bin/env python3
"""Where the frozen model's steering jumps (a frame-to-frame change of the
applied steering above 0.1, `lab::metrics::JUMP`): in the segments it
completes and in those it fails. Reads the report.json of run folders (per
frame: `applied`; per segment: `outcome`), e.g. runs/street-q-test/*/.

    python3 docs/results/jumps.py runs/street-q-test/*/
"""
import json
import sys
from pathlib import Path

JUMP = 0.1


def main(dirs):
    print("| run | completed: jumps / steps (per 100) | segments with a jump | failed: jumps / steps (per 100) | segments with a jump | jump sizes |")
    print("|---|---|---|---|---|---|")
    for d in dirs:
        path = Path(d) / "report.json"
        if not path.exists():
            continue
        r = json.loads(path.read_text())
        # outcome -> [jumps, steps, segments with a jump]
        c = {"completed": [0, 0, 0], "failed": [0, 0, 0]}
        sizes = []
        for t in r["test"]["towns"]:
            for s in t["drive"]["segments"]:
                a = [x["applied"] for x in s["samples"]]
                big = [abs(b - p) for p, b in zip(a, a[1:]) if abs(b - p) > JUMP]
                k = c["completed" if s["outcome"] == "completed" else "failed"]
                k[0] += len(big)
                k[1] += max(0, len(a) - 1)
                k[2] += bool(big)
                sizes += big
        cell = lambda k: f"{k[0]} / {k[1]} ({100 * k[0] / k[1]:.3f})" if k[1] else "-"
        span = f"{min(sizes):.2f} to {max(sizes):.2f}" if sizes else "-"
        print(f"| {path.parent.parent.name}/{path.parent.name} | {cell(c['completed'])} | {c['completed'][2]} | {cell(c['failed'])} | {c['failed'][2]} | {span} |")


if __name__ == "__main__":
    main(sys.argv[1:])
