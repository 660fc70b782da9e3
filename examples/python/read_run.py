#!/usr/bin/env python3
"""Read what qhebb-drive writes, with pip packages only (numpy, mcap and
the official protobuf decoder for MCAP, mcap-protobuf-support).

    pip install numpy mcap mcap-protobuf-support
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

import json
import sys
from collections import Counter
from pathlib import Path

import numpy as np
from mcap.reader import make_reader
from mcap_protobuf.decoder import DecoderFactory

# The channels in protobuf: decoded from the descriptors the file carries.
PROTOBUF_TOPICS = ["/vision/gist", "/camera/image", "/camera/calibration", "/scene"]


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

    if recording.is_dir():
        recording = recording / "recording.mcap"
    topics = Counter()
    first_time = None
    with open(recording, "rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        for _schema, channel, message in reader.iter_messages():
            topics[channel.topic] += 1
            if first_time is None or message.log_time < first_time:
                first_time = message.log_time
        first = {}
        trail_points = 0
        for _schema, channel, _message, decoded in reader.iter_decoded_messages(topics=PROTOBUF_TOPICS):
            first.setdefault(channel.topic, decoded)
            if channel.topic == "/scene":
                for entity in decoded.entities:
                    if entity.id == "trail":
                        trail_points = max(trail_points, len(entity.lines[0].points))
    for topic, n in sorted(topics.items()):
        print("messages", topic, n)
    if first_time is not None:
        print("first_log_time_s", first_time // 1_000_000_000)
    if "/vision/gist" in first:
        print("gist_length", len(first["/vision/gist"].gist))
    if "/camera/image" in first:
        image = first["/camera/image"]
        print("first_frame_png", "yes" if image.format == "png" and image.data.startswith(b"\x89PNG") else "no")
    if "/camera/calibration" in first:
        calibration = first["/camera/calibration"]
        print("camera", f"{calibration.width}x{calibration.height}", "fx", f"{calibration.K[0]:.1f}")
    if "/scene" in first:
        print("town_entities", " ".join(e.id for e in first["/scene"].entities))
        print("longest_trail", trail_points)

if __name__ == "__main__":
    if len(sys.argv) != 4:
        sys.exit(__doc__)
    main(Path(sys.argv[1]), Path(sys.argv[2]), Path(sys.argv[3]))
