#!/usr/bin/env python3
"""How far GIST features move between frames, against the spacing of the
feature channels, and how well single features tell a turn from a straight
(thesis 4.2.1, figure 4.2), on `supervisor record` recordings.

    python3 features.py runs/offline/rec-town1/recording.mcap [...]
"""
import json, sys
import numpy as np
sys.path.insert(0, str(__import__("pathlib").Path(__file__).resolve().parents[4] / "examples" / "python"))
from read_run import gist_of  # noqa: E402
from mcap.reader import make_reader  # noqa: E402

LO, HI, K_IN = 0.0, 0.14, 7  # config/feature-range.toml, K_in
SPACING = (HI - LO) / (K_IN - 2)  # distance between channel centres

for path in sys.argv[1:]:
    feats, steer, segs = [], [], []
    pending = {}
    with open(path, "rb") as f:
        for schema, channel, message in make_reader(f).iter_messages():
            t = message.log_time
            if channel.topic == "/vision/gist":
                pending.setdefault(t, {})["g"] = gist_of(channel.message_encoding, message.data)
            elif channel.topic == "/autopilot/steering":
                d = json.loads(message.data)
                pending.setdefault(t, {})["a"] = d["autopilot"]
            elif channel.topic == "/vehicle/state":
                pending.setdefault(t, {})["s"] = json.loads(message.data).get("segment")
    for t in sorted(pending):
        p = pending[t]
        if "g" in p and p.get("a") is not None:
            feats.append(p["g"]); steer.append(p["a"]); segs.append(p.get("s"))
    x, a = np.array(feats), np.array(steer)
    same = np.array([segs[i] == segs[i + 1] for i in range(len(segs) - 1)])
    step = np.abs(np.diff(x, axis=0))[same]
    print(f"{path}: {len(x)} frames, channel spacing {SPACING:.4f}")
    print(f"  frame-to-frame change per feature (10 Hz): median {np.median(step):.5f}, p90 {np.percentile(step, 90):.5f} "
          f"= {np.median(step) / SPACING:.3f} and {np.percentile(step, 90) / SPACING:.3f} channel spacings")
    print(f"  feature values: p1 {np.percentile(x, 1):.4f}, p50 {np.median(x):.4f}, p99 {np.percentile(x, 99):.4f}")
    turn, straight = np.abs(a) > 0.05, np.abs(a) <= 0.05
    if turn.sum() > 10 and straight.sum() > 10:
        d = np.abs(x[turn].mean(0) - x[straight].mean(0)) / np.sqrt(0.5 * (x[turn].var(0) + x[straight].var(0)) + 1e-12)
        left, right = a > 0.05, a < -0.05
        dl = np.abs(x[left].mean(0) - x[right].mean(0)) / np.sqrt(0.5 * (x[left].var(0) + x[right].var(0)) + 1e-12) if left.sum() > 10 and right.sum() > 10 else None
        print(f"  turn ({turn.sum()}) against straight ({straight.sum()}): d' per feature median {np.median(d):.2f}, "
              f"max {d.max():.2f}, features with d' > 1: {(d > 1).sum()} of {d.size}")
        if dl is not None:
            print(f"  left ({left.sum()}) against right ({right.sum()}): d' median {np.median(dl):.2f}, max {dl.max():.2f}, "
                  f"features with d' > 1: {(dl > 1).sum()} of {dl.size}")
