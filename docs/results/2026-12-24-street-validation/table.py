#!/usr/bin/env python3
"""Prints the validation table of this folder's summaries (configs/*.summary.json)."""
import json, pathlib, sys
here = pathlib.Path(__file__).parent / "configs"
rows = []
for p in sorted(here.glob("*.summary.json")):
    s = json.loads(p.read_text())
    towns = s["towns"]
    done = sum(t["completed"] for t in towns)
    n = sum(t["segments"] for t in towns)
    urban = sum(t["completed"] for t in towns if t["town"].startswith("urban"))
    rural = sum(t["completed"] for t in towns if t["town"].startswith("rural"))
    rows.append((p.name[: -len(".summary.json")], s["training_set"], s["train_frames"], s["trained_frames"], s["takeovers"], urban, rural, done, n,
                 " ".join(f'{t["completed"]}' for t in towns)))
print("| config | training set | frames driven | trained | take-overs | urban (of 40) | rural (of 40) | all | per town |")
print("|---|---|---|---|---|---|---|---|---|")
for r in rows:
    print(f"| {r[0]} | {r[1]} | {r[2]} | {r[3]} | {r[4]} | {r[5]} | {r[6]} | {r[7]}/{r[8]} | {r[9]} |")
