#!/usr/bin/env python3
"""How the test failures happen and how far each model steers, against the
labels it was trained on. Reads the report.json of run folders (per frame:
`applied`, `autopilot` (the auto-pilot's command from the car's state),
`trained`), e.g. runs/street-mixed-test/*/ or runs/street-grid/*/.

    python3 docs/results/2026-12-24-street-mixed-test/understeer.py runs/street-mixed-test/*/
"""
import json
import statistics
import sys
from pathlib import Path


def quantile(v, p):
    return v[min(len(v) - 1, int(len(v) * p))] if v else float("nan")


def main(dirs):
    for d in dirs:
        path = Path(d) / "report.json"
        if not path.exists():
            continue
        r = json.loads(path.read_text())
        labels = sorted(abs(x["autopilot"]) for t in r["train"]["towns"] for s in t["segments"] for x in s["samples"] if x["trained"])
        train_ap = sorted(abs(x["autopilot"]) for t in r["train"]["towns"] for s in t["segments"] for x in s["samples"])
        test = sorted(abs(x["applied"]) for t in r["test"]["towns"] for s in t["drive"]["segments"] for x in s["samples"])
        fails, under, gains = [], 0, []
        for t in r["test"]["towns"]:
            for s in t["drive"]["segments"]:
                sm = s["samples"]
                if s["outcome"] == "completed":
                    turn = [x for x in sm if abs(x["autopilot"]) > 0.1]
                    den = sum(x["autopilot"] ** 2 for x in turn)
                    if den > 0:
                        gains.append(sum(x["applied"] * x["autopilot"] for x in turn) / den)
                    continue
                last = sm[-20:]
                # Positive: steered further into the turn than the auto-pilot asks.
                e = sum((x["applied"] - x["autopilot"]) * (1 if x["autopilot"] >= 0 else -1) for x in last) / len(last)
                under += e < 0
                mx, ask = max(abs(x["applied"]) for x in sm), max(abs(x["autopilot"]) for x in sm)
                fails.append(f"{t['drive']['town']}#{s['segment']} {s['outcome']}: {e:+.2f}, max {mx:.2f} (ask {ask:.2f})")
        print(f"{path.parent.name}: trained {len(labels)}, label max {quantile(labels, 1):.2f}, train auto-pilot p99 {quantile(train_ap, .99):.2f} max {quantile(train_ap, 1):.2f}; "
              f"test steering max {quantile(test, 1):.3f}; turn gain (completed) {statistics.median(gains) if gains else float('nan'):.2f}; failed {len(fails)}, under-steer {under}")
        for f in fails:
            print(f"    {f}")


if __name__ == "__main__":
    main(sys.argv[1:])
