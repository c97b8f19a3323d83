"""Messages of the sim service: loading a scene, what the loaded scene is, the robot's joint
states, the simulator's truth (for tests and reports only), and camera frames to and from
the bus's :class:`~toolcog.messages.sensors.RgbdFrame`.

World frame of Tables S2-S4 [m]: origin on the floor under the robot's base joint, x
towards the table, y left, z up. Poses travel as row-major 4×4 matrices [m]; times are the
simulation clock's [s] unless named wall-clock.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Annotated, Any, ClassVar

import numpy as np
from pydantic import Field, FiniteFloat, model_validator

from toolcog.errors import ToolcogError
from toolcog.kinematics.poses import SE3
from toolcog.limits import MAX_SEED
from toolcog.messages.arrays import ArraySpec
from toolcog.messages.codec import Message, register
from toolcog.messages.sensors import RgbdFrame
from toolcog.motion.planning_scene import Box
from toolcog.perception.camera_frames import CameraFrame

Vec3 = tuple[FiniteFloat, FiniteFloat, FiniteFloat]
Matrix4 = Annotated[
    list[Annotated[list[FiniteFloat], Field(min_length=4, max_length=4)]],
    Field(min_length=4, max_length=4),
]
#: The largest depth noise a scene may ask for [m].
MAX_DEPTH_NOISE = 0.05


@register
class LoadScene(Message):
    """Build the world of a tool-use scene (replacing the loaded one); answered with
    :class:`SceneInfo`."""

    MESSAGE_TYPE: ClassVar[str] = "LoadScene"
    MESSAGE_VERSION: ClassVar[int] = 1

    request_id: str | None = Field(default=None, description="The asker's id of the request.")
    scene: dict[str, Any] = Field(
        description="The scene file's mapping (toolcog.tooluse.scene: object, target, "
        "obstacles, rack, optional name, task, seed), checked by its loader."
    )
    seed: int = Field(
        default=0,
        ge=0,
        le=MAX_SEED,
        description="Seed of the world's generator: the rack's small turns and shifts, then "
        "the depth sensor's noise.",
    )
    depth_noise: float = Field(
        default=0.001,
        ge=0.0,
        le=MAX_DEPTH_NOISE,
        description="Standard deviation of the cameras' Gaussian depth noise [m].",
    )
    robot: str | None = Field(
        default=None, description="Robot configuration name (None: the service's default)."
    )


@register
class FixtureBox(Message):
    """An axis-aligned box of the workplace the robot knows (a rack peg)."""

    MESSAGE_TYPE: ClassVar[str] = "FixtureBox"
    MESSAGE_VERSION: ClassVar[int] = 1

    centre: Vec3 = Field(description="Centre [m].")
    half: Vec3 = Field(description="Half extents [m], each > 0.")
    name: str = Field(default="", max_length=64, description="Name ('': peg<i> by position).")

    @model_validator(mode="after")
    def _positive(self) -> FixtureBox:
        if min(self.half) <= 0:
            raise ValueError(f"half extents must be > 0, got {list(self.half)}")
        return self


def fixture_messages(boxes: Sequence[Box]) -> list[FixtureBox]:
    """Axis-aligned planning boxes as FixtureBox messages; ToolcogError for a turned one."""
    out = []
    for box in boxes:
        if not np.allclose(box.pose.rotation, np.eye(3)):
            raise ToolcogError(f"fixture {box.name!r} is turned; fixtures are axis-aligned boxes")
        centre = tuple(float(v) for v in box.pose.translation)
        half = tuple(float(s) / 2.0 for s in box.size)
        out.append(FixtureBox(centre=centre, half=half, name=box.name))  # type: ignore[arg-type]
    return out


def planning_boxes(fixtures: Sequence[FixtureBox]) -> list[Box]:
    """FixtureBox messages as the planners' boxes (named ``peg<i>`` when unnamed, as
    :meth:`SapienTaskWorld.fixtures` names them)."""
    return [
        Box(f.name or f"peg{i}", tuple(2.0 * h for h in f.half), SE3.from_translation(f.centre))  # type: ignore[arg-type]
        for i, f in enumerate(fixtures)
    ]


@register
class CameraInfo(Message):
    """One camera of the scene: image size, intrinsics, pose and publishing rate."""

    MESSAGE_TYPE: ClassVar[str] = "CameraInfo"
    MESSAGE_VERSION: ClassVar[int] = 1

    name: str = Field(min_length=1, description="Camera name (its frames' key chunk).")
    width: int = Field(ge=1, description="Image width [px].")
    height: int = Field(ge=1, description="Image height [px].")
    K: Annotated[list[Vec3], Field(min_length=3, max_length=3)] = Field(
        description="Intrinsics [[fx, 0, cx], [0, fy, cy], [0, 0, 1]] [px]."
    )
    T_world_camera: Matrix4 = Field(
        description="Optical frame (x right, y down, z forward) in the world, 4×4 [m]."
    )
    rate_hz: float = Field(
        ge=0.0, description="Frames published per second (0: only after robot commands)."
    )


@register
class SceneInfo(Message):
    """The loaded scene: what it was built from, what the robot knows of the workplace, and
    the cameras."""

    MESSAGE_TYPE: ClassVar[str] = "SceneInfo"
    MESSAGE_VERSION: ClassVar[int] = 1

    scene_id: str = Field(min_length=1, description="Names this load; a new load, a new id.")
    scene: dict[str, Any] = Field(description="The scene mapping, as checked and filled in.")
    seed: int = Field(ge=0, le=MAX_SEED, description="The world's seed.")
    depth_noise: float = Field(ge=0.0, description="The cameras' depth noise [m].")
    robot: str = Field(min_length=1, description="Robot configuration name.")
    joint_names: list[str] = Field(description="The robot's joints, in joint-vector order.")
    layout: dict[str, Any] = Field(
        description="toolcog.layout.WorldLayout as toolcog.messages.tree.to_tree (table, "
        "rack, physics timestep [s], drive gains)."
    )
    fixtures: list[FixtureBox] = Field(description="The rack's pegs (known fixtures).")
    cameras: list[CameraInfo] = Field(description="Every camera, rack ones first.")
    stamp_s: float = Field(ge=0.0, description="Simulation time now [s].")
    build_s: float = Field(ge=0.0, description="Wall-clock time the world took to build [s].")


@register
class JointStates(Message):
    """The robot's joints at one instant of the simulation."""

    MESSAGE_TYPE: ClassVar[str] = "JointStates"
    MESSAGE_VERSION: ClassVar[int] = 1
    ARRAY_FIELDS: ClassVar[dict[str, ArraySpec]] = {
        "position": ArraySpec("<f8", (None,)),
        "velocity": ArraySpec("<f8", (None,)),
        "target": ArraySpec("<f8", (None,)),
    }

    scene_id: str = Field(description="The scene these joints are of.")
    seq: int = Field(ge=0, description="Counter of the published joint states.")
    stamp_s: float = Field(ge=0.0, description="Simulation time [s].")
    names: list[str] = Field(description="Joint names, in the order of the vectors.")
    position: np.ndarray = Field(description="Joint positions (n,) [rad or m].")
    velocity: np.ndarray = Field(description="Joint velocities (n,) [rad/s or m/s].")
    target: np.ndarray = Field(description="Drive targets (n,) [rad or m].")

    @model_validator(mode="after")
    def _same_length(self) -> JointStates:
        n = len(self.names)
        for name in ("position", "velocity", "target"):
            if len(getattr(self, name)) != n:
                raise ValueError(f"{name} has {len(getattr(self, name))} values for {n} joints")
        return self


@register
class TruthRequest(Message):
    """Asks the simulator's truth; ``points`` names rack labels with a point each (the
    centre of that label's seen points [m]) whose nearest rack object is wanted."""

    MESSAGE_TYPE: ClassVar[str] = "TruthRequest"
    MESSAGE_VERSION: ClassVar[int] = 1

    points: dict[str, Vec3] = Field(default_factory=dict, description="Label -> point [m].")


@register
class Truth(Message):
    """Where things are in the simulation (tests and reports only, never for planning)."""

    MESSAGE_TYPE: ClassVar[str] = "Truth"
    MESSAGE_VERSION: ClassVar[int] = 1

    scene_id: str = Field(description="The scene this truth is of.")
    stamp_s: float = Field(ge=0.0, description="Simulation time [s].")
    object_to_target_m: float = Field(
        ge=0.0, description="The object's xy distance to the target's centre [m]."
    )
    names: dict[str, str] = Field(
        default_factory=dict,
        description="Label -> library name of the rack object whose settled bounding-box "
        "centre lies nearest the label's point.",
    )
    poses: dict[str, Matrix4] = Field(
        description="T_world_object of every object (the table's object, obstacles, rack "
        "objects by library name), 4×4 [m]."
    )


def frame_message(frame: CameraFrame, seq: int, stamp_s: float) -> RgbdFrame:
    """``frame`` as the bus's :class:`RgbdFrame` (its ``seq``-th, taken at ``stamp_s`` [s]
    of the simulation clock); unseen pixels travel as NaN depth."""
    depth = np.where(frame.depth > 0, frame.depth, np.nan).astype(np.float32)
    return RgbdFrame(
        camera=frame.name,
        stamp_s=stamp_s,
        seq=seq,
        rgb=np.ascontiguousarray(frame.rgb, dtype=np.uint8),
        depth=depth,
        K=np.asarray(frame.K, dtype=float),
        T_world_camera=frame.T_world_camera.as_matrix(),
    )


def message_frame(message: RgbdFrame) -> CameraFrame:
    """The :class:`CameraFrame` an :class:`RgbdFrame` carries (NaN or non-positive depth:
    nothing seen); ToolcogError for a pose that is not a rigid transform."""
    depth = np.asarray(message.depth, dtype=np.float32)
    depth = np.where(np.isfinite(depth) & (depth > 0), depth, np.float32(0.0))
    m = np.asarray(message.T_world_camera, dtype=float)
    try:
        if not np.allclose(m[3], [0.0, 0.0, 0.0, 1.0]):
            raise ValueError("its last row is not [0, 0, 0, 1]")
        T = SE3.from_matrix(m)
    except ValueError as exc:
        raise ToolcogError(f"frame of camera {message.camera!r}: T_world_camera: {exc}") from exc
    return CameraFrame(message.camera, message.rgb, depth, np.asarray(message.K, float), T)
