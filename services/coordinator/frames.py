"""What the coordinator keeps of the stack's streams: the latest frame per camera (for the
report's snapshots) and, for the recording, every joint state and a thinned run of frames."""

from __future__ import annotations

import threading
from dataclasses import dataclass, field

import numpy as np

from toolcog.messages import MessageError, decode
from toolcog.messages.sensors import RgbdFrame
from toolcog.messages.sim import JointStates


@dataclass
class JointTrack:
    """Joint states received, in order: sim time [s], joint names, positions (n,)."""

    names: tuple[str, ...] = ()
    times: list[float] = field(default_factory=list)
    positions: list[np.ndarray] = field(default_factory=list)


class StreamKeeper:
    """Fed by the bus's callbacks (any thread); read by the coordinator.

    Args:
        every_s: keep a frame of a camera for the recording at most this often [s, sim time].
        max_frames: frames kept for the recording in all (the oldest go first).
    """

    def __init__(self, every_s: float = 0.5, max_frames: int = 400) -> None:
        self.every_s, self.max_frames = every_s, max_frames
        self._lock = threading.Lock()
        self.latest: dict[str, RgbdFrame] = {}
        self.kept: list[RgbdFrame] = []
        self.joints = JointTrack()
        self.lost_frames = 0  # gaps in a camera's sequence numbers
        self.unreadable = 0

    def on_frame(self, _key: str, payload: bytes) -> None:
        try:
            frame = decode(payload, RgbdFrame)
        except MessageError:
            self.unreadable += 1
            return
        with self._lock:
            last = self.latest.get(frame.camera)
            if last is not None and frame.seq > last.seq + 1:
                self.lost_frames += frame.seq - last.seq - 1
            self.latest[frame.camera] = frame
            previous = [f.stamp_s for f in self.kept if f.camera == frame.camera]
            if not previous or frame.stamp_s - previous[-1] >= self.every_s:
                self.kept.append(frame)
                if len(self.kept) > self.max_frames:
                    self.kept.pop(0)

    def on_joints(self, _key: str, payload: bytes) -> None:
        try:
            state = decode(payload, JointStates)
        except MessageError:
            self.unreadable += 1
            return
        with self._lock:
            self.joints.names = tuple(state.names)
            self.joints.times.append(state.stamp_s)
            self.joints.positions.append(np.asarray(state.position, dtype=float))

    def frames(self) -> list[RgbdFrame]:
        """The frames kept for the recording, in arrival order."""
        with self._lock:
            return list(self.kept)

    def joint_track(self) -> JointTrack:
        """A copy of the joint states received."""
        with self._lock:
            j = self.joints
            return JointTrack(j.names, list(j.times), list(j.positions))

    def clear(self) -> None:
        """Forget the frames and joint states kept (a new task starts)."""
        with self._lock:
            self.kept.clear()
            self.joints = JointTrack()

    def pictures(self, cameras: tuple[str, ...]) -> dict[str, np.ndarray]:
        """The latest RGB picture of each of ``cameras`` received so far."""
        with self._lock:
            return {c: self.latest[c].rgb for c in cameras if c in self.latest}
