"""Subscribes to a live run's camera and scene over Foxglove's WebSocket
protocol (subprotocol foxglove.sdk.v1, what the Foxglove app speaks to the
SDK), prints what the first camera message holds, and decodes the scene
(foxglove.SceneUpdate) with the descriptor the server advertised until it
has seen the town and the car's trail. Used by
tests/tests/foxglove_streams_a_live_run.rs.

    pip install websockets protobuf
    python3 foxglove_client.py ws://127.0.0.1:8765
"""

import base64
import json
import struct
import sys
import time

from google.protobuf import descriptor_pb2, descriptor_pool, message_factory
from websockets.sync.client import connect

SUBPROTOCOL = "foxglove.sdk.v1"
MESSAGE_DATA = 0x01


def message_class(channel):
    """The protobuf class of an advertised channel, built from its descriptor set."""
    files = list(descriptor_pb2.FileDescriptorSet.FromString(base64.b64decode(channel["schema"])).file)
    pool, added = descriptor_pool.DescriptorPool(), set()
    while files:  # each file after the files it imports
        f = files.pop(0)
        if set(f.dependency) <= added:
            pool.Add(f)
            added.add(f.name)
        elif not any(set(g.dependency) <= added for g in files):
            raise ValueError(f"{channel['schemaName']}: the descriptor set lacks an import of {f.name}")
        else:
            files.append(f)
    return message_factory.GetMessageClass(pool.FindMessageTypeByName(channel["schemaName"]))


def connect_when_up(url: str, deadline: float):
    while True:
        try:
            return connect(url, subprotocols=[SUBPROTOCOL], max_size=None, open_timeout=5)
        except OSError:
            if time.monotonic() > deadline:
                raise
            time.sleep(0.2)


def watch(url: str, timeout_s: float = 60.0) -> None:
    deadline = time.monotonic() + timeout_s
    with connect_when_up(url, deadline) as ws:
        channels = {}
        # subscription id -> (topic, channel)
        subscriptions = {}
        seen_camera, town, trail = False, None, 0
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
                    for topic in ["/camera/image", "/scene"]:
                        found = [c for c in channels.values() if c["topic"] == topic]
                        if found and topic not in {t for t, _ in subscriptions.values()}:
                            sub = len(subscriptions) + 1
                            subscriptions[sub] = (topic, found[0])
                            ws.send(json.dumps({"op": "subscribe", "subscriptions": [{"id": sub, "channelId": found[0]["id"]}]}))
                continue
            if msg[0] != MESSAGE_DATA:
                continue
            sub_id, log_time = struct.unpack_from("<IQ", msg, 1)
            if sub_id not in subscriptions:
                continue
            topic, channel = subscriptions[sub_id]
            payload = msg[13:]
            if topic == "/camera/image" and not seen_camera:
                print("camera_message", sub_id, len(payload), channel["schemaName"], log_time // 1_000_000_000)
                seen_camera = True
            if topic == "/scene":
                scene = message_class(channel).FromString(payload)
                ids = [e.id for e in scene.entities]
                if "town/roads" in ids and town is None:
                    roads = scene.entities[ids.index("town/roads")]
                    solids = scene.entities[ids.index("town/solids")]
                    town = (len(roads.lines), len(solids.cubes))
                    print("scene_town", "lines", town[0], "cubes", town[1])
                if "trail" in ids:
                    trail = max(trail, len(scene.entities[ids.index("trail")].lines[0].points))
                if "route" in ids and trail >= 10:
                    route = scene.entities[ids.index("route")]
                    print("scene_drive", "route_points", len(route.lines[0].points), "trail_points", trail)
            if seen_camera and town is not None and trail >= 10:
                return
    raise SystemExit(f"before the deadline: camera {seen_camera}, town {town}, trail of {trail} points")


if __name__ == "__main__":
    watch(sys.argv[1])
