"""The limb B of Sec. 4.1: the hand's collision geometry in the hand frame, and its voxels.

The limb is read from the robot's URDF through Pinocchio's collision model, so the
simulation (which collides with exactly these convex parts) and the voxel model B agree.
Every part is convex: a mesh part is replaced by its convex hull, as SAPIEN does when it
cooks a collision mesh.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import numpy as np
import pinocchio as pin
from numpy.typing import ArrayLike
from scipy.spatial import ConvexHull, cKDTree

from toolcog.errors import ToolcogError
from toolcog.kinematics.kinematics import forward_kinematics, se3_from_pin
from toolcog.kinematics.poses import SE3, FloatArray
from toolcog.kinematics.robot_model import RobotModel

#: Links of the Panda hand that may touch an object (the limb B of eq. 1).
HAND_LINKS = ("panda_hand", "panda_leftfinger", "panda_rightfinger")
#: Reference frame O_B of the limb voxels.
HAND_FRAME = "panda_hand"
#: The two prismatic finger joints (both get the same opening).
FINGER_JOINTS = ("panda_finger_joint1", "panda_finger_joint2")


@dataclass(frozen=True)
class ConvexPart:
    """One convex collision part of the limb.

    Fields:
        name: the collision object's name (e.g. ``panda_leftfinger_3``).
        vertices: (k, 3) hull vertices in the limb frame [m].
    """

    name: str
    vertices: FloatArray

    @cached_property
    def hull(self) -> ConvexHull:
        return ConvexHull(self.vertices)

    def signed_distance_bound(self, points: ArrayLike) -> FloatArray:
        """max over the hull's facets of ``n . p + d`` (n,): < 0 inside, 0 on the surface [m].

        Inside it is minus the distance to the surface; outside a lower bound of the distance.
        """
        eq = self.hull.equations  # (f, 4): unit outward normal, offset
        p = np.asarray(points, dtype=float).reshape(-1, 3)
        return np.max(p @ eq[:, :3].T + eq[:, 3], axis=1)


@dataclass(frozen=True)
class Limb:
    """The limb's convex parts, all in one frame (``frame``, the hand frame O_B)."""

    frame: str
    parts: tuple[ConvexPart, ...]
    finger_opening: float

    def signed_distance_bound(self, points: ArrayLike) -> FloatArray:
        """Signed distance bound to the union of the parts (n,) [m]: < 0 inside one."""
        p = np.asarray(points, dtype=float).reshape(-1, 3)
        return np.min(np.stack([part.signed_distance_bound(p) for part in self.parts]), axis=0)

    def vertices(self) -> FloatArray:
        """All part vertices (n, 3) in the limb frame [m]."""
        return np.concatenate([part.vertices for part in self.parts])


def _box_corners(half: FloatArray) -> FloatArray:
    signs = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)])
    return signs * half


def _geometry_vertices(geometry_object: pin.GeometryObject) -> FloatArray:
    geom = geometry_object.geometry
    if hasattr(geom, "halfSide"):
        return _box_corners(np.array(geom.halfSide, dtype=float))
    if hasattr(geom, "vertices") and hasattr(geom, "num_vertices"):
        verts = np.array(geom.vertices(), dtype=float).reshape(-1, 3)
        verts = verts * np.asarray(geometry_object.meshScale, dtype=float)
        return verts[ConvexHull(verts).vertices]
    raise ToolcogError(
        f"limb part {geometry_object.name!r} has an unsupported geometry "
        f"{type(geom).__name__} (boxes and meshes are)"
    )


def limb_configuration(robot: RobotModel, finger_opening: float) -> FloatArray:
    """A configuration (nq,) with the fingers at ``finger_opening`` [m] and the rest neutral."""
    if not 0.0 <= finger_opening <= 0.04:
        raise ToolcogError(f"finger opening must be in [0, 0.04] m, got {finger_opening}")
    q = pin.neutral(robot.model)
    for name in FINGER_JOINTS:
        jid = robot.model.getJointId(name)
        if jid >= robot.model.njoints:
            raise ToolcogError(f"robot {robot.name!r} has no joint {name!r}")
        q[robot.model.joints[jid].idx_q] = finger_opening
    return np.asarray(q, dtype=float)


def limb_geometry(
    robot: RobotModel,
    finger_opening: float = 0.0,
    frame: str = HAND_FRAME,
    links: tuple[str, ...] = HAND_LINKS,
) -> Limb:
    """The convex collision parts of ``links``, expressed in ``frame``.

    Args:
        robot: robot model (its collision model holds the parts).
        finger_opening: opening of each finger [m], in [0, 0.04].
        frame: frame the parts are expressed in (the limb frame O_B).
        links: links whose collision objects make up the limb.
    """
    q = limb_configuration(robot, finger_opening)
    model, data = robot.model, robot.data
    T_limb_world = forward_kinematics(robot, q, frame).inverse()
    geom_data = robot.collision_model.createData()
    pin.updateGeometryPlacements(model, data, robot.collision_model, geom_data, q)
    parts = []
    for index, obj in enumerate(robot.collision_model.geometryObjects):
        if str(model.frames[obj.parentFrame].name) not in links:
            continue
        T_limb_geom = T_limb_world @ se3_from_pin(geom_data.oMg[index])
        verts = T_limb_geom.apply(_geometry_vertices(obj))
        parts.append(ConvexPart(name=str(obj.name), vertices=verts))
    if not parts:
        raise ToolcogError(f"robot {robot.name!r} has no collision geometry on links {links}")
    return Limb(frame=frame, parts=tuple(parts), finger_opening=float(finger_opening))


def frame_in_limb(robot: RobotModel, frame: str, limb_frame: str = HAND_FRAME) -> SE3:
    """``T_limb_frame``: a frame of the robot (e.g. ``palm``) in the limb frame.

    Both frames hang off the hand, so the neutral configuration is as good as any.
    """
    q = pin.neutral(robot.model)
    return forward_kinematics(robot, q, limb_frame).inverse() @ forward_kinematics(robot, q, frame)


@dataclass(frozen=True)
class VoxelSet:
    """Surface voxels of the limb (the set B), with one outward normal per voxel.

    Fields:
        voxel_size: edge of a cubic voxel [m].
        indices: (n, 3) integer voxel coordinates (ix, iy, iz) in the limb frame; voxel
            (i, j, k) spans [i, i+1) x [j, j+1) x [k, k+1) times ``voxel_size``.
        normals: (n, 3) unit outward surface normals, limb frame.
        surface_points: (n, 3) mean of the limb's surface samples inside each voxel: a
            point on (or, at an edge, within a voxel of) the surface [m], limb frame.
    """

    voxel_size: float
    indices: np.ndarray
    normals: FloatArray
    surface_points: FloatArray

    @property
    def centers(self) -> FloatArray:
        """Voxel centres (n, 3) in the limb frame [m]."""
        return (self.indices + 0.5) * self.voxel_size

    def __len__(self) -> int:
        return int(self.indices.shape[0])

    def tree(self) -> cKDTree:
        return cKDTree(self.indices.astype(float))


def _sample_triangle_grid(tri: FloatArray, spacing: float) -> FloatArray:
    a, b, c = tri
    n = max(1, int(np.ceil(max(np.linalg.norm(b - a), np.linalg.norm(c - a)) / spacing)))
    i, j = np.meshgrid(np.arange(n + 1), np.arange(n + 1), indexing="ij")
    keep = i + j <= n
    u, v = i[keep] / n, j[keep] / n
    return a + np.outer(u, b - a) + np.outer(v, c - a)


def surface_samples(limb: Limb, spacing: float) -> tuple[FloatArray, FloatArray]:
    """Points (n, 3) on the limb's outer surface at about ``spacing`` [m], with normals (n, 3).

    Faces of one part hidden inside another part are left out.
    """
    points, normals = [], []
    for part in limb.parts:
        hull = part.hull
        for simplex, eq in zip(hull.simplices, hull.equations, strict=True):
            pts = _sample_triangle_grid(part.vertices[simplex], spacing)
            points.append(pts)
            normals.append(np.repeat(eq[None, :3], len(pts), axis=0))
    p = np.concatenate(points)
    n = np.concatenate(normals)
    outside = np.ones(len(p), dtype=bool)
    for part in limb.parts:
        # Only points in the part's bounding box can be inside it.
        near = np.all((p > part.vertices.min(0)) & (p < part.vertices.max(0)), axis=1)
        outside[near] &= part.signed_distance_bound(p[near]) > -0.5e-3
    return p[outside], n[outside]


def limb_voxels(limb: Limb, voxel_size: float) -> VoxelSet:
    """The surface voxels B of the limb, with their mean outward normals."""
    if not voxel_size > 0:
        raise ToolcogError(f"voxel size must be positive, got {voxel_size}")
    points, normals = surface_samples(limb, voxel_size / 2.5)
    idx = np.floor(points / voxel_size).astype(np.int64)
    uniq, inverse = np.unique(idx, axis=0, return_inverse=True)
    inverse = inverse.reshape(-1)
    summed = np.zeros((len(uniq), 3))
    np.add.at(summed, inverse, normals)
    norm = np.linalg.norm(summed, axis=1, keepdims=True)
    where = np.zeros((len(uniq), 3))
    np.add.at(where, inverse, points)
    count = np.bincount(inverse, minlength=len(uniq))[:, None]
    return VoxelSet(
        voxel_size=float(voxel_size),
        indices=uniq,
        normals=summed / np.maximum(norm, 1e-12),
        surface_points=where / count,
    )
