"""The manipulated objects of Sec. 4.1 (cubes and upright cylinders), their signed
distance (for the object voxels O of eq. 1) and their projected area (for k_s, eq. 6)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

import numpy as np
from numpy.typing import ArrayLike
from scipy.spatial import ConvexHull

from toolcog.errors import ToolcogError
from toolcog.kinematics.poses import FloatArray, plane_axes, unit_vector

Shape = Literal["box", "cylinder"]


@dataclass(frozen=True)
class ObjectSpec:
    """A manipulated object, centred on its own frame (z up).

    Fields:
        shape: ``box`` or ``cylinder`` (axis along the object's z).
        size: box: full extents (x, y, z) [m]; cylinder: (diameter, diameter, height) [m].
        density: [kg/m^3].
    """

    shape: Shape
    size: tuple[float, float, float]
    density: float = 400.0

    def __post_init__(self) -> None:
        if self.shape not in ("box", "cylinder"):
            raise ToolcogError(f"object shape must be 'box' or 'cylinder', got {self.shape!r}")
        if len(self.size) != 3 or not all(np.isfinite(s) and s > 0 for s in self.size):
            raise ToolcogError(f"object size must be three positive lengths [m], got {self.size}")
        if self.shape == "cylinder" and self.size[0] != self.size[1]:
            raise ToolcogError(
                f"a cylinder's size is (diameter, diameter, height), got {self.size}"
            )
        if not self.density > 0:
            raise ToolcogError(f"object density must be positive, got {self.density}")

    @property
    def height(self) -> float:
        """Extent along the object's z [m]."""
        return float(self.size[2])

    def half_extent(self, direction: ArrayLike) -> float:
        """Half of the object's width along a horizontal unit ``direction`` of its frame [m]."""
        d = np.asarray(direction, dtype=float)
        if self.shape == "cylinder":
            return 0.5 * self.size[0]
        return float(0.5 * (abs(d[0]) * self.size[0] + abs(d[1]) * self.size[1]))

    def signed_distance(self, points: ArrayLike) -> FloatArray:
        """Signed distance (n,) of points (n, 3) in the object frame to its surface [m]."""
        p = np.asarray(points, dtype=float).reshape(-1, 3)
        if self.shape == "box":
            q = np.abs(p) - 0.5 * np.asarray(self.size)
            outside = np.linalg.norm(np.maximum(q, 0.0), axis=1)
            inside = np.minimum(np.max(q, axis=1), 0.0)
            return outside + inside
        radial = np.linalg.norm(p[:, :2], axis=1) - 0.5 * self.size[0]
        axial = np.abs(p[:, 2]) - 0.5 * self.size[2]
        q2 = np.stack([radial, axial], axis=1)
        return np.linalg.norm(np.maximum(q2, 0.0), axis=1) + np.minimum(np.max(q2, axis=1), 0.0)

    def boundary_points(self, n_around: int = 64) -> FloatArray:
        """Points (k, 3) whose convex hull is the object (exact for a box) [m]."""
        hx, hy, hz = 0.5 * np.asarray(self.size)
        if self.shape == "box":
            return np.array(
                [[sx * hx, sy * hy, sz * hz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)]
            )
        a = np.linspace(0.0, 2.0 * np.pi, n_around, endpoint=False)
        ring = np.stack([hx * np.cos(a), hx * np.sin(a)], axis=1)
        return np.concatenate(
            [np.column_stack([ring, np.full(n_around, z)]) for z in (-hz, hz)], axis=0
        )


def projected_area(
    spec: ObjectSpec, direction: ArrayLike, rotation: ArrayLike | None = None
) -> float:
    """A_perp(O, F_t) of eq. 6: area of the object's projection on the plane normal to
    ``direction`` [m^2].

    Args:
        spec: the object.
        direction: F_t, in the world frame (need not be unit).
        rotation: R_world_object (3, 3); identity when omitted.
    """
    d = unit_vector(direction, "projection direction")
    r = np.eye(3) if rotation is None else np.asarray(rotation, dtype=float)
    pts = spec.boundary_points(256) @ r.T
    u, v = plane_axes(d)
    flat = np.stack([pts @ u, pts @ v], axis=1)
    return float(ConvexHull(flat).volume)  # in 2-D, "volume" is the area


def size_scale(area_new: float, mean_trained_area: float) -> float:
    """k_s of eq. 6: projected area of the new object over the trained objects' mean.

    k_s is an area ratio; a length (the feature's points, eq. 5) scales by
    :func:`length_scale` = sqrt(k_s).
    """
    if not (np.isfinite(area_new) and np.isfinite(mean_trained_area)) or not (
        area_new > 0 and mean_trained_area > 0
    ):
        raise ToolcogError(
            f"k_s needs positive areas, got A={area_new} and mean trained A={mean_trained_area}"
        )
    return float(area_new / mean_trained_area)


def length_scale(k_s: float) -> float:
    """The length factor of eq. 5 for the area ratio ``k_s`` of eq. 6: sqrt(k_s).

    Eq. 5 writes F_c,new = k_s F_c,learnt; with k_s an area ratio that would mix dimensions,
    so points scale by sqrt(k_s) and the feature's area by k_s.
    """
    if not (np.isfinite(k_s) and k_s > 0):
        raise ToolcogError(f"k_s must be a positive area ratio, got {k_s}")
    return float(np.sqrt(k_s))
