"""The robot as a recording draws it: its links' shapes and their world poses from joint
states (Pinocchio forward kinematics).

The shapes are the URDF's visual geometry (its meshes, e.g. the Panda's COLLADA files, and
primitives with their material colours) or its collision geometry (the primitives and STL
meshes the planner checks), each placed in its link's frame; a link's pose comes from the
joint positions by name. World frame of the robot file (its base pose applied), metres, radians. No renderer
and no Rerun here: plain data for :mod:`toolcog.recording.recorder`.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pinocchio as pin
from numpy.typing import ArrayLike

from toolcog.errors import ToolcogError
from toolcog.kinematics.kinematics import se3_from_pin
from toolcog.kinematics.poses import SE3, FloatArray
from toolcog.kinematics.robot_config import RobotConfig
from toolcog.kinematics.robot_model import example_robot_data_share

#: Shape kinds a link may carry.
SHAPE_KINDS = ("box", "cylinder", "sphere", "capsule", "mesh")
#: Which of the URDF's geometries is drawn.
GEOMETRIES = ("visual", "collision")


@dataclass(frozen=True)
class LinkShape:
    """One shape of a link, in the link's frame.

    Fields:
        link: the link (a Pinocchio body frame) carrying it.
        name: the shape's name (unique in the robot).
        kind: one of SHAPE_KINDS; boxes, cylinders and capsules are centred on their frame,
            cylinders and capsules along its z.
        T_link_shape: the shape's frame in the link frame [m].
        half_extents: a box's half sizes (3,) [m] (zeros for other kinds).
        radius, half_length: of a cylinder, capsule or sphere [m].
        mesh_path: a mesh's file (as the URDF names it: STL, DAE, ...) and ``mesh_scale`` (3,).
        color: RGBA in [0, 1] (the URDF material's, for visual primitives), or None.
    """

    link: str
    name: str
    kind: str
    T_link_shape: SE3
    half_extents: FloatArray
    radius: float = 0.0
    half_length: float = 0.0
    mesh_path: Path | None = None
    mesh_scale: FloatArray | None = None
    color: tuple[float, float, float, float] | None = None


class RobotLinks:
    """Link poses of one robot from joint states.

    ``links`` are the model's body frames (URDF links, fixed ones included, so the TCP and
    camera frames have poses too) and the robot file's TCP frame; ``shapes`` its ``geometry``: "visual" or "collision"
    (see the module docstring). Has its own Pinocchio data: one instance per thread.
    """

    def __init__(self, config: RobotConfig, geometry: str = "visual") -> None:
        if geometry not in GEOMETRIES:
            raise ToolcogError(
                f"unknown robot geometry {geometry!r}; choose one of {', '.join(GEOMETRIES)}"
            )
        self.config = config
        self.model: pin.Model = config.robot.model
        self.data = self.model.createData()
        body = pin.FrameType.BODY
        bodies = [str(f.name) for f in self.model.frames if f.type == body]
        extra = [config.tcp] if config.tcp not in bodies else []  # e.g. an added frame
        self.links: tuple[str, ...] = tuple(bodies + extra)
        self._link_ids = [self.model.getFrameId(name) for name in self.links]
        self.joint_names: tuple[str, ...] = tuple(config.robot.joint_names)
        self._q_index = {
            name: int(self.model.idx_qs[self.model.getJointId(name)]) for name in self.joint_names
        }
        if geometry == "collision":
            self.shapes = tuple(_shapes(self.model, config.robot.collision_model))
        else:
            self.shapes = tuple(_shapes(*_visual_model(config.robot.urdf_path)))

    def configuration(
        self, names: Sequence[str], positions: ArrayLike, q_from: ArrayLike | None = None
    ) -> FloatArray:
        """The full configuration (nq,) with ``positions`` (k,) on the joints ``names``
        (k,), the other joints from ``q_from`` (nq,) (default: the robot's home)."""
        values = np.asarray(positions, dtype=float).reshape(-1)
        if len(names) != len(values):
            raise ToolcogError(
                f"joint states name {len(names)} joints but give {len(values)} positions"
            )
        if not np.all(np.isfinite(values)):
            raise ToolcogError("joint positions must be finite")
        q = np.array(self.config.home if q_from is None else q_from, dtype=float)
        for name, value in zip(names, values, strict=True):
            index = self._q_index.get(name)
            if index is None:
                raise ToolcogError(
                    f"robot {self.config.name!r} has no joint {name!r}; joints: "
                    f"{', '.join(self.joint_names)}"
                )
            q[index] = value
        return q

    def joint_values(self, q: ArrayLike) -> FloatArray:
        """The positions (len(joint_names),) of the moving joints in a full ``q`` (nq,)."""
        qa = np.asarray(q, dtype=float)
        return np.array([qa[self._q_index[name]] for name in self.joint_names])

    def link_poses(self, q: ArrayLike) -> dict[str, SE3]:
        """Every link's pose ``T_world_link`` at the full configuration ``q`` (nq,)."""
        pin.framesForwardKinematics(self.model, self.data, np.asarray(q, dtype=float))
        return {
            name: se3_from_pin(self.data.oMf[fid])
            for name, fid in zip(self.links, self._link_ids, strict=True)
        }

    def link_arrays(self, q: ArrayLike) -> tuple[FloatArray, FloatArray]:
        """Every link's pose at ``q`` (nq,) as arrays, in ``links`` order: translations
        (L, 3) [m] and rotations (L, 3, 3) (the fast form of :meth:`link_poses`)."""
        pin.framesForwardKinematics(self.model, self.data, np.asarray(q, dtype=float))
        placements = [self.data.oMf[fid] for fid in self._link_ids]
        return (
            np.array([p.translation for p in placements]),
            np.array([p.rotation for p in placements]),
        )

    def frame_position(self, q: ArrayLike, frame: str) -> FloatArray:
        """Where ``frame`` is (3,) [m, world] at the full configuration ``q`` (nq,)."""
        fid = self.config.robot.frame_id(frame)
        pin.framesForwardKinematics(self.model, self.data, np.asarray(q, dtype=float))
        return np.array(self.data.oMf[fid].translation, dtype=float)


def _visual_model(urdf: Path) -> tuple[pin.Model, pin.GeometryModel]:
    """The URDF's kinematic model and visual geometry (``package://`` paths resolved
    against example-robot-data). Shapes are placed relative to their links, so this model
    needs no base pose."""
    try:
        dirs = [str(example_robot_data_share())]
    except ToolcogError:
        dirs = []
    try:
        model, visual = pin.buildModelsFromUrdf(
            str(urdf), package_dirs=dirs, geometry_types=pin.GeometryType.VISUAL
        )
    except (RuntimeError, ValueError) as error:
        raise ToolcogError(f"cannot load the visual geometry of {urdf}: {error}") from error
    return model, visual


def _shapes(model: pin.Model, geometry: pin.GeometryModel) -> list[LinkShape]:
    shapes = []
    for obj in geometry.geometryObjects:
        frame = model.frames[obj.parentFrame]
        T_link_shape = se3_from_pin(frame.placement.inverse() * obj.placement)
        shapes.append(_shape(str(frame.name), str(obj.name), obj, T_link_shape))
    return shapes


def _shape(link: str, name: str, obj: pin.GeometryObject, T_link_shape: SE3) -> LinkShape:
    geom = obj.geometry
    kind = type(geom).__name__
    zeros = np.zeros(3)
    rgba = np.asarray(obj.meshColor, dtype=float).reshape(-1)
    color = (
        (float(rgba[0]), float(rgba[1]), float(rgba[2]), float(rgba[3])) if rgba.size == 4 else None
    )
    if obj.meshPath and Path(obj.meshPath).is_file():
        return LinkShape(
            link,
            name,
            "mesh",
            T_link_shape,
            zeros,
            mesh_path=Path(obj.meshPath),
            mesh_scale=np.array(obj.meshScale, dtype=float),
        )
    if kind == "Box":
        half = np.array(geom.halfSide, dtype=float)
        return LinkShape(link, name, "box", T_link_shape, half, color=color)
    if kind in ("Cylinder", "Capsule"):
        return LinkShape(
            link,
            name,
            kind.lower(),
            T_link_shape,
            zeros,
            radius=float(geom.radius),
            half_length=float(geom.halfLength),
            color=color,
        )
    if kind == "Sphere":
        return LinkShape(
            link, name, "sphere", T_link_shape, zeros, radius=float(geom.radius), color=color
        )
    raise ToolcogError(f"link {link!r}: cannot draw its shape {name!r} ({kind})")
