"""The parts of the sim and perception services that need no world: the rates, the
options, and the wait for fresh frames."""

from __future__ import annotations

import argparse
import threading
import time

import numpy as np
import pytest

from toolcog.errors import ConfigError
from toolcog.messages.sensors import RgbdFrame
from toolcog_services.node import Rejected
from toolcog_services.perception.service import LatestFrames
from toolcog_services.sim.__main__ import camera_rates, camera_size
from toolcog_services.sim.service import SimRates


def test_rates_are_checked_and_a_camera_may_have_its_own() -> None:
    rates = SimRates(camera_hz=0.5, camera_rates={"table": 2.0})
    assert (rates.camera_rate("table"), rates.camera_rate("rack")) == (2.0, 0.5)
    with pytest.raises(ConfigError, match="camera rate of rack"):
        SimRates(camera_rates={"rack": -1.0})
    with pytest.raises(ConfigError, match="step_hz"):
        SimRates(step_hz=float("nan"))


def test_the_options_read_sizes_and_per_camera_rates() -> None:
    assert camera_size("640x480") == (640, 480)
    assert camera_rates("table=1, rack=0.2") == {"table": 1.0, "rack": 0.2}
    assert camera_rates("") == {}
    for bad in ("640", "8x8", "axb"):
        with pytest.raises(argparse.ArgumentTypeError):
            camera_size(bad)
    for bad in ("table", "=1", "table=fast"):
        with pytest.raises(argparse.ArgumentTypeError):
            camera_rates(bad)


def _frame(camera: str, seq: int) -> RgbdFrame:
    return RgbdFrame(
        camera=camera, stamp_s=0.1 * seq, seq=seq, rgb=np.zeros((2, 2, 3), np.uint8),
        depth=np.ones((2, 2), np.float32), K=np.eye(3), T_world_camera=np.eye(4),
    )  # fmt: skip


def test_a_query_waits_for_frames_newer_than_itself() -> None:
    latest = LatestFrames()
    latest.put(_frame("table", 0))
    latest.put(_frame("rack", 0))
    since = time.monotonic()
    later = threading.Timer(
        0.1, lambda: (latest.put(_frame("table", 1)), latest.put(_frame("rack", 1)))
    )
    later.start()
    frames = latest.after(["table", "rack"], since, timeout_s=5.0)
    assert [(f.camera, f.seq) for f in frames] == [("table", 1), ("rack", 1)]
    with pytest.raises(Rejected, match=r"camera\(s\) rack-low came within 0.05 s"):
        latest.after(["table", "rack-low"], time.monotonic() - 10.0, timeout_s=0.05)
