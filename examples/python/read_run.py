#!/usr/bin/env python3
"""Read what qhebb-drive writes, with pip packages only (numpy, mcap).

    pip install numpy mcap
    learner-proc export RUN_DIR/model.qhebb --npy EXPORT_DIR
    python3 examples/python/read_run.py RUN_DIR EXPORT_DIR RECORDING

RUN_DIR is one experiment's folder (`supervisor run --out RUN_DIR`; by
default runs/NAME): its summary.json is the run's result. EXPORT_DIR holds
the model's linkage matrix (linkage.npy) and what its axes mean
(coding.json). RECORDING is a drive recorded with `supervisor record --out
REC_DIR`: the folder, or its recording.mcap (docs/outputs.md).

Prints one `key value` line per figure, so that a script (or the test
`python_reads_a_run`) can compare them with what the Rust tools say.
"""

import base64
import json
import sys
from collections import Counter
from pathlib import Path

import numpy as np
from mcap.reader import make_reader


def varint(data, pos):
    value, shift = 0, 0
    while True:
        b = data[pos]
        pos += 1
        value |= (b & 0x7F) << shift
        if b < 0x80:
            return value, pos
        shift += 7


def gist_of(encoding, data):
    """The features of a /vision/gist message: protobuf qhebb.Gist (field 2,
    packed little-endian floats), or the JSON form of older recordings."""
    if encoding != "protobuf":
        return np.asarray(json.loads(data)["gist"], dtype=np.float32)
    pos = 0
    while pos < len(data):
        key, pos = varint(data, pos)
        field, wire = key >> 3, key & 7
        if wire == 0:
            _, pos = varint(data, pos)
        elif wire == 2:
            n, pos = varint(data, pos)
            if field == 2:
                return np.frombuffer(data[pos:pos + n], dtype="<f4")
            pos += n
        else:
            raise ValueError(f"unexpected wire type {wire} in qhebb.Gist")
    return np.zeros(0, dtype=np.float32)


def main(run_dir: Path, export_dir: Path, recording: Path) -> None:
    summary = json.loads((run_dir / "summary.json").read_text())
    print("run", summary["name"])
    print("strategy", summary["strategy"])
    print("trained_frames", summary["trained_frames"])
    completed = sum(row["completed"] for row in summary["towns"])
    print("completed_segments", completed)

    coding = json.loads((export_dir / "coding.json").read_text())
    linkage = np.load(export_dir / "linkage.npy")
    assert list(linkage.shape) == coding["shape"], (linkage.shape, coding["shape"])
    params = coding["params"]
    print("linkage_shape", "x".join(str(d) for d in linkage.shape))
    print("linkage_nonzeros", int(np.count_nonzero(linkage > 0)))
    print("frames_trained", coding["frames_trained"])
    # Column f * k_in + c is channel c of feature f: the weight per feature.
    per_feature = linkage.reshape(params["k_out"], params["features"], params["k_in"]).sum(axis=(0, 2))
    print("features_used", int(np.count_nonzero(per_feature)))

    topics = Counter()
    first_gist = None
    first_png = None
    first_time = None
    if recording.is_dir():
        recording = recording / "recording.mcap"
    with open(recording, "rb") as f:
        for _schema, channel, message in make_reader(f).iter_messages():
            topics[channel.topic] += 1
            if first_time is None:
                first_time = message.log_time
            if channel.topic == "/vision/gist" and first_gist is None:
                first_gist = gist_of(channel.message_encoding, message.data)
            if channel.topic == "/camera/image" and first_png is None:
                first_png = base64.b64decode(json.loads(message.data)["data"])
    for topic, n in sorted(topics.items()):
        print("messages", topic, n)
    if first_time is not None:
        print("first_log_time_s", first_time // 1_000_000_000)
    if first_gist is not None:
        print("gist_length", first_gist.size)
    if first_png is not None:
        print("first_frame_png", "yes" if first_png.startswith(b"\x89PNG") else "no")


if __name__ == "__main__":
    if len(sys.argv) != 4:
        sys.exit(__doc__)
    main(Path(sys.argv[1]), Path(sys.argv[2]), Path(sys.argv[3]))
