"""Point clouds of an object as a depth camera sees it (visible side only), by ray casting.

Frames: the mesh is given in its object frame and placed in the world by ``T_world_object``;
the camera is described in the world frame (a :class:`~toolcog.kinematics.pinhole.Pinhole`
at an optical frame looking at a target); the returned cloud is in the world frame [m].
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
import trimesh
from numpy.typing import NDArray

from toolcog.errors import GeometryError
from toolcog.kinematics.pinhole import Pinhole, look_at_optical
from toolcog.kinematics.poses import SE3, unit_vector

FloatArray = NDArray[np.float64]


def _tensor(array: NDArray[Any]) -> Any:
    import open3d as o3d

    return o3d.core.Tensor(np.ascontiguousarray(array))  # type: ignore[call-overload]


def _raycasting_scene(mesh: trimesh.Trimesh, T_world_object: SE3) -> Any:
    """An open3d ray-casting scene of ``mesh`` placed by ``T_world_object``."""
    import open3d as o3d

    vertices = T_world_object.apply(np.asarray(mesh.vertices, dtype=float))
    scene = o3d.t.geometry.RaycastingScene()
    scene.add_triangles(
        _tensor(vertices.astype(np.float32)), _tensor(np.asarray(mesh.faces, dtype=np.uint32))
    )
    return scene


def surface_distance(mesh: trimesh.Trimesh, points: FloatArray) -> FloatArray:
    """Unsigned distance (N,) [m] from points (N, 3) to the mesh surface (mesh frame)."""
    scene = _raycasting_scene(mesh, SE3.identity())
    return np.asarray(scene.compute_distance(_tensor(points.astype(np.float32))).numpy(), float)


@dataclass(frozen=True)
class Camera:
    """A pinhole depth camera at ``position`` (3,) [m] looking at ``target`` (3,) [m].

    width, height: image size [px]; fov_y: vertical field of view [rad];
    noise_sigma: depth noise standard deviation along each ray at 1 m [m] (grows with depth²).
    """

    position: FloatArray
    target: FloatArray
    width: int = 320
    height: int = 240
    fov_y: float = 1.0
    noise_sigma: float = 0.001

    @property
    def pinhole(self) -> Pinhole:
        """The intrinsics: square pixels, principal point at the image centre."""
        return Pinhole.from_fov(self.width, self.height, self.fov_y)

    @property
    def T_world_optical(self) -> SE3:
        """The optical frame (x right, y down, z towards the target) in the world; "up" is
        world z, or world x when the camera looks (nearly) straight up or down."""
        forward = unit_vector(np.asarray(self.target, float) - np.asarray(self.position, float))
        up = (0.0, 0.0, 1.0) if abs(forward[2]) < 0.99 else (1.0, 0.0, 0.0)
        return look_at_optical(self.position, self.target, up)

    def ray_directions(self) -> FloatArray:
        """Unit ray directions (height * width, 3) in the world frame."""
        return self.T_world_optical.apply_direction(self.pinhole.pixel_rays())


def look_at_camera(
    target: FloatArray, distance: float, azimuth: float, elevation: float, **kwargs: float
) -> Camera:
    """A camera at ``distance`` [m] from ``target``, at ``azimuth`` about z and ``elevation`` [rad]."""
    offset = distance * np.array(
        [
            np.cos(elevation) * np.cos(azimuth),
            np.cos(elevation) * np.sin(azimuth),
            np.sin(elevation),
        ]
    )
    return Camera(np.asarray(target, float) + offset, np.asarray(target, float), **kwargs)  # type: ignore[arg-type]


@dataclass(frozen=True)
class ViewCloud:
    """What a camera saw: points (N, 3) [m] and outward unit normals (N, 3), world frame."""

    points: FloatArray
    normals: FloatArray


def cast_view(
    mesh: trimesh.Trimesh,
    T_world_object: SE3,
    camera: Camera,
    rng: np.random.Generator,
    max_points: int | None = 20000,
) -> ViewCloud:
    """Ray-cast ``mesh`` from ``camera``; depth noise along each ray, seeded by ``rng``.

    Normals are the hit triangles' normals turned towards the camera. The cloud is
    randomly thinned to ``max_points`` when it has more.
    """
    scene = _raycasting_scene(mesh, T_world_object)
    dirs = camera.ray_directions()
    origin = np.broadcast_to(np.asarray(camera.position, float), dirs.shape)
    hits = scene.cast_rays(_tensor(np.hstack([origin, dirs]).astype(np.float32)))
    t = hits["t_hit"].numpy().astype(float)
    ok = np.isfinite(t)
    if not np.any(ok):
        raise GeometryError("the camera sees no part of the object")
    normals = hits["primitive_normals"].numpy().astype(float)[ok]
    dirs, t = dirs[ok], t[ok]
    flip = np.einsum("ij,ij->i", normals, dirs) > 0
    normals[flip] *= -1.0
    t_noisy = t + rng.normal(0.0, camera.noise_sigma, t.shape) * t**2
    points = np.asarray(camera.position, float) + dirs * t_noisy[:, None]
    if max_points is not None and len(points) > max_points:
        keep = rng.choice(len(points), max_points, replace=False)
        points, normals = points[keep], normals[keep]
    return ViewCloud(points, normals)


def in_view(camera: Camera, point: FloatArray) -> bool:
    """True if the world ``point`` (3,) falls inside the camera's image."""
    p_optical = camera.T_world_optical.inverse().apply(np.asarray(point, float))
    if p_optical[2] <= 0:
        return False
    return bool(camera.pinhole.in_image(camera.pinhole.project(p_optical))[0])


def region_visible(
    mesh: trimesh.Trimesh,
    T_world_object: SE3,
    camera: Camera,
    position_object: FloatArray,
    normal_object: FloatArray,
    tolerance: float = 0.005,
    max_incidence: float = np.deg2rad(75.0),
) -> bool:
    """True if the camera sees the surface point ``position_object`` (object frame) unoccluded,
    at an incidence below ``max_incidence`` [rad] to its ``normal_object``.
    """
    p = T_world_object.apply(position_object)
    n = T_world_object.apply_direction(normal_object)
    ray = p - np.asarray(camera.position, float)
    dist = float(np.linalg.norm(ray))
    ray /= dist
    if float(-ray @ n) < np.cos(max_incidence) or not in_view(camera, p):
        return False
    scene = _raycasting_scene(mesh, T_world_object)
    query = np.hstack([camera.position, ray]).astype(np.float32)[None]
    t = float(scene.cast_rays(_tensor(query))["t_hit"].numpy()[0])
    return bool(np.isfinite(t) and t > dist - tolerance)
