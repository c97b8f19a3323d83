"""The matcher's template input, test templates cut from hand-like shapes, and scaling (eqs. 5-6).

Template frame: origin at the functional point (where the contact centre lies on the
surface), ``direction`` the unit task direction — the way a touched object moves, which is
the outward normal of the contact surface for push, pull and lift. Metres.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from toolcog.errors import ToolcogError
from toolcog.perception.cloud import check_cloud, check_normals

FloatArray = NDArray[np.float64]

TEMPLATE_VERSION = 1


@dataclass(frozen=True)
class SurfaceTemplate:
    """Contact surface of a functionality template, in the template frame.

    points (N, 3) [m] and outward unit normals (N, 3) sampled densely on the contact
    surface; direction (3,) unit task direction; name (e.g. ``push-forward``); version:
    the template format version (must equal TEMPLATE_VERSION).
    """

    points: FloatArray
    normals: FloatArray
    direction: FloatArray
    name: str
    version: int = TEMPLATE_VERSION

    def __post_init__(self) -> None:
        p = check_cloud(self.points, f"template {self.name!r} points", min_points=3)
        n = check_normals(self.normals, len(p), f"template {self.name!r} normals")
        d = np.asarray(self.direction, dtype=float).reshape(-1)
        if d.shape != (3,) or not np.all(np.isfinite(d)) or np.linalg.norm(d) < 1e-9:
            raise ToolcogError(
                f"template {self.name!r}: direction must be a finite non-zero 3-vector"
            )
        object.__setattr__(self, "points", p)
        object.__setattr__(self, "normals", n)
        object.__setattr__(self, "direction", d / np.linalg.norm(d))

    @property
    def diameter(self) -> float:
        """Largest distance [m] between two template points (bounding-box diagonal)."""
        return float(np.linalg.norm(self.points.max(axis=0) - self.points.min(axis=0)))


def check_version(template: SurfaceTemplate) -> None:
    """Raise ToolcogError when ``template`` was made for another template format version."""
    if template.version != TEMPLATE_VERSION:
        raise ToolcogError(
            f"template {template.name!r} has format version {template.version}; this toolcog "
            f"reads version {TEMPLATE_VERSION}: learn it again (toolcog learn)"
        )


def _grid(u_len: float, v_len: float, spacing: float) -> tuple[FloatArray, FloatArray]:
    u = np.arange(spacing / 2, u_len, spacing) - u_len / 2
    v = np.arange(spacing / 2, v_len, spacing) - v_len / 2
    uu, vv = np.meshgrid(u, v)
    return uu.ravel(), vv.ravel()


def flat_patch_template(
    name: str, width: float = 0.02, height: float = 0.02, spacing: float = 0.001, disc: bool = False
) -> SurfaceTemplate:
    """A flat contact patch (like the palm's flat front for a push, or the palm facing up for
    a lift): a ``width`` x ``height`` [m] rectangle, or the ellipse inside it with ``disc``, in
    the template's xy plane; normal and direction +z, origin at the patch centre.
    """
    u, v = _grid(width, height, spacing)
    if disc:
        inside = (2 * u / width) ** 2 + (2 * v / height) ** 2 <= 1.0
        u, v = u[inside], v[inside]
    points = np.column_stack([u, v, np.zeros_like(u)])
    normals = np.tile([0.0, 0.0, 1.0], (len(points), 1))
    return SurfaceTemplate(points, normals, np.array([0.0, 0.0, 1.0]), name)


def hook_template(
    name: str = "pull-back",
    contact_length: float = 0.02,
    wall_length: float = 0.03,
    fillet_radius: float = 0.02,
    width: float = 0.015,
    spacing: float = 0.001,
) -> SurfaceTemplate:
    """The inside of a curled hand (a hook): a flat contact strip (the finger pads, normal +z
    = the pull direction) joined by a concave quarter-round fillet to a wall (the palm,
    normal +x); ``width`` [m] along y. Origin at the middle of the contact strip.

    Contact strip: z = 0, x in [r, r + contact_length]; fillet: centre (r, r), radius r;
    wall: x = 0, z in [r, r + wall_length] with r = ``fillet_radius``.
    """
    r = fillet_radius
    ys = np.arange(spacing / 2, width, spacing) - width / 2
    xs = np.arange(r, r + contact_length, spacing)
    zs = np.arange(r, r + wall_length, spacing)
    angles = np.arange(0.0, np.pi / 2, spacing / max(r, 1e-9))
    curve = [np.column_stack([xs, np.zeros_like(xs)])]
    curve_n = [np.tile([0.0, 1.0], (len(xs), 1))]
    # fillet from the contact strip (angle 0 at (r, 0)) to the wall (angle pi/2 at (0, r))
    curve.append(np.column_stack([r - r * np.sin(angles), r - r * np.cos(angles)]))
    curve_n.append(np.column_stack([np.sin(angles), np.cos(angles)]))
    curve.append(np.column_stack([np.zeros_like(zs), zs]))
    curve_n.append(np.tile([1.0, 0.0], (len(zs), 1)))
    xz, nxz = np.vstack(curve), np.vstack(curve_n)
    pts = np.array([[x, y, z] for x, z in xz for y in ys])
    nrm = np.array([[nx, 0.0, nz] for nx, nz in nxz for _ in ys])
    origin = np.array([r + contact_length / 2, 0.0, 0.0])
    return SurfaceTemplate(pts - origin, nrm, np.array([0.0, 0.0, 1.0]), name)


def projected_area(points: FloatArray, direction: FloatArray, cell: float = 0.005) -> float:
    """Area [m²] of the projection of ``points`` on the plane perpendicular to ``direction``
    (A⊥ of eq. 6), by counting occupied ``cell`` x ``cell`` squares.
    """
    p = check_cloud(points)
    d = np.asarray(direction, float) / np.linalg.norm(direction)
    helper = np.array([1.0, 0, 0]) if abs(d[0]) < 0.9 else np.array([0, 1.0, 0])
    u = np.cross(d, helper)
    u /= np.linalg.norm(u)
    v = np.cross(d, u)
    uv = np.floor(np.column_stack([p @ u, p @ v]) / cell).astype(np.int64)
    return float(len(np.unique(uv, axis=0)) * cell**2)


def scale_factor(
    object_points: FloatArray, direction: FloatArray, trained_mean_area: float
) -> float:
    """k_s of eq. 6: A⊥ of the new object over the mean A⊥ of the objects used in training."""
    if not trained_mean_area > 0:
        raise ToolcogError(f"trained mean projected area must be positive, got {trained_mean_area}")
    return projected_area(object_points, direction) / trained_mean_area


def scale_template(template: SurfaceTemplate, k_s: float) -> SurfaceTemplate:
    """Eq. 5 with k_s an area ratio: lengths scale by sqrt(k_s), so the contact area scales by k_s."""
    if not (np.isfinite(k_s) and k_s > 0):
        raise ToolcogError(f"template scale k_s must be positive, got {k_s}")
    s = float(np.sqrt(k_s))
    return SurfaceTemplate(
        template.points * s, template.normals, template.direction, template.name, template.version
    )


def example_templates() -> dict[str, SurfaceTemplate]:
    """Hand-like stand-ins for the learnt templates (for tests and benchmarks), by task name:
    ``push-forward`` a 2.2 cm flat disc (a fingertip-sized patch of the palm's front),
    ``pull-back`` the inside of a curled finger (:func:`hook_template`), ``lift`` a 5 cm flat
    disc (the palm facing up)."""
    return {
        "push-forward": flat_patch_template("push-forward", 0.02, 0.02, disc=True),
        "pull-back": hook_template(
            "pull-back", contact_length=0.015, wall_length=0.02, fillet_radius=0.02, width=0.005
        ),
        "lift": flat_patch_template("lift", 0.05, 0.05, disc=True),
    }
