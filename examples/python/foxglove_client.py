"""Subscribes to a live run's camera over Foxglove's WebSocket protocol
(subprotocol foxglove.sdk.v1, what the Foxglove app speaks to the SDK) and prints what the first
camera message holds. Used by tests/tests/foxglove_streams_a_live_run.rs.

    python3 foxglove_client.py ws://127.0.0.1:8765
"""

import json
import struct
import sys
import time

from websockets.sync.client import connect

SUBPROTOCOL = "foxglove.sdk.v1"
MESSAGE_DATA = 0x01


def first_camera_message(url: str, timeout_s: float = 60.0) -> None:
    deadline = time.monotonic() + timeout_s
    while True:
        try:
            ws = connect(url, subprotocols=[SUBPROTOCOL], max_size=None, open_timeout=5)
            break
        except OSError:
            if time.monotonic() > deadline:
                raise
            time.sleep(0.2)
    with ws:
        channels = {}
        subscribed = None
        while time.monotonic() < deadline:
            msg = ws.recv(timeout=max(0.1, deadline - time.monotonic()))
            if isinstance(msg, str):
                op = json.loads(msg)
                if op.get("op") == "serverInfo":
                    print("server", op.get("name"))
                if op.get("op") == "advertise":
                    for c in op["channels"]:
                        channels[c["id"]] = c
                        print("channel", c["topic"], c["schemaName"], c["encoding"])
                    camera = [c for c in channels.values() if c["topic"] == "/camera/image"]
                    if camera and subscribed is None:
                        subscribed = camera[0]
                        ws.send(json.dumps({"op": "subscribe", "subscriptions": [{"id": 1, "channelId": subscribed["id"]}]}))
                continue
            if msg[0] != MESSAGE_DATA or subscribed is None:
                continue
            sub_id, log_time = struct.unpack_from("<IQ", msg, 1)
            payload = msg[13:]
            print("camera_message", sub_id, len(payload), subscribed["schemaName"], log_time // 1_000_000_000)
            return
    raise SystemExit("no camera message before the deadline")


if __name__ == "__main__":
    first_camera_message(sys.argv[1])
