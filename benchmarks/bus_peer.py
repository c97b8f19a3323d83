"""A service for ``bus_latency.py``: counts the RGBD frames it receives over the bus.

Run by the supervisor (``python benchmarks/bus_peer.py``); it subscribes to FRAMES,
decodes and checks every frame, and answers STATS with what it counted (JSON).
"""

from __future__ import annotations

import json
import sys
import threading
import time

from toolcog.messages import Keys, MessageError, decode
from toolcog.messages.sensors import RgbdFrame
from toolcog_services.bus import Query
from toolcog_services.runtime import endpoints, service_arguments, stop_event

SERVICE = "bench"


def frames_key(keys: Keys) -> str:
    return f"{keys.root}/bench/frames"


def stats_key(keys: Keys) -> str:
    return f"{keys.root}/bench/stats"


class Counter:
    def __init__(self) -> None:
        self.lock = threading.Lock()
        self.reset()

    def reset(self) -> None:
        self.count = 0
        self.nbytes = 0
        self.bad = 0
        self.first_s: float | None = None
        self.last_s: float | None = None

    def on_frame(self, key: str, payload: bytes) -> None:
        now = time.monotonic()  # system-wide clock on Linux: comparable across processes
        try:
            decode(payload, RgbdFrame)
            ok = True
        except MessageError:
            ok = False
        with self.lock:
            self.count += ok
            self.bad += not ok
            self.nbytes += len(payload)
            self.first_s = self.first_s if self.first_s is not None else now
            self.last_s = now

    def on_stats(self, query: Query) -> None:
        with self.lock:
            stats = {
                "count": self.count,
                "nbytes": self.nbytes,
                "bad": self.bad,
                "first_s": self.first_s,
                "last_s": self.last_s,
            }
            if query.payload == b"reset":
                self.reset()
        query.reply(json.dumps(stats).encode())


def main() -> int:
    args = service_arguments("Benchmark peer: counts RGBD frames.").parse_args()
    stop = stop_event()
    from toolcog_services.zenoh_bus import ZenohBus

    keys = Keys(args.namespace)
    bus = ZenohBus.connect(endpoints(args))
    counter = Counter()
    bus.subscribe(frames_key(keys), counter.on_frame)
    bus.answer(stats_key(keys), counter.on_stats, complete=True)
    bus.declare_alive(keys.alive(SERVICE, args.instance))
    while not stop.wait(0.5):
        pass
    bus.close()
    return 0


if __name__ == "__main__":
    sys.exit(main())
