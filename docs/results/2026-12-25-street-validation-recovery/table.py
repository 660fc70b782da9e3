"""The recovery-starts round's table (README.md here) from the summaries
in NAME/summaries/: per candidate the trained frames, take-overs, the
completed validation segments of the urban and rural towns (of 80 each),
of all sixteen (of 160) and of the first eight towns the earlier rounds
ran on (of 80)."""
import json, glob, os
base = os.path.dirname(os.path.abspath(__file__))
first = {f"urban:{i}" for i in range(101, 105)} | {f"rural:{i}" for i in range(201, 205)}
print("| candidate | trained frames | take-overs | urban (of 80) | rural (of 80) | all (of 160) | first eight towns (of 80) | deadline misses |")
print("|---|---|---|---|---|---|---|---|")
for name in ["mark", "starts-1.0m-6deg", "starts-1.2m-10deg"]:
    for f in sorted(glob.glob(f"{base}/{name}/summaries/*.json")):
        d = json.load(open(f))
        t = {x["town"]: x["completed"] for x in d["towns"]}
        urban = sum(c for k, c in t.items() if k.startswith("urban"))
        rural = sum(c for k, c in t.items() if k.startswith("rural"))
        misses = d["train_misses"] + sum(x.get("misses", 0) for x in d["towns"])
        print(f"| {name} | {d['trained_frames']} | {d['takeovers']} | {urban} | {rural} | {urban + rural} | {sum(c for k, c in t.items() if k in first)} | {misses} |")
