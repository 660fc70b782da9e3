"""A validation round's table from its summaries: per summary (the files
or folders named on the command line, in order) the trained frames,
take-overs, the completed validation segments of the urban and rural
towns, of all, and of the first eight validation towns the rounds before
"Recovery starts" ran on (docs/protocol.md), and the deadline misses.
  python3 docs/results/validation-table.py DIR_OR_SUMMARY.json...
"""
import glob, json, os, sys

FIRST = {f"urban:{i}" for i in range(101, 105)} | {f"rural:{i}" for i in range(201, 205)}


def summaries(args):
    for a in args:
        yield from sorted(glob.glob(os.path.join(a, "*.json"))) if os.path.isdir(a) else [a]


rows = []
for f in summaries(sys.argv[1:]):
    d = json.load(open(f))
    t = {x["town"]: (x["completed"], x["segments"]) for x in d["towns"]}
    part = lambda keep: tuple(map(sum, zip(*[v for k, v in t.items() if keep(k)]))) or (0, 0)
    urban, rural, first = part(lambda k: k.startswith("urban")), part(lambda k: k.startswith("rural")), part(lambda k: k in FIRST)
    misses = d["train_misses"] + sum(x.get("misses", 0) for x in d["towns"])
    label = os.path.basename(os.path.dirname(os.path.dirname(f))) + "/" + d["name"]
    rows.append(f"| {label} | {d['trained_frames']} | {d['takeovers']} | {urban[0]} of {urban[1]} | {rural[0]} of {rural[1]} | {urban[0] + rural[0]} of {urban[1] + rural[1]} | {first[0]} of {first[1]} | {misses} |")
print("| summary | trained frames | take-overs | urban | rural | all | first eight towns | deadline misses |")
print("|---|---|---|---|---|---|---|---|")
print("\n".join(rows))
