"""Robots as configuration: one YAML file per robot under ``config/robots/``.

A robot file names its URDF (+ SRDF), the joints the planner moves, the hand's frames,
the gripper, the motion limits, a home configuration, the camera frames and where the
robot stands in the world. :func:`load_robot_config` validates it strictly (unknown keys
and bad values are a :class:`~toolcog.errors.ConfigError` naming the field) and builds a
:class:`RobotConfig`: the :class:`RobotModel` plus index arrays and limits as arrays.

World frame: origin on the floor under olivia's base, x towards the table, y left, z up;
metres, radians, seconds.

Base pose: it is written into the Pinocchio model itself (the placements of the joints,
frames and collision geometry fixed to the root), so ``forward_kinematics`` and collision
checks of a loaded robot are in the world frame with no extra transform for callers; the
``universe`` frame is the world frame.
"""

from __future__ import annotations

import difflib
from dataclasses import dataclass
from pathlib import Path
from typing import Annotated

import numpy as np
import pinocchio as pin
from pydantic import BaseModel, ConfigDict, Field, FiniteFloat, model_validator

from toolcog.config import load_model
from toolcog.errors import ConfigError
from toolcog.kinematics.kinematics import se3_to_pin
from toolcog.kinematics.poses import SE3, FloatArray
from toolcog.kinematics.robot_model import (
    RobotModel,
    example_robot_data_share,
    load_robot_from_urdf,
)

#: Folder of the robot files: ``config/robots/<name>.yaml``.
ROBOT_CONFIG_DIR = Path(__file__).resolve().parents[2] / "config" / "robots"

PositiveFloat = Annotated[FiniteFloat, Field(gt=0.0)]
Vector3 = Annotated[list[FiniteFloat], Field(min_length=3, max_length=3)]


class _PoseFile(BaseModel):
    """A pose: translation ``xyz`` [m] and fixed-axis roll-pitch-yaw ``rpy`` [rad]."""

    model_config = ConfigDict(extra="forbid")
    xyz: Vector3 = Field(default_factory=lambda: [0.0, 0.0, 0.0])
    rpy: Vector3 = Field(default_factory=lambda: [0.0, 0.0, 0.0])

    def to_se3(self) -> SE3:
        rotation = pin.rpy.rpyToMatrix(*self.rpy)
        return SE3(np.array(rotation), np.array(self.xyz, dtype=float))


class _ExtraFrameFile(_PoseFile):
    """A fixed frame added to the model: ``parent`` frame and the pose in it."""

    parent: str


class _FramesFile(BaseModel):
    model_config = ConfigDict(extra="forbid")
    end_effector: str
    tcp: str
    palm: str


class _GripperFile(BaseModel):
    """Gripper: its joints move together; each joint's position is ``joint_per_width`` times
    the opening width [m] between the finger pads."""

    model_config = ConfigDict(extra="forbid")
    joints: Annotated[list[str], Field(min_length=1)]
    open_width: Annotated[FiniteFloat, Field(ge=0.0)]
    closed_width: Annotated[FiniteFloat, Field(ge=0.0)] = 0.0
    joint_per_width: PositiveFloat = 1.0
    force: PositiveFloat

    @model_validator(mode="after")
    def _widths_ordered(self) -> _GripperFile:
        if self.closed_width > self.open_width:
            raise ValueError(
                f"closed_width ({self.closed_width}) must not exceed open_width ({self.open_width})"
            )
        return self


class _LimitsFile(BaseModel):
    """Per planning joint: ``velocity`` overrides of the URDF's [rad/s or m/s] (joints not
    named keep the URDF's), ``acceleration`` [/s^2] and ``jerk`` [/s^3], each a mapping
    naming every planning joint or one number for all."""

    model_config = ConfigDict(extra="forbid")
    velocity: dict[str, PositiveFloat] = Field(default_factory=dict)
    acceleration: PositiveFloat | dict[str, PositiveFloat]
    jerk: PositiveFloat | dict[str, PositiveFloat]


class _PedestalFile(BaseModel):
    """A box the robot stands on, from the floor up to its base: ``size`` (x, y) [m]."""

    model_config = ConfigDict(extra="forbid")
    size: Annotated[list[PositiveFloat], Field(min_length=2, max_length=2)]


class _RobotFile(BaseModel):
    model_config = ConfigDict(extra="forbid")
    name: str
    urdf: str
    srdf: str | None = None
    base_pose: _PoseFile = Field(default_factory=_PoseFile)
    pedestal: _PedestalFile | None = None
    extra_frames: dict[str, _ExtraFrameFile] = Field(default_factory=dict)
    planning_joints: Annotated[list[str], Field(min_length=1)]
    frames: _FramesFile
    gripper: _GripperFile
    limits: _LimitsFile
    home: dict[str, FiniteFloat]
    cameras: dict[str, str] = Field(default_factory=dict)


@dataclass(frozen=True)
class GripperSpec:
    """A parallel gripper.

    Fields:
        joints: its joint names; q_indices: their positions in the full q (k,).
        open_width, closed_width: opening between the finger pads [m].
        joint_per_width: joint position per metre of opening (0.5 for two fingers that
            each move half the width).
        force: grip force [N].
    """

    joints: tuple[str, ...]
    q_indices: FloatArray
    open_width: float
    closed_width: float
    joint_per_width: float
    force: float

    def joint_positions(self, width: float) -> FloatArray:
        """Positions (k,) of the gripper joints for an opening ``width`` [m]."""
        return np.full(len(self.joints), self.joint_per_width * width)


@dataclass(frozen=True, eq=False)
class RobotConfig:
    """A robot loaded from its configuration file.

    Fields:
        name: robot name.
        source: the YAML file it came from.
        robot: kinematic + collision model, base pose applied (FK is in the world frame).
        T_world_base: where the robot's root link stands in the world.
        pedestal_size: (x, y) [m] of the box it stands on (floor to base), or None.
        planning_joints: names of the planned joints, in planning order (n,).
        planning_q: their indices in the full configuration q (n,) (int).
        planning_v: their indices in the full velocity v (n,) (int).
        lower, upper: position limits of the planning joints (n,) [rad or m].
        velocity, acceleration, jerk: limits of the planning joints (n,) [/s, /s^2, /s^3].
        end_effector, tcp, palm: frame names (the hand, its grasp point, its open palm).
        gripper: the gripper.
        home: home configuration (nq,), gripper open.
        cameras: camera name -> frame name on the robot.
        srdf: the SRDF the disabled collision pairs came from, if any.
    """

    name: str
    source: Path
    robot: RobotModel
    T_world_base: SE3
    pedestal_size: tuple[float, float] | None
    planning_joints: tuple[str, ...]
    planning_q: np.ndarray
    planning_v: np.ndarray
    lower: FloatArray
    upper: FloatArray
    velocity: FloatArray
    acceleration: FloatArray
    jerk: FloatArray
    end_effector: str
    tcp: str
    palm: str
    gripper: GripperSpec
    home: FloatArray
    cameras: dict[str, str]
    srdf: Path | None = None

    @property
    def n_planning(self) -> int:
        return len(self.planning_joints)

    def planning_from_full(self, q: FloatArray) -> FloatArray:
        """The planning joints' values (n,) of a full configuration (nq,)."""
        return np.asarray(q, dtype=float)[self.planning_q]

    def full_from_planning(
        self, q_planning: FloatArray, q_rest: FloatArray | None = None
    ) -> FloatArray:
        """A full configuration (nq,): ``q_planning`` (n,) on the planning joints, the other
        joints from ``q_rest`` (nq,) (default: ``home``)."""
        q = np.array(self.home if q_rest is None else q_rest, dtype=float)
        q[self.planning_q] = q_planning
        return q


def robot_config_path(name_or_path: str | Path) -> Path:
    """``config/robots/<name>.yaml`` for a bare name, else the path itself."""
    p = Path(name_or_path)
    if p.suffix in (".yaml", ".yml") or p.parent != Path("."):
        return p
    path = ROBOT_CONFIG_DIR / f"{p}.yaml"
    if not path.is_file():
        known = sorted(f.stem for f in ROBOT_CONFIG_DIR.glob("*.yaml"))
        raise ConfigError(
            f"no robot config {str(p)!r} (looked for {path}); robots: {', '.join(known)}"
        )
    return path


def resolve_resource(uri: str, relative_to: Path) -> Path:
    """A file named by ``package://<pkg>/...`` (example-robot-data's share folder), an
    absolute path, or a path relative to ``relative_to``."""
    if uri.startswith("package://"):
        return example_robot_data_share() / uri.removeprefix("package://")
    path = Path(uri)
    return path if path.is_absolute() else (relative_to / path).resolve()


def load_robot_config(name_or_path: str | Path) -> RobotConfig:
    """Load and check a robot file (a name under ``config/robots/`` or a path)."""
    path = robot_config_path(name_or_path)
    spec = load_model(_RobotFile, path)
    return build_robot_config(spec, path)


def build_robot_config(spec: _RobotFile, path: Path) -> RobotConfig:
    """The :class:`RobotConfig` of a validated file; a ConfigError names a field whose
    joint or frame is not in the URDF."""
    where = str(path)
    urdf = resolve_resource(spec.urdf, path.parent)
    srdf = resolve_resource(spec.srdf, path.parent) if spec.srdf else None
    for field_name, file in (("urdf", urdf), ("srdf", srdf)):
        if file is not None and not file.is_file():
            raise ConfigError(f"{where}: field '{field_name}': no such file {file}")
    robot = load_robot_from_urdf(urdf, srdf=srdf, name=spec.name)
    T_world_base = spec.base_pose.to_se3()
    model, collision_model = pin.Model(robot.model), robot.collision_model.copy()
    place_base(model, collision_model, T_world_base)
    for frame_name, extra in spec.extra_frames.items():
        _add_frame(model, frame_name, extra, where)
    robot = RobotModel(
        name=spec.name,
        urdf_path=urdf,
        model=model,
        collision_model=collision_model,
        ignored_pairs=robot.ignored_pairs,
    )

    joints = robot.joint_names
    planning = tuple(spec.planning_joints)
    for index, joint in enumerate(planning):
        _check_joint(joint, joints, f"{where}: field 'planning_joints.{index}'")
    if len(set(planning)) != len(planning):
        raise ConfigError(f"{where}: field 'planning_joints': a joint is named twice")
    for index, joint in enumerate(spec.gripper.joints):
        _check_joint(joint, joints, f"{where}: field 'gripper.joints.{index}'")
        if joint in planning:
            raise ConfigError(
                f"{where}: field 'gripper.joints.{index}': {joint!r} is a planning joint"
            )
    for key in ("end_effector", "tcp", "palm"):
        _check_frame(getattr(spec.frames, key), model, f"{where}: field 'frames.{key}'")
    for camera, frame in spec.cameras.items():
        _check_frame(frame, model, f"{where}: field 'cameras.{camera}'")

    q_idx = np.array([model.idx_qs[model.getJointId(j)] for j in planning], dtype=int)
    v_idx = np.array([model.idx_vs[model.getJointId(j)] for j in planning], dtype=int)
    for joint in planning:
        if model.nqs[model.getJointId(joint)] != 1:
            raise ConfigError(f"{where}: field 'planning_joints': {joint!r} is not a 1-DoF joint")
    velocity = np.array(model.velocityLimit, dtype=float)[v_idx]
    for joint, value in spec.limits.velocity.items():
        if joint not in planning:
            _check_joint(joint, list(planning), f"{where}: field 'limits.velocity.{joint}'")
        velocity[planning.index(joint)] = value
    if not np.all(velocity > 0):
        bad = planning[int(np.argmin(velocity))]
        raise ConfigError(
            f"{where}: field 'limits.velocity': the URDF gives {bad!r} no velocity limit; set one"
        )
    acceleration = _per_joint(
        spec.limits.acceleration, planning, f"{where}: field 'limits.acceleration'"
    )
    jerk = _per_joint(spec.limits.jerk, planning, f"{where}: field 'limits.jerk'")

    lower = np.array(model.lowerPositionLimit, dtype=float)
    upper = np.array(model.upperPositionLimit, dtype=float)
    g_idx = np.array([model.idx_qs[model.getJointId(j)] for j in spec.gripper.joints], dtype=int)
    gripper = GripperSpec(
        joints=tuple(spec.gripper.joints),
        q_indices=g_idx,
        open_width=spec.gripper.open_width,
        closed_width=spec.gripper.closed_width,
        joint_per_width=spec.gripper.joint_per_width,
        force=spec.gripper.force,
    )
    for width_name in ("open_width", "closed_width"):
        qg = gripper.joint_positions(getattr(gripper, width_name))
        if np.any(qg < lower[g_idx] - 1e-9) or np.any(qg > upper[g_idx] + 1e-9):
            raise ConfigError(
                f"{where}: field 'gripper.{width_name}': joint positions {qg.tolist()} are "
                f"outside the URDF limits [{lower[g_idx].tolist()}, {upper[g_idx].tolist()}]"
            )

    home = pin.neutral(model).astype(float)
    home[g_idx] = gripper.joint_positions(gripper.open_width)
    for joint, value in spec.home.items():
        _check_joint(joint, joints, f"{where}: field 'home.{joint}'")
        index = int(model.idx_qs[model.getJointId(joint)])
        if not lower[index] - 1e-9 <= value <= upper[index] + 1e-9:
            raise ConfigError(
                f"{where}: field 'home.{joint}': {value} is outside the joint limits "
                f"[{lower[index]}, {upper[index]}]"
            )
        home[index] = value
    missing = [j for j in planning if j not in spec.home]
    if missing:
        raise ConfigError(f"{where}: field 'home': no value for planning joint {missing[0]!r}")

    return RobotConfig(
        name=spec.name,
        source=path,
        robot=robot,
        T_world_base=T_world_base,
        pedestal_size=tuple(spec.pedestal.size) if spec.pedestal else None,  # type: ignore[arg-type]
        planning_joints=planning,
        planning_q=q_idx,
        planning_v=v_idx,
        lower=lower[q_idx],
        upper=upper[q_idx],
        velocity=velocity,
        acceleration=acceleration,
        jerk=jerk,
        end_effector=spec.frames.end_effector,
        tcp=spec.frames.tcp,
        palm=spec.frames.palm,
        gripper=gripper,
        home=home,
        cameras=dict(spec.cameras),
        srdf=srdf,
    )


def place_base(model: pin.Model, collision_model: pin.GeometryModel, T_world_base: SE3) -> None:
    """Move a fixed-base robot to ``T_world_base``, in place: every joint, frame and
    collision object fixed to the root (``universe``) is re-expressed in the world."""
    T = se3_to_pin(T_world_base)
    for joint in range(1, model.njoints):
        if model.parents[joint] == 0:
            model.jointPlacements[joint] = T * model.jointPlacements[joint]
    for index in range(model.nframes):
        frame = model.frames[index]
        if frame.parentJoint == 0 and frame.name != "universe":
            frame.placement = T * frame.placement
            model.frames[index] = frame
    for index in range(collision_model.ngeoms):
        obj = collision_model.geometryObjects[index]
        if obj.parentJoint == 0:
            obj.placement = T * obj.placement
            collision_model.geometryObjects[index] = obj


def _add_frame(model: pin.Model, name: str, extra: _ExtraFrameFile, where: str) -> None:
    if model.existFrame(name):
        raise ConfigError(f"{where}: field 'extra_frames.{name}': the URDF already has this frame")
    _check_frame(extra.parent, model, f"{where}: field 'extra_frames.{name}.parent'")
    parent_id = model.getFrameId(extra.parent)
    parent = model.frames[parent_id]
    placement = parent.placement * se3_to_pin(extra.to_se3())
    model.addFrame(
        pin.Frame(name, parent.parentJoint, parent_id, placement, pin.FrameType.OP_FRAME)
    )


def _check_joint(joint: str, joints: list[str], context: str) -> None:
    if joint not in joints:
        raise ConfigError(f"{context}: no joint {joint!r} in the URDF{_close(joint, joints)}")


def _check_frame(frame: str, model: pin.Model, context: str) -> None:
    if not model.existFrame(frame):
        names = [str(f.name) for f in model.frames]
        raise ConfigError(f"{context}: no frame {frame!r} in the URDF{_close(frame, names)}")


def _close(word: str, options: list[str]) -> str:
    close = difflib.get_close_matches(word, options, n=1)
    return f"; did you mean {close[0]!r}?" if close else ""


def _per_joint(
    value: float | dict[str, float], planning: tuple[str, ...], context: str
) -> FloatArray:
    if not isinstance(value, dict):
        return np.full(len(planning), float(value))
    for joint in value:
        if joint not in planning:
            _check_joint(joint, list(planning), f"{context}.{joint}")
    missing = [j for j in planning if j not in value]
    if missing:
        raise ConfigError(f"{context}: no value for planning joint {missing[0]!r}")
    return np.array([value[j] for j in planning], dtype=float)
