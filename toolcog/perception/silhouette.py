"""A bent template's wall checked on the tool's silhouette instead of its seen surface.

A hook's wall (the side of the bay ahead of the contact face, e.g. the shaft of an L seen
from its foot) is an edge of a flat tool; rack cameras facing the tool's flat side see it
at a grazing angle, with a few points or none. The cloud projected into the tool's own
plane shows it whole (the traced outline would too, but its morphological closing rounds
an inside corner by a few millimetres, as much as the wall's own depth).

So a hypothesis whose contact face matched (Alg. 2's fraction) but whose wall found too few
seen surfels (``MatchParams.wall_acceptance``) still stands when its bend's cross-section
lies in the tool's plane and its wall lands on the tool's edge there: within a tolerance of
the projected cloud, with none of it a little ahead of the wall (into the bay), so a wall
inside a solid body's projection (a mug's, a bottle's) holds nothing. On a straight or
convex edge the wall lands in the air ahead of the face, where the pulled object would be,
and the hypothesis falls.

A face matched without its wall fixes neither the hypothesis's turn about the task
direction nor where along the face it sits (a flat strip fits anywhere on a flat face), so
such hypotheses are first turned about their direction until the bend's width lies along
the plane normal, both ways round (:meth:`Silhouette.in_plane_turns`), and slid along the
face in the plane (``slides``), each checked again on the seen surface.

Cloud frame and the tool's plane frame (z its normal), metres.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from toolcog.kinematics.poses import SE3, rotations_about

FloatArray = NDArray[np.float64]


@dataclass(frozen=True)
class Silhouette:
    """The tool's cloud (N, 3) [m] and its plane ``T_cloud_plane`` (z its normal), and what
    a wall on it needs: the bend's width axis within ``max_tilt`` [rad] of the plane normal
    (its cross-section in the plane), and at least ``min_fraction`` of the wall's points
    within ``tolerance`` [m] of a cloud point, in the plane, and none within it
    ``clearance`` [m] ahead along the wall's normal; a face-only hypothesis is tried at each
    of ``slides``."""

    points: FloatArray
    T_cloud_plane: SE3
    tolerance: float = 0.003
    clearance: float = 0.006
    min_fraction: float = 0.5
    max_tilt: float = float(np.deg2rad(30.0))
    #: [m] offsets along the face, in the plane, at which a face-only hypothesis is tried
    slides: tuple[float, ...] = tuple(np.round(np.arange(-0.02, 0.02001, 0.005), 4))

    def in_plane(self, points: FloatArray) -> FloatArray:
        """Cloud-frame points (..., 3) as (..., 2) coordinates in the tool's plane."""
        local = (points - self.T_cloud_plane.translation) @ self.T_cloud_plane.rotation
        return np.asarray(local[..., :2], dtype=float)

    def along_plane(self, directions: FloatArray) -> NDArray[np.bool_]:
        """(H,) whether each task direction (H, 3) lies within ``max_tilt`` of the plane:
        a bend whose width is along the plane normal has its direction square to it."""
        return np.asarray(
            np.abs(directions @ self.T_cloud_plane.rotation[:, 2]) <= np.sin(self.max_tilt),
            dtype=bool,
        )

    def in_plane_turns(
        self, rot: FloatArray, direction: FloatArray, across: FloatArray
    ) -> FloatArray:
        """(2H, 3, 3): each rotation of ``rot`` (H, 3, 3) turned about its own task
        direction (``rot @ direction``) so that its ``across`` axis (template frame, unit,
        square to ``direction``) points along the plane normal, then along its opposite
        (first the H of one sign, then the H of the other). A direction along the normal
        has no such turn and is left as it is."""
        normal = self.T_cloud_plane.rotation[:, 2]
        d = rot @ direction
        a = rot @ across
        b = normal[None, :] - (d @ normal)[:, None] * d
        length = np.linalg.norm(b, axis=1, keepdims=True)
        b = np.where(length > 1e-9, b / np.maximum(length, 1e-12), a)
        turned = []
        for target in (b, -b):
            angle = np.arctan2(
                np.einsum("ha,ha->h", d, np.cross(a, target)), np.einsum("ha,ha->h", a, target)
            )
            turned.append(rotations_about(d, angle) @ rot)
        return np.concatenate(turned)

    def slid(self, rot: FloatArray, trans: FloatArray, direction: FloatArray) -> FloatArray:
        """(S, H, 3): each translation of ``trans`` (H, 3) moved by each of ``slides``
        along its face, in the plane (square to both the plane normal and its task
        direction ``rot @ direction``)."""
        d = rot @ direction
        along = np.cross(self.T_cloud_plane.rotation[:, 2], d)
        length = np.linalg.norm(along, axis=1, keepdims=True)
        along = np.where(length > 1e-9, along / np.maximum(length, 1e-12), 0.0)
        offsets = np.asarray(self.slides, dtype=float)
        return np.asarray(trans[None] + offsets[:, None, None] * along[None], dtype=float)

    def holds_walls(
        self,
        rot: FloatArray,
        trans: FloatArray,
        wall_points: FloatArray,
        wall_normals: FloatArray,
        across: FloatArray,
    ) -> NDArray[np.bool_]:
        """(H,) whether each hypothesis T_cloud_template (``rot`` (H, 3, 3), ``trans``
        (H, 3)) puts the template's wall points (W, 3), their normals (W, 3) pointing into
        the bay, on the tool's edge, its ``across`` (3,) axis (template frame, unit) along the
        plane normal."""
        from scipy.spatial import cKDTree

        h = len(rot)
        if h == 0 or len(wall_points) == 0:
            return np.zeros(h, dtype=bool)
        width = np.einsum("hab,b->ha", rot, across) @ self.T_cloud_plane.rotation[:, 2]
        in_plane = np.abs(width) >= np.cos(self.max_tilt)
        placed = np.einsum("hab,wb->hwa", rot, wall_points) + trans[:, None, :]
        ahead = placed + self.clearance * np.einsum("hab,wb->hwa", rot, wall_normals)
        tree = cKDTree(self.in_plane(self.points))

        def on_tool(points: FloatArray) -> NDArray[np.bool_]:
            flat = self.in_plane(points).reshape(-1, 2)
            dist, _ = tree.query(flat, distance_upper_bound=self.tolerance)
            return np.isfinite(dist).reshape(h, len(wall_points))

        edge = on_tool(placed) & ~on_tool(ahead)
        on_edge = edge.mean(axis=1) >= self.min_fraction
        return np.asarray(in_plane & on_edge, dtype=bool)


def bend_width_axis(normals: FloatArray, direction: FloatArray) -> FloatArray:
    """The width axis (3,) of a bend: across both the task ``direction`` (3,) and the mean
    wall normal of ``normals`` (W, 3) (template frame, unit vectors); the direction's own
    perpendicular when the walls have no in-plane mean."""
    mean = normals.mean(axis=0)
    mean -= (mean @ direction) * direction
    if np.linalg.norm(mean) < 1e-9:
        mean = np.cross(direction, [1.0, 0.0, 0.0])
        if np.linalg.norm(mean) < 1e-9:
            mean = np.cross(direction, [0.0, 1.0, 0.0])
    axis = np.cross(direction, mean)
    return np.asarray(axis / np.linalg.norm(axis), dtype=float)
