"""Camera frames through Zenoh: 640x480 RGBD ``RgbdFrame`` messages at a configured rate.

One rendered frame (a SAPIEN capture of the Sec. 4.6 world's camera at 640x480, cached as
a .npz after the first run) is published at each rate for N seconds, every copy with its
own ``seq`` and a wall-clock ``stamp_s``, by a publisher process through a Zenoh router
(this process) to a subscriber process that decodes and checks each message. Printed per
rate: frames sent and received, lost frames (by seq), frames/s, MB/s, and the latency from
the stamp to the subscriber's decoded copy (encode + transport + decode), median / p95 /
max. ``--load`` runs each rate also beside a busy process that spins one core.

Runs:
    python benchmarks/zenoh_frames.py                       # 5, 10, 30 Hz, 5 s each
    python benchmarks/zenoh_frames.py --rates 10 --seconds 20 --load both
    python benchmarks/zenoh_frames.py --connect tcp/127.0.0.1:17447  # through a running stack
    python benchmarks/zenoh_frames.py subscribe --connect tcp/127.0.0.1:17447 \\
        --key toolcog/default/sim/camera/head --seconds 10   # any key, e.g. the stack's sim

Against a key it did not publish itself, the subscriber counts lost frames from the gaps
in each camera's ``seq`` and reports the latency only with ``--wall-stamps`` (the sim
service stamps the simulation clock, not the wall clock).
"""

from __future__ import annotations

import argparse
import json
import os
import signal
import socket
import statistics
import subprocess
import sys
import tempfile
import threading
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from toolcog.messages import Keys, MessageError, decode, encode
from toolcog.messages.sensors import RgbdFrame

ROOT = Path(__file__).resolve().parent.parent
SCRIPT = Path(__file__).resolve()
WIDTH, HEIGHT = 640, 480
NAMESPACE = "bench"


# -- the frame ------------------------------------------------------------------------------
def default_frame_file(camera: str) -> Path:
    return Path(tempfile.gettempdir()) / "toolcog-bench" / f"rgbd_{WIDTH}x{HEIGHT}_{camera}.npz"


def render_frame(camera: str, path: Path) -> Path:
    """Render ``camera`` of the default world at WIDTH x HEIGHT once into ``path`` (.npz)."""
    from dataclasses import replace

    from toolcog.layout import WorldLayout
    from toolcog.sim.world import World, default_cameras

    layout = WorldLayout()
    specs = {spec.name: spec for spec in default_cameras(layout)}
    if camera not in specs:
        raise SystemExit(f"no camera {camera!r}; cameras: {', '.join(specs)}")
    spec = replace(specs[camera], width=WIDTH, height=HEIGHT)
    started = time.perf_counter()
    world = World(layout, cameras=(spec,))
    built = time.perf_counter()
    world.capture(camera)  # the first capture compiles the shaders
    shot = time.perf_counter()
    frame = world.capture(camera)
    print(
        f"rendered {camera} at {WIDTH}x{HEIGHT}: world {built - started:.1f} s, first capture "
        f"{shot - built:.2f} s, next {time.perf_counter() - shot:.3f} s"
    )
    path.parent.mkdir(parents=True, exist_ok=True)
    np.savez(
        path,
        rgb=frame.rgb,
        depth=frame.depth,
        K=frame.K,
        T_world_camera=frame.T_world_camera.as_matrix(),
    )
    return path


def load_frame(path: Path, camera: str) -> RgbdFrame:
    data = np.load(path)
    return RgbdFrame(
        camera=camera,
        stamp_s=0.0,
        seq=0,
        rgb=data["rgb"],
        depth=data["depth"],
        K=data["K"],
        T_world_camera=data["T_world_camera"],
    )


# -- the processes ----------------------------------------------------------------------------
def publish(args: argparse.Namespace) -> int:
    """Publish the frame at ``args.rate`` for ``args.seconds``; print what was sent (JSON)."""
    from toolcog_services.zenoh_bus import ZenohBus

    frame = load_frame(Path(args.frame), args.camera)
    from toolcog_services.runtime import credentials

    bus = ZenohBus.connect([args.connect], credentials(args))
    period = 1.0 / args.rate
    count = round(args.rate * args.seconds)
    encode_ms: list[float] = []
    late = 0
    start = time.monotonic() + 0.2
    for seq in range(count):
        due = start + seq * period
        wait = due - time.monotonic()
        if wait > 0:
            time.sleep(wait)
        else:
            late += wait < -period  # more than one period behind
        began = time.perf_counter()
        payload = encode(frame.model_copy(update={"seq": seq, "stamp_s": time.time()}))
        encode_ms.append((time.perf_counter() - began) * 1e3)
        bus.publish(args.key, payload)
    elapsed = time.monotonic() - start
    bus.close()
    print(
        json.dumps(
            {
                "sent": count,
                "elapsed_s": elapsed,
                "late": late,
                "bytes": len(payload),
                "encode_ms": statistics.median(encode_ms),
            }
        ),
        flush=True,
    )
    return 0


@dataclass
class Received:
    """What the subscriber got: per frame (camera, seq, stamp, receipt time, size)."""

    cameras: list[str] = field(default_factory=list)
    seqs: list[int] = field(default_factory=list)
    stamps: list[float] = field(default_factory=list)
    received: list[float] = field(default_factory=list)
    sizes: list[int] = field(default_factory=list)
    decode_ms: list[float] = field(default_factory=list)
    bad: int = 0
    lock: threading.Lock = field(default_factory=threading.Lock)

    def on_frame(self, key: str, payload: bytes) -> None:
        began = time.perf_counter()
        try:
            frame = decode(payload, RgbdFrame)
        except MessageError:
            with self.lock:
                self.bad += 1
            return
        now = time.time()
        spent = (time.perf_counter() - began) * 1e3
        with self.lock:
            self.cameras.append(frame.camera)
            self.seqs.append(frame.seq)
            self.stamps.append(frame.stamp_s)
            self.received.append(now)
            self.sizes.append(len(payload))
            self.decode_ms.append(spent)

    def summary(self, wall_stamps: bool) -> dict[str, object]:
        with self.lock:
            n = len(self.seqs)
            span = self.received[-1] - self.received[0] if n >= 2 else 0.0
            gaps = 0
            for camera in set(self.cameras):
                seqs = sorted(
                    {s for c, s in zip(self.cameras, self.seqs, strict=True) if c == camera}
                )
                gaps += seqs[-1] - seqs[0] + 1 - len(seqs)
            latency = (
                [(r - s) * 1e3 for r, s in zip(self.received, self.stamps, strict=True)]
                if wall_stamps
                else []
            )
            return {
                "received": n,
                "unique": len(set(zip(self.cameras, self.seqs, strict=True))),
                "bad": self.bad,
                "seq_gaps": gaps,
                "fps": (n - 1) / span if span > 0 else 0.0,
                "mb_s": (sum(self.sizes[1:]) / 1e6) / span if span > 0 else 0.0,
                "bytes": statistics.median(self.sizes) if n else 0,
                "latency_ms": _percentiles(latency),
                "decode_ms": statistics.median(self.decode_ms) if n else 0.0,
                "cameras": sorted(set(self.cameras)),
            }


def _percentiles(values: list[float]) -> dict[str, float] | None:
    if not values:
        return None
    return {
        "median": float(np.median(values)),
        "p95": float(np.percentile(values, 95)),
        "max": float(np.max(values)),
    }


def subscribe(args: argparse.Namespace) -> int:
    """Count frames on ``args.key`` until stdin says stop (``--until-stdin``) or for
    ``args.seconds``; print the summary (JSON, or a table)."""
    from toolcog_services.runtime import credentials, endpoints
    from toolcog_services.zenoh_bus import ZenohBus

    bus = ZenohBus.connect(endpoints(args), credentials(args))
    got = Received()
    bus.subscribe(args.key, got.on_frame)
    print("ready", flush=True)
    if args.until_stdin:
        sys.stdin.readline()
    else:
        time.sleep(args.seconds)
    bus.close()
    summary = got.summary(args.wall_stamps)
    if args.json:
        print(json.dumps(summary), flush=True)
    else:
        print(f"{args.key}: {args.seconds:.0f} s")
        print(table([("-", "-", summary, None)]))
    return 0


def busy(_: argparse.Namespace) -> int:
    """Spin one core until terminated."""
    x = 1.0
    while True:
        x = x * 1.0000001 % 1e6


# -- the run ------------------------------------------------------------------------------
def free_port() -> int:
    with socket.socket() as sock:
        sock.bind(("127.0.0.1", 0))
        return int(sock.getsockname()[1])


def child(*arguments: str, stdin: int | None = None) -> subprocess.Popen[str]:
    env = dict(
        os.environ, PYTHONPATH=os.pathsep.join([str(ROOT), os.environ.get("PYTHONPATH", "")])
    )
    return subprocess.Popen(
        [sys.executable, str(SCRIPT), *arguments],
        stdin=stdin,
        stdout=subprocess.PIPE,
        text=True,
        env=env,
        cwd=ROOT,
    )


def one_rate(
    access: list[str], key: str, frame: Path, camera: str, rate: float, seconds: float
) -> tuple[dict, dict]:
    """Publisher and subscriber processes for one rate: (sent, received) summaries.
    ``access``: their ``--connect`` (and ``--credentials``) options."""
    sub = child(
        "subscribe", *access, "--key", key, "--until-stdin", "--wall-stamps", "--json",
        stdin=subprocess.PIPE,
    )  # fmt: skip
    assert sub.stdout is not None and sub.stdin is not None
    if sub.stdout.readline().strip() != "ready":
        raise SystemExit("the subscriber did not start")
    time.sleep(0.5)  # the subscription reaches the router
    pub = child(
        "publish", *access, "--key", key, "--frame", str(frame), "--camera", camera,
        "--rate", str(rate), "--seconds", str(seconds),
    )  # fmt: skip
    out, _ = pub.communicate(timeout=seconds * 4 + 60)
    if pub.returncode != 0:
        raise SystemExit(f"the publisher failed ({pub.returncode})")
    time.sleep(1.0)  # the last frames arrive
    sub.stdin.write("stop\n")
    sub.stdin.flush()
    received, _ = sub.communicate(timeout=60)
    return json.loads(out.strip().splitlines()[-1]), json.loads(received.strip().splitlines()[-1])


def table(rows: list[tuple[str, str, dict, dict | None]]) -> str:
    head = (
        f"{'rate Hz':>7} {'load':>5} {'sent':>5} {'recv':>5} {'lost':>5} {'bad':>4} "
        f"{'pub fps':>8} {'recv fps':>8} {'MB/s':>6} {'lat med':>8} {'p95':>7} {'max':>7}  [ms]"
    )
    lines = [head]
    for rate, load, got, sent in rows:
        lost = sent["sent"] - got["unique"] if sent else got["seq_gaps"]
        pub_fps = (sent["sent"] - 1) / sent["elapsed_s"] if sent and sent["elapsed_s"] > 0 else None
        lat = got["latency_ms"]
        lat_text = (
            f"{lat['median']:>8.1f} {lat['p95']:>7.1f} {lat['max']:>7.1f}"
            if lat
            else f"{'n/a':>8} {'':>7} {'':>7}"
        )
        lines.append(
            f"{rate:>7} {load:>5} {sent['sent'] if sent else '-':>5} {got['received']:>5} "
            f"{lost:>5} {got['bad']:>4} {'-' if pub_fps is None else f'{pub_fps:.1f}':>8} "
            f"{got['fps']:>8.1f} {got['mb_s']:>6.1f} {lat_text}"
        )
    return "\n".join(lines)


def run(args: argparse.Namespace) -> int:
    from toolcog_services.zenoh_bus import open_session, router_config

    frame = Path(args.frame) if args.frame else default_frame_file(args.camera)
    if not frame.is_file():
        render_frame(args.camera, frame)
    sample = load_frame(frame, args.camera)
    began = time.perf_counter()
    payload = encode(sample)
    encode_ms = (time.perf_counter() - began) * 1e3
    began = time.perf_counter()
    decode(payload, RgbdFrame)
    decode_ms = (time.perf_counter() - began) * 1e3
    if args.connect:
        endpoint, router, where = args.connect, None, "the running router"
    else:
        endpoint = f"tcp/127.0.0.1:{free_port()}"
        router = open_session(router_config([endpoint]), f"router on {endpoint}")
        where = "a router in this process"
    access = ["--connect", endpoint] + (
        ["--credentials", args.credentials] if args.credentials else []
    )
    key = Keys(NAMESPACE).sim_camera(args.camera)
    loads = {"off": [False], "on": [True], "both": [False, True]}[args.load]
    print(
        f"RgbdFrame {WIDTH}x{HEIGHT} ({args.camera} camera, rendered once: {frame}): "
        f"{len(payload) / 1e6:.3f} MB per message; in-process encode {encode_ms:.1f} ms, "
        f"decode {decode_ms:.1f} ms"
    )
    print(
        f"through {where} on {endpoint}, publisher and subscriber in their own processes, "
        f"{args.seconds:g} s per rate; {os.cpu_count()} CPU cores"
    )
    rows = []
    try:
        for loaded in loads:
            spinner = child("busy") if loaded else None
            try:
                for rate in args.rates:
                    sent, got = one_rate(access, key, frame, args.camera, rate, args.seconds)
                    rows.append((f"{rate:g}", "busy" if loaded else "idle", got, sent))
            finally:
                if spinner is not None:
                    spinner.send_signal(signal.SIGTERM)
                    spinner.wait(timeout=10)
    finally:
        if router is not None:
            router.close()
    print(table(rows))
    print(
        "lost: sent minus distinct seqs received; latency: wall-clock stamp at the publisher "
        "(before encoding) to the decoded copy in the subscriber"
    )
    return 0


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--rates", type=float, nargs="+", default=[5.0, 10.0, 30.0])
    parser.add_argument("--seconds", type=float, default=5.0, help="per rate [s]")
    parser.add_argument("--camera", default="head", help="which camera of the world to render")
    parser.add_argument("--frame", help="a .npz frame (rgb, depth, K, T_world_camera) to send")
    parser.add_argument(
        "--load", choices=("off", "on", "both"), default="off", help="beside a busy process"
    )
    parser.add_argument(
        "--connect", help="a running stack's router (its services load the machine meanwhile)"
    )
    parser.add_argument("--credentials", help="that stack's credentials file, if it authenticates")
    parser.set_defaults(work=run)
    sub = parser.add_subparsers(dest="role")
    pub = sub.add_parser("publish", help="(internal) the publisher process")
    pub.add_argument("--connect", required=True)
    pub.add_argument("--credentials")
    pub.add_argument("--key", required=True)
    pub.add_argument("--frame", required=True)
    pub.add_argument("--camera", default="head")
    pub.add_argument("--rate", type=float, required=True)
    pub.add_argument("--seconds", type=float, required=True)
    pub.set_defaults(work=publish)
    rec = sub.add_parser("subscribe", help="count the frames on any key (e.g. the stack's sim)")
    rec.add_argument(
        "--connect",
        action="append",
        help="router endpoint(s) (default: $TOOLCOG_CONNECT, else the stack's)",
    )
    rec.add_argument("--credentials", help="the stack's credentials file, if it authenticates")
    rec.add_argument("--key", default=Keys().sim_camera("head"), help="key expression")
    rec.add_argument("--seconds", type=float, default=10.0)
    rec.add_argument("--until-stdin", action="store_true", help="(internal) stop on a stdin line")
    rec.add_argument("--wall-stamps", action="store_true", help="stamps are wall-clock times")
    rec.add_argument("--json", action="store_true")
    rec.set_defaults(work=subscribe)
    spin = sub.add_parser("busy", help="(internal) spin one core")
    spin.set_defaults(work=busy)
    args = parser.parse_args(argv)
    return int(args.work(args))


if __name__ == "__main__":
    sys.exit(main())
