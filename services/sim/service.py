"""The sim service: the SAPIEN world of a tool-use scene, stepped, watched and commanded.

Inputs (queryables):
- ``…/sim/scene``: a LoadScene builds the scene's world (replacing the loaded one; the
  old one is dropped first) and is answered with its SceneInfo; an empty payload is
  answered with the loaded scene's SceneInfo (an error when none is loaded).
- ``…/sim/truth``: empty or a TruthRequest; answered with Truth (tests and reports only).
- ``…/sim/robot/<op>``: the RobotIO operations, answered by the robot-io server
  (``toolcog_services.robot_io_remote``) over :class:`SceneRobotIO`.

Outputs: ``…/sim/joint_states`` (JointStates) and ``…/sim/camera/<name>`` (RgbdFrame, the
depth sensor's noise in the depth) at the rates of :class:`SimRates`, counted in
simulated seconds, while idle and during a command alike; and every camera's frame once
after each load and after each command that no other command follows within
``settle_s`` (so a frame from after the last motion always comes).

While no command runs, physics advances ``1 / step_hz`` simulated seconds every
``1 / step_hz`` wall-clock seconds (real time), the robot holding its drive targets and
its grip. One lock guards the world: the idle steps, the robot's operations (the server
takes it around each) and the captures.
"""

from __future__ import annotations

import contextlib
import ctypes
import gc
import math
import re
import threading
import time
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from toolcog.errors import ConfigError
from toolcog.kinematics.robot_config import load_robot_config
from toolcog.messages import encode
from toolcog.messages.sim import (
    CameraInfo,
    FixtureBox,
    JointStates,
    LoadScene,
    SceneInfo,
    Truth,
    TruthRequest,
    frame_message,
)
from toolcog.messages.tree import to_tree
from toolcog.perception.camera_frames import CameraFrame
from toolcog.perception.regions import rack_camera_names
from toolcog.sim.object_scene import capture_frame
from toolcog.sim.tooluse_world import TooluseWorld, tooluse_world
from toolcog.sim.world import WorldLayout
from toolcog.tooluse.scene import Scene, parse_scene
from toolcog_services.node import Rejected, ServiceNode
from toolcog_services.robot_io_remote import serve_robot_io
from toolcog_services.sim.scene_robot import SceneRobotIO, SteppedRobotIO

SERVICE = "sim"
_ROBOT_NAME = re.compile(r"^[A-Za-z0-9_][A-Za-z0-9_\-]*$")


@dataclass(frozen=True)
class SimRates:
    """How often the sim service does what it does.

    Fields:
        step_hz: idle physics ticks per wall-clock second, each ``1 / step_hz`` simulated
            seconds (real time); 0: the world stands still between commands.
        joint_hz: joint states per simulated second; 0: none.
        camera_hz: frames of each camera per simulated second; 0: only after loads and
            commands.
        camera_rates: per-camera rates overriding ``camera_hz`` (camera name -> Hz).
        settle_s: a command's frames wait this long [s, wall clock] for the next command.
    """

    step_hz: float = 50.0
    joint_hz: float = 20.0
    camera_hz: float = 0.5
    camera_rates: Mapping[str, float] = field(default_factory=dict)
    settle_s: float = 0.1

    def __post_init__(self) -> None:
        named = {"step_hz": self.step_hz, "joint_hz": self.joint_hz, "camera_hz": self.camera_hz}
        named |= {f"camera rate of {k}": v for k, v in self.camera_rates.items()}
        named["settle_s"] = self.settle_s
        for what, value in named.items():
            if not (math.isfinite(value) and value >= 0):
                raise ConfigError(f"sim: {what} must be a finite number >= 0, got {value}")

    def camera_rate(self, camera: str) -> float:
        return float(self.camera_rates.get(camera, self.camera_hz))


@dataclass
class Loaded:
    """One loaded scene: its world, robot, the depth sensor's generator and noise [m], its
    SceneInfo, and when (simulated seconds) the next joint state and frames are due."""

    scene_id: str
    tw: TooluseWorld
    io: SteppedRobotIO
    rng: np.random.Generator
    depth_noise: float
    info: SceneInfo | None = None
    next_joints_s: float = 0.0
    next_frame_s: dict[str, float] = field(default_factory=dict)


def scene_mapping(scene: Scene) -> dict[str, Any]:
    """The scene file's mapping of ``scene`` (toolcog.tooluse.scene), every field filled."""
    return {
        "name": scene.name,
        "object": scene.object_xy.tolist(),
        "target": scene.target_xy.tolist(),
        "obstacles": scene.obstacles_xy.tolist(),
        "rack": list(scene.rack),
        "task": scene.task,
        "seed": scene.seed,
    }


class SimService:
    """The sim service on ``node``: :meth:`declare` its keys, :meth:`start` its loop."""

    def __init__(
        self,
        node: ServiceNode,
        rates: SimRates | None = None,
        robot: str = "olivia",
        camera_size: tuple[int, int] = (640, 480),
        layout: WorldLayout | None = None,
    ) -> None:
        self.node, self.keys = node, node.keys
        self.rates = rates or SimRates()
        self.robot, self.camera_size = robot, camera_size
        self.layout = layout or WorldLayout()
        self.lock = threading.Lock()
        self.loaded: Loaded | None = None
        self.robot_io = SceneRobotIO(self._current_io, self._command_started, self._command_ended)
        self._loads = 0
        self._frame_seq: dict[str, int] = {}
        self._joint_seq = 0
        self._busy = 0
        self._frames_due = False  # every camera's frame, once no command runs for settle_s
        self._last_end = 0.0
        self._stop = threading.Event()
        self._wake = threading.Event()
        self._thread: threading.Thread | None = None

    # -- declarations and lifecycle ---------------------------------------------------------
    def declare(self) -> None:
        """Answer the scene and truth queries, mount the robot's operations."""
        keys = self.keys
        self.node.answer(keys.sim_scene, self._scene_answer, threaded=True)
        self.node.answer(keys.sim_truth, self._truth_answer)
        self.node.publishes(keys.sim_joint_states, keys.sim_camera_pattern)
        mount_robot_io(self.node, self.robot_io, self.lock)

    def start(self) -> None:
        """Start the idle stepping and the frames after commands."""
        self._thread = threading.Thread(target=self._loop, name="sim-loop", daemon=True)
        self._thread.start()

    def stop(self) -> None:
        self._stop.set()
        self._wake.set()
        if self._thread is not None:
            self._thread.join(timeout=10.0)

    # -- the scene --------------------------------------------------------------------------
    def _scene_answer(self, payload: bytes) -> bytes:
        if not payload:
            loaded = self.loaded
            if loaded is None or loaded.info is None:
                raise Rejected(f"no scene is loaded: send a LoadScene on {self.keys.sim_scene}")
            return encode(loaded.info)
        request = ServiceNode.read(payload, LoadScene)
        return encode(self.load(request))

    def load(self, request: LoadScene) -> SceneInfo:
        """Build the world of ``request`` (the loaded one dropped first), capture and
        publish every camera's first frame; the new SceneInfo."""
        scene = parse_scene(request.scene, "LoadScene.scene", "scene", layout=self.layout)
        robot = request.robot or self.robot
        if not _ROBOT_NAME.match(robot):
            raise Rejected(f"robot {robot!r} is not a robot configuration name", request.request_id)
        load_robot_config(robot)  # a clear error for an unknown robot, before the old goes
        with self.lock:
            self.loaded = None
            release_memory()
            started = time.perf_counter()
            rng = np.random.default_rng(request.seed)
            tw = tooluse_world(
                scene.object_xy,
                scene.target_xy,
                scene.obstacles_xy,
                scene.rack,
                rng,
                robot=robot,
                layout=self.layout,
                camera_size=self.camera_size,
            )
            self._loads += 1
            io = SteppedRobotIO(tw.world, self._after_step)
            loaded = Loaded(f"{self._loads}-{scene.name}", tw, io, rng, request.depth_noise)
            self.loaded = loaded
            frames = self._publish_frames(loaded, list(tw.world.cameras))
            loaded.info = self._scene_info(loaded, scene, request, robot, frames, started)
            loaded.next_joints_s = tw.world.time
        return loaded.info

    def _scene_info(
        self,
        loaded: Loaded,
        scene: Scene,
        request: LoadScene,
        robot: str,
        frames: list[CameraFrame],
        started: float,
    ) -> SceneInfo:
        world = loaded.tw.world
        cameras = [
            CameraInfo(
                name=f.name,
                width=f.depth.shape[1],
                height=f.depth.shape[0],
                K=f.K.tolist(),
                T_world_camera=f.T_world_camera.as_matrix().tolist(),
                rate_hz=self.rates.camera_rate(f.name),
            )
            for f in frames
        ]
        return SceneInfo(
            scene_id=loaded.scene_id,
            scene=scene_mapping(scene),
            seed=request.seed,
            depth_noise=request.depth_noise,
            robot=robot,
            joint_names=list(world.joint_names),
            layout=to_tree(world.layout),
            fixtures=[
                FixtureBox(centre=tuple(b.center.tolist()), half=tuple(b.half.tolist()))  # type: ignore[arg-type]
                for b in loaded.tw.fixtures
            ],
            cameras=cameras,
            stamp_s=world.time,
            build_s=time.perf_counter() - started,
        )

    # -- truth ------------------------------------------------------------------------------
    def _truth_answer(self, payload: bytes) -> bytes:
        request = ServiceNode.read(payload, TruthRequest) if payload else TruthRequest()
        with self.lock:
            loaded = self.loaded
            if loaded is None:
                raise Rejected(f"no scene is loaded: send a LoadScene on {self.keys.sim_scene}")
            return encode(truth_of(loaded, request))

    # -- the robot --------------------------------------------------------------------------
    def _current_io(self) -> SteppedRobotIO | None:
        loaded = self.loaded
        return None if loaded is None else loaded.io

    def _command_started(self) -> None:
        self._busy += 1

    def _command_ended(self) -> None:
        self._busy -= 1
        self._last_end = time.monotonic()
        self._frames_due = True
        self._wake.set()

    def _after_step(self) -> None:
        """After each physics step (the lock held): joint states and frames when due."""
        loaded = self.loaded
        if loaded is None:
            return
        now = loaded.tw.world.time
        if self.rates.joint_hz > 0 and now >= loaded.next_joints_s:
            self._publish_joints(loaded)
            loaded.next_joints_s = now + 1.0 / self.rates.joint_hz
        due = [
            name
            for name in loaded.tw.world.cameras
            if self.rates.camera_rate(name) > 0 and now >= loaded.next_frame_s.get(name, 0.0)
        ]
        if due:
            self._publish_frames(loaded, due)

    def _publish_joints(self, loaded: Loaded) -> None:
        world = loaded.tw.world
        self.node.publish(
            self.keys.sim_joint_states,
            JointStates(
                scene_id=loaded.scene_id,
                seq=self._joint_seq,
                stamp_s=world.time,
                names=list(world.joint_names),
                position=world.joint_positions(),
                velocity=np.asarray(world.robot.get_qvel(), dtype=float),
                target=world.joint_targets(),
            ),
        )
        self._joint_seq += 1

    def _publish_frames(self, loaded: Loaded, cameras: list[str]) -> list[CameraFrame]:
        """Capture and publish ``cameras``' frames now (the lock held); each next one is
        due a period on."""
        world = loaded.tw.world
        frames = []
        for name in cameras:
            frame = capture_frame(world, name, loaded.rng, loaded.depth_noise)
            seq = self._frame_seq.get(name, 0)
            self._frame_seq[name] = seq + 1
            self.node.publish(self.keys.sim_camera(name), frame_message(frame, seq, world.time))
            rate = self.rates.camera_rate(name)
            loaded.next_frame_s[name] = world.time + (1.0 / rate if rate > 0 else math.inf)
            frames.append(frame)
        return frames

    # -- the loop ---------------------------------------------------------------------------
    def _loop(self) -> None:
        tick = 1.0 / self.rates.step_hz if self.rates.step_hz > 0 else None
        next_tick = time.monotonic()
        while not self._stop.is_set():
            now = time.monotonic()
            if self._frames_due and self._busy == 0 and now - self._last_end >= self.rates.settle_s:
                self._frames_after_command()
            elif tick is not None and now >= next_tick:
                self._idle_tick(tick)
                next_tick = max(next_tick + tick, time.monotonic())
            waits = [next_tick - time.monotonic()] if tick is not None else [1.0]
            if self._frames_due and self._busy == 0:  # a command's end wakes the loop
                waits.append(self._last_end + self.rates.settle_s - time.monotonic())
            self._wake.wait(max(0.0, min(waits)))
            self._wake.clear()

    def _frames_after_command(self) -> None:
        with self.lock:
            loaded = self.loaded
            if loaded is not None and self._busy == 0:
                # the table camera first: the object is looked at after every push
                names = list(loaded.tw.world.cameras)
                racks = rack_camera_names(names)
                self._publish_frames(loaded, [n for n in names if n not in racks] + racks)
            self._frames_due = False

    def _idle_tick(self, tick: float) -> None:
        """``tick`` simulated seconds of the robot holding still, unless a command runs."""
        if self._busy or not self.lock.acquire(blocking=False):
            return
        try:
            loaded = self.loaded
            if loaded is not None:
                loaded.io.wait(tick)
        finally:
            self.lock.release()


def truth_of(loaded: Loaded, request: TruthRequest) -> Truth:
    """The simulator's truth of ``loaded`` now (the world lock held)."""
    world, truth = loaded.tw.world, loaded.tw.truth
    object_xy = world.object_pose("object").translation[:2]
    return Truth(
        scene_id=loaded.scene_id,
        stamp_s=world.time,
        object_to_target_m=float(np.linalg.norm(object_xy - truth.target_xy)),
        names={label: truth.nearest_slot(p).name for label, p in request.points.items()},
        poses={name: world.object_pose(name).as_matrix().tolist() for name in world.objects},
    )


def release_memory() -> None:
    """Collect the dropped world's cycles and hand freed heap back to the system (glibc's
    ``malloc_trim``): without it the sim's RSS creeps up by tens of MB per scene load."""
    gc.collect()
    with contextlib.suppress(OSError, AttributeError):  # not glibc: nothing to trim
        ctypes.CDLL("libc.so.6").malloc_trim(0)


def mount_robot_io(node: ServiceNode, io: SceneRobotIO, lock: threading.Lock) -> None:
    """The one place the robot's operations are served: ``…/sim/robot/<op>`` answered by
    :func:`toolcog_services.robot_io_remote.serve_robot_io`, each under ``lock``."""
    serve_robot_io(node, io, lock)
