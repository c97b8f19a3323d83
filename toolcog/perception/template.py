"""The matcher's template input, test templates cut from hand-like shapes, and scaling (eqs. 5-6).

Template frame: origin at the functional point (where the contact centre lies on the
surface), ``direction`` the unit task direction — the way a touched object moves, which is
the outward normal of the contact surface for push, pull and lift. Metres.

A template may also carry free-space samples: points of the volume that using the
functionality needs clear of the tool itself (the room the touched object takes in front of
the contact, and the narrowness of a tool's end or blade behind it). Matching rejects a pose
that puts scene surface there.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from toolcog.errors import ToolcogError
from toolcog.functionality.objects import length_scale, size_scale
from toolcog.kinematics.poses import plane_axes, unit_vector
from toolcog.perception.cloud import check_cloud, check_normals

FloatArray = NDArray[np.float64]

TEMPLATE_VERSION = 1
PUSH_SECTORS = 16  # angular sectors of the example push template's free space
PUSH_DEEP_TOLERANCE = 10 / 16  # blocked fraction allowed of the push template's deep sectors


@dataclass(frozen=True)
class SurfaceTemplate:
    """Contact surface of a functionality template, in the template frame.

    points (N, 3) [m] and outward unit normals (N, 3) sampled densely on the contact
    surface; direction (3,) unit task direction; name (e.g. ``push-forward``); version:
    the template format version (must equal TEMPLATE_VERSION); free_points (F, 3) [m]:
    samples of the volume that must hold no scene surface (none when empty or None);
    free_groups (F,): a group label per sample (e.g. the angular sector round the task
    direction); matching counts blocked groups, a group being blocked when any of its
    samples is. None: each sample is its own group. free_sets (F,): the set of each
    sample (None: all in set 0; a group's samples share one set), and free_tolerances: per
    set, the largest fraction of its groups that may be blocked (None, or a None entry:
    the matcher's ``free_tolerance``); a pose is refused when any set is blocked beyond
    its tolerance. learnt: whether it came from the robot's own limb (toolcog learn) rather
    than a synthetic example; the matcher's parameters may differ between the two.
    """

    points: FloatArray
    normals: FloatArray
    direction: FloatArray
    name: str
    version: int = TEMPLATE_VERSION
    free_points: FloatArray | None = None
    free_groups: NDArray[np.int64] | None = None
    free_sets: NDArray[np.int64] | None = None
    free_tolerances: tuple[float | None, ...] | None = None
    learnt: bool = False

    def __post_init__(self) -> None:
        p = check_cloud(self.points, f"template {self.name!r} points", min_points=3)
        n = check_normals(self.normals, len(p), f"template {self.name!r} normals")
        d = unit_vector(self.direction, f"template {self.name!r}: direction")
        free = np.zeros((0, 3)) if self.free_points is None else self.free_points
        free = np.asarray(free, dtype=float).reshape(-1, 3) if np.size(free) else np.zeros((0, 3))
        if not np.all(np.isfinite(free)):
            raise ToolcogError(f"template {self.name!r}: free-space points must be finite")
        object.__setattr__(self, "points", p)
        object.__setattr__(self, "normals", n)
        object.__setattr__(self, "direction", d)
        if self.free_groups is None:
            groups = np.arange(len(free), dtype=np.int64)
        else:
            groups = np.asarray(self.free_groups).reshape(-1)
            if len(groups) != len(free) or not np.issubdtype(groups.dtype, np.integer):
                raise ToolcogError(
                    f"template {self.name!r}: free_groups must hold one integer per free-space "
                    f"point ({len(free)}), got {groups.shape} {groups.dtype}"
                )
        object.__setattr__(self, "free_points", free)
        object.__setattr__(self, "free_groups", groups.astype(np.int64))
        sets = np.zeros(len(free), dtype=np.int64) if self.free_sets is None else self.free_sets
        sets = np.asarray(sets).reshape(-1)
        if len(sets) != len(free) or (len(sets) and not np.issubdtype(sets.dtype, np.integer)):
            raise ToolcogError(
                f"template {self.name!r}: free_sets must hold one integer per free-space "
                f"point ({len(free)}), got {sets.shape} {sets.dtype}"
            )
        n_sets = int(sets.max()) + 1 if len(sets) else 1
        tolerances = self.free_tolerances or (None,) * n_sets
        if len(tolerances) < n_sets or sets.min(initial=0) < 0:
            raise ToolcogError(
                f"template {self.name!r}: free_tolerances needs an entry for each of its "
                f"{n_sets} free-space sets, got {len(tolerances)}"
            )
        for tol in tolerances:
            if tol is not None and not 0.0 <= tol <= 1.0:
                raise ToolcogError(
                    f"template {self.name!r}: free-space tolerances must be in [0, 1], got {tol}"
                )
        object.__setattr__(self, "free_sets", sets.astype(np.int64))
        object.__setattr__(self, "free_tolerances", tuple(tolerances))

    @property
    def free(self) -> FloatArray:
        """The free-space samples (F, 3) [m], possibly none (F = 0)."""
        assert self.free_points is not None  # set by __post_init__
        return self.free_points

    @property
    def groups(self) -> NDArray[np.int64]:
        """The group label (F,) of each free-space sample."""
        assert self.free_groups is not None  # set by __post_init__
        return self.free_groups

    @property
    def sets(self) -> NDArray[np.int64]:
        """The free-space set (F,) of each free-space sample."""
        assert self.free_sets is not None  # set by __post_init__
        return self.free_sets

    def is_flat(self, tolerance: float = np.deg2rad(10.0)) -> bool:
        """Whether every normal lies within ``tolerance`` [rad] of the mean normal."""
        mean = self.normals.mean(axis=0)
        mean /= max(float(np.linalg.norm(mean)), 1e-12)
        return bool(np.all(self.normals @ mean >= np.cos(tolerance)))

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
    wall_angle: float = np.pi / 2,
    wall_width: float | None = None,
) -> SurfaceTemplate:
    """The inside of a curled hand (a hook): a flat contact strip (the finger pads, normal +z
    = the pull direction) joined by a concave round fillet to a wall (the palm) that makes
    ``wall_angle`` [rad] with the strip (π/2: normal +x); ``width`` [m] along y (the fillet
    and wall ``wall_width``, None: the same). Origin at the middle of the contact strip.

    Contact strip: z = 0, x in [r, r + contact_length]; fillet: centre (r, r), radius r,
    turning by π − wall_angle; then the straight wall of ``wall_length``, r = ``fillet_radius``.
    """
    if not np.deg2rad(60.0) <= wall_angle <= np.deg2rad(170.0):
        raise ToolcogError(f"hook wall angle must be within 60-170°, got {np.degrees(wall_angle)}")
    r = fillet_radius
    turn = np.pi - wall_angle
    xs = np.arange(r, r + contact_length, spacing)
    angles = np.arange(0.0, turn, spacing / max(r, 1e-9))
    walls = np.arange(0.0, wall_length, spacing)
    strip = np.column_stack([xs, np.zeros_like(xs)])
    strip_n = np.tile([0.0, 1.0], (len(xs), 1))
    # fillet from the contact strip (angle 0 at (r, 0)) round the centre (r, r)
    fillet = np.column_stack([r - r * np.sin(angles), r - r * np.cos(angles)])
    fillet_n = np.column_stack([np.sin(angles), np.cos(angles)])
    end = np.array([r - r * np.sin(turn), r - r * np.cos(turn)])
    tangent = np.array([-np.cos(turn), np.sin(turn)])
    wall = end + walls[:, None] * tangent
    wall_n = np.tile([np.sin(turn), np.cos(turn)], (len(walls), 1))
    parts = [
        (strip, strip_n, width),
        (np.vstack([fillet, wall]), np.vstack([fillet_n, wall_n]), wall_width or width),
    ]
    pts, nrm = [], []
    for xz, nxz, across in parts:
        ys = np.arange(spacing / 2, across, spacing) - across / 2
        pts.append(np.array([[x, y, z] for x, z in xz for y in ys]))
        nrm.append(np.array([[nx, 0.0, nz] for nx, nz in nxz for _ in ys]))
    origin = np.array([r + contact_length / 2, 0.0, 0.0])
    return SurfaceTemplate(np.vstack(pts) - origin, np.vstack(nrm), np.array([0.0, 0.0, 1.0]), name)


def crook_template(
    name: str = "pull-back-crook",
    radius: float = 0.035,
    half_angle: float = np.deg2rad(55.0),
    tube_radius: float = 0.013,
    width: float = 0.012,
    spacing: float = 0.001,
) -> SurfaceTemplate:
    """The inside of a round crook (a finger curled round a bar): the inner face of a bent
    tube of ``tube_radius`` [m] whose inside runs round a circle of ``radius`` [m], spanning
    ±``half_angle`` [rad] along the bend and ``width`` [m] across it. Origin at the deepest
    point, where the normal is +z (the pull direction); the bend's centre is (0, 0,
    ``radius``), the width along y.
    """
    if not (0.005 <= radius <= 0.2 and 0.0 < half_angle < np.pi / 2):
        raise ToolcogError(
            f"bad crook: radius {radius} m, half angle {np.degrees(half_angle):.0f}°"
        )
    if not 0.0 < width < 2.0 * tube_radius:
        raise ToolcogError(f"crook width {width} m must be within its tube's {2 * tube_radius} m")
    theta = np.arange(-half_angle, half_angle + 1e-12, spacing / radius)
    psi_max = np.arcsin(0.5 * width / tube_radius)
    psi = np.arange(-psi_max, psi_max + 1e-12, spacing / tube_radius)
    tt, pp = np.meshgrid(theta, psi, indexing="ij")
    tt, pp = tt.ravel(), pp.ravel()
    inward = np.column_stack([-np.sin(tt), np.zeros_like(tt), np.cos(tt)])
    centre_line = np.array([0.0, 0.0, radius]) - (radius + tube_radius) * inward
    normals = np.cos(pp)[:, None] * inward + np.sin(pp)[:, None] * np.array([0.0, 1.0, 0.0])
    points = centre_line + tube_radius * normals
    return SurfaceTemplate(points, normals, np.array([0.0, 0.0, 1.0]), name)


def cylinder_samples(
    radius_in: float, radius_out: float, z_low: float, z_high: float, spacing: float
) -> FloatArray:
    """Grid samples (K, 3) [m] of the solid (hollow when ``radius_in`` > 0) cylinder around
    the template's +z axis between ``z_low`` and ``z_high``: a free-space volume."""
    if not (0.0 <= radius_in < radius_out and z_low < z_high and spacing > 0):
        raise ToolcogError(
            f"bad free-space cylinder: radii {radius_in}..{radius_out}, z {z_low}..{z_high}, "
            f"spacing {spacing}"
        )
    a = np.arange(-radius_out, radius_out + 1e-12, spacing)
    z = np.arange(z_low, z_high + 1e-12, spacing)
    xx, yy, zz = np.meshgrid(a, a, z, indexing="ij")
    r = np.hypot(xx, yy)
    inside = (r <= radius_out) & (r >= radius_in)
    return np.column_stack([xx[inside], yy[inside], zz[inside]])


def sectors(points: FloatArray, n: int) -> NDArray[np.int64]:
    """Label (K,) of the angular sector (of ``n``) round the template's +z axis of each point."""
    angle = np.arctan2(points[:, 1], points[:, 0]) + np.pi
    return np.minimum((angle / (2 * np.pi) * n).astype(np.int64), n - 1)


def with_free_space(
    template: SurfaceTemplate,
    free_points: FloatArray,
    groups: NDArray[np.int64] | None = None,
    tolerance: float | None = None,
    new_set: bool = False,
) -> SurfaceTemplate:
    """``template`` carrying the free-space samples ``free_points`` (K, 3) [m] as well, in
    ``groups`` (K,) (None: one group per sample), numbered after the template's own groups.
    With ``new_set`` they form a free-space set of their own, of which at most a
    ``tolerance`` fraction of groups may be blocked (None: the matcher's); otherwise they
    join the template's last set."""
    new = np.asarray(free_points, dtype=float).reshape(-1, 3)
    first = int(template.groups.max()) + 1 if len(template.groups) else 0
    labels = np.arange(len(new)) if groups is None else np.asarray(groups, dtype=np.int64)
    tolerances = template.free_tolerances or (None,)
    last = len(tolerances) - 1
    if new_set and len(template.free):
        tolerances, last = (*tolerances, tolerance), last + 1
    elif new_set:
        tolerances = (tolerance,)
    return SurfaceTemplate(
        template.points,
        template.normals,
        template.direction,
        template.name,
        template.version,
        np.vstack([template.free, new]),
        np.concatenate([template.groups, labels + first]),
        np.concatenate([template.sets, np.full(len(new), last, dtype=np.int64)]),
        tolerances,
        template.learnt,
    )


def projected_area(points: FloatArray, direction: FloatArray, cell: float = 0.005) -> float:
    """Area [m²] of the projection of ``points`` on the plane perpendicular to ``direction``
    (A⊥ of eq. 6), by counting occupied ``cell`` x ``cell`` squares.
    """
    p = check_cloud(points)
    u, v = plane_axes(unit_vector(direction, "projection direction"))
    uv = np.floor(np.column_stack([p @ u, p @ v]) / cell).astype(np.int64)
    return float(len(np.unique(uv, axis=0)) * cell**2)


def scale_factor(
    object_points: FloatArray, direction: FloatArray, trained_mean_area: float
) -> float:
    """k_s of eq. 6: A⊥ of the new object's points over the mean A⊥ of the training objects."""
    return size_scale(projected_area(object_points, direction), trained_mean_area)


def scale_template(template: SurfaceTemplate, k_s: float) -> SurfaceTemplate:
    """Eq. 5 with k_s an area ratio: lengths scale by sqrt(k_s), so the contact area scales by k_s."""
    s = length_scale(k_s)
    return SurfaceTemplate(
        template.points * s,
        template.normals,
        template.direction,
        template.name,
        template.version,
        template.free * s,
        template.groups,
        template.sets,
        template.free_tolerances,
        template.learnt,
    )


def example_templates() -> dict[str, SurfaceTemplate]:
    """Hand-like stand-ins for the learnt templates (for tests and benchmarks), by task name,
    each with the free space its use needs (:func:`cylinder_samples`, template frame, z along
    the task direction):

    ``push-forward`` a 2 cm flat disc (a fingertip-sized patch of the palm's front) with
    room in front of it (r < 2 cm, 0.6-2.5 cm ahead) and the tool narrow behind it: a ring
    3.4-4.5 cm out from 0.5 cm ahead to 4 cm behind, and 2.8-4.5 cm out from 4 to 6.5 cm
    behind, in PUSH_SECTORS angular sectors of which matching lets a few be blocked (a
    handle or a tine leaving the end sideways); and the same ring from 6.5 to 9 cm behind,
    a free-space set of its own, in PUSH_SECTORS sectors of which up to
    PUSH_DEEP_TOLERANCE may be blocked. A pushing end is an extremity, not a patch in the
    middle of a larger face, on a round body or on a bottle's short neck.
    ``pull-back`` the inside of a curled finger (:func:`hook_template`, a right angle, 5 mm
    wide) with room for the pulled object in front of the contact (r < 1 cm, 1.2-9 cm
    ahead: not the gap behind a mug's handle), beside it across the hook's width
    (r < 0.75 cm round y = ±3.25 cm, 1-4 cm ahead) and on its own surface continued
    across the width (y = ±3 and ±3.5 cm, :func:`with_bar_free_space`): not the inside of a
    cup.
    ``lift`` a 5 cm flat disc (the palm facing up) with room above it (r < 4.5 cm, 1.5-5 cm
    up) and none of the tool below it (1-4 cm down): a lifting blade is thin.
    """
    push = flat_patch_template("push-forward", 0.02, 0.02, disc=True)
    near = np.vstack(
        [
            cylinder_samples(0.0, 0.02, 0.006, 0.025, 0.006),
            cylinder_samples(0.034, 0.045, -0.04, 0.005, 0.006),
            cylinder_samples(0.028, 0.045, -0.065, -0.04, 0.006),
        ]
    )
    push = with_free_space(push, near, sectors(near, PUSH_SECTORS))
    # deeper behind, a set of its own: a bottle's body round its short neck blocks all of
    # its sectors, a rake's tines and handle or a T's shaft only a few
    deep = cylinder_samples(0.028, 0.045, -0.09, -0.065, 0.006)
    push = with_free_space(push, deep, sectors(deep, PUSH_SECTORS), PUSH_DEEP_TOLERANCE, True)
    pull = with_bar_free_space(_example_hook("pull-back", np.deg2rad(90.0), 0.005), (0.03, 0.035))
    lift = flat_patch_template("lift", 0.05, 0.05, disc=True)
    lift = with_free_space(
        lift,
        np.vstack(
            [
                cylinder_samples(0.0, 0.045, 0.015, 0.05, 0.005),
                cylinder_samples(0.0, 0.045, -0.04, -0.01, 0.005),
            ]
        ),
    )
    return {"push-forward": push, "pull-back": pull, "lift": lift}


def _example_hook(
    name: str,
    wall_angle: float,
    width: float,
    contact_length: float = 0.015,
    wall_length: float = 0.02,
    fillet_radius: float = 0.02,
    beside: bool = True,
    wall_width: float | None = None,
) -> SurfaceTemplate:
    hook = hook_template(
        name,
        contact_length=contact_length,
        wall_length=wall_length,
        fillet_radius=fillet_radius,
        width=width,
        wall_angle=wall_angle,
        wall_width=wall_width,
    )
    return with_pull_free_space(hook, beside)


def with_pull_free_space(template: SurfaceTemplate, beside: bool = True) -> SurfaceTemplate:
    """``template`` with the room a pull needs: in front of the contact for the pulled
    object (r < 1 cm, 1.2-9 cm ahead) and, with ``beside``, next to that room across the
    hook's width (r < 0.75 cm round y = ±3.25 cm, 1-4 cm ahead)."""
    room = [cylinder_samples(0.0, 0.01, 0.012, 0.09, 0.005)]
    if beside:
        # a hook is a finger, not the inside of a cup
        side = cylinder_samples(0.0, 0.0075, 0.01, 0.04, 0.005)
        room += [side + np.array([0.0, y, 0.0]) for y in (-0.0325, 0.0325)]
    return with_free_space(template, np.vstack(room))


def _example_crook(name: str, radius: float) -> SurfaceTemplate:
    """A round crook with the pull's free space, kept clear across its width."""
    crook = crook_template(name, radius)
    return with_bar_free_space(with_pull_free_space(crook), (0.025, 0.0325))


def with_bar_free_space(
    template: SurfaceTemplate, offsets: tuple[float, ...], behind: float = 0.005
) -> SurfaceTemplate:
    """``template`` (a hook whose width runs along y) with its own cross-section at y = 0
    continued across the width, at y = ±``offsets`` [m], on the surface and ``behind`` [m]
    behind it, as free space: a hook is a bar bent round, not the inside of a cup or a pipe,
    whose surface goes on across the width."""
    section = np.abs(template.points[:, 1]) < 1e-3
    points, normals = template.points[section], template.normals[section]
    # one sample per 5 mm of the cross-section is enough for voxel-sized occupancy
    keep = np.unique(np.floor(points / 0.005).astype(np.int64), axis=0, return_index=True)[1]
    points, normals = points[keep], normals[keep]
    layers = np.vstack([points, points - behind * normals])
    bar = [layers + np.array([0.0, y, 0.0]) for o in offsets for y in (-o, o)]
    return with_free_space(template, np.vstack(bar))


def example_template_sets() -> dict[str, list[SurfaceTemplate]]:
    """The example templates by task name, with two more pull templates next to the
    right-angled hook; a cloud's candidates for a task are those of all its templates.

    ``pull-back-open`` an open hook (120°, 2.5 cm straight legs round a 1.5 cm fillet): a
    flat blade bent back from a flat shaft, as on a hockey stick. Its contact leg is 3 cm
    wide, which a bottle's neck (under 3 cm across) cannot hold, its wall 1 cm, which fits
    on a shaft's side at many heights; room in front of the contact only.
    ``pull-back-crook`` the inside of a round crook (:func:`crook_template`: 3.5 cm bend,
    ±55°, on a 1.3 cm tube, 1.2 cm wide), as on a cane or an umbrella, with the pull's free
    space and its own surface continued across its width kept clear
    (:func:`with_bar_free_space`, ±2.5 and ±3.25 cm): not a cup's inner wall.
    """
    sets = {name: [t] for name, t in example_templates().items()}
    sets["pull-back"].append(
        _example_hook("pull-back-open", np.deg2rad(120.0), 0.03, 0.025, 0.025, 0.015, False, 0.01)
    )
    sets["pull-back"].append(_example_crook("pull-back-crook", 0.035))
    return sets
