"""A validation round's table from its summaries: per summary (the files
or folders named on the command line, in order) the trained frames,
take-overs, the completed validation segments of each kind of town
(`urban:`, `rural:`, and the canonical test towns' kinds `town2:`,
`town7:`), of all, and of the first eight validation towns the rounds
before "Recovery starts" ran on (docs/protocol.md), the mean mu_delta over
the towns (the tie-break of "The output coding again"), the steering
jumps per 100 frame-to-frame steps over all validation frames (reported
beside the rules, not in them), and the deadline misses.
  python3 docs/results/validation-table.py DIR_OR_SUMMARY.json...
"""
import glob, json, os, sys

FIRST = {f"urban:{i}" for i in range(101, 105)} | {f"rural:{i}" for i in range(201, 205)}
KINDS = ["urban", "rural", "town2", "town7"]


def summaries(args):
    for a in args:
        yield from sorted(glob.glob(os.path.join(a, "*.json"))) if os.path.isdir(a) else [a]


def of(c):
    return f"{c[0]} of {c[1]}" if c[1] else "-"


rows = []
for f in summaries(sys.argv[1:]):
    d = json.load(open(f))
    t = {x["town"]: (x["completed"], x["segments"]) for x in d["towns"]}
    part = lambda keep: tuple(map(sum, zip(*[v for k, v in t.items() if keep(k)]))) or (0, 0)
    kinds = [part(lambda k, p=p: k.split(":")[0] == p) for p in KINDS]
    everything, first = part(lambda k: True), part(lambda k: k in FIRST)
    mu = sum(x["mu_delta"] for x in d["towns"]) / len(d["towns"])
    # jumps_per_100 is per town over its steps (frames less one per segment).
    steps = [(x.get("jumps_per_100"), x["frames"] - x["segments"]) for x in d["towns"]]
    jumps = sum(j * n for j, n in steps if j is not None) / max(1, sum(n for j, n in steps if j is not None))
    misses = d["train_misses"] + sum(x.get("misses", 0) for x in d["towns"])
    label = os.path.basename(os.path.dirname(os.path.dirname(f))) + "/" + d["name"]
    cells = [label, d["trained_frames"], d["takeovers"], *map(of, kinds), of(everything), of(first), f"{mu:.4f}", f"{jumps:.3f}", misses]
    rows.append("| " + " | ".join(map(str, cells)) + " |")
print("| summary | trained frames | take-overs | urban | rural | town2's kind | town7's kind | all | first eight towns | mean mu_delta (m) | jumps/100 | deadline misses |")
print("|---|---|---|---|---|---|---|---|---|---|---|---|")
print("\n".join(rows))
