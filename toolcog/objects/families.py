"""Randomised families of tools and distractors, wider than the shapes the templates were tuned on.

Each family draws one :class:`~toolcog.objects.library.ObjectModel` from a generator, lying
on its side in the object frame (z up from z = 0, the handle along +x from the origin), with
its true regions:

* ``hook``: a bar 1-5 cm thick (square or round), a 30-50 cm shaft and a 4-15 cm leg at
  60-120° to it; pull region: the leg's inner face.
* ``crook``: a round shaft bent round a crook of 2-8 cm radius (tube 1-2.5 cm thick);
  pull region: the crook's deepest inner point.
* ``l_shape``, ``t_shape``: the library's L and T tools, every size drawn within 0.5-2x
  its default (other proportions); their push and pull regions.
* distractors ``cup``, ``bottle``, ``ball``, ``box`` (the library's, sizes 0.6-1.4x) and
  ``plate`` (a flat plate 15-30 cm across, 0.8-2 cm thick): no regions.

Metres, radians.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
import trimesh

from toolcog.kinematics.poses import unit_vector
from toolcog.objects import shapes
from toolcog.objects.library import (
    FunctionalRegion,
    ObjectModel,
    load_params,
    make_object,
)

FloatArray = np.ndarray


def _bar(start: FloatArray, end: FloatArray, thickness: float, round_bar: bool) -> trimesh.Trimesh:
    """A straight bar from ``start`` to ``end`` (3,) [m] in a horizontal plane, ``thickness``
    across, square or round, overlapping by half a thickness at each end to join its neighbours."""
    d = unit_vector(end - start, "bar direction")
    a, b = start - 0.5 * thickness * d, end + 0.5 * thickness * d
    if round_bar:
        return shapes.sweep(shapes.circle_profile(thickness / 2, 20), [a, b])
    length = float(np.linalg.norm(b - a))
    return shapes.box(
        [length, thickness, thickness], (a + b) / 2, yaw=float(np.arctan2(d[1], d[0]))
    )


def draw_hook(rng: np.random.Generator) -> ObjectModel:
    """A ``hook``: see the module docstring."""
    t = float(rng.uniform(0.01, 0.05))
    shaft = float(rng.uniform(0.30, 0.50))
    leg = float(rng.uniform(0.04, 0.15))
    angle = float(rng.uniform(np.deg2rad(60), np.deg2rad(120)))
    round_bar = bool(rng.integers(2))
    z = t / 2
    corner = np.array([shaft, 0.0, z])
    # the leg leaves the shaft's end at ``angle`` to the shaft (pointing back along it below 90°)
    u = np.array([np.cos(np.pi - angle), np.sin(np.pi - angle), 0.0])
    tip = corner + leg * u
    mesh = shapes.merge(
        [_bar(np.array([0.0, 0.0, z]), corner, t, round_bar), _bar(corner, tip, t, round_bar)]
    )
    inner = np.array([-u[1], u[0], 0.0])  # the leg's inner normal, towards the shaft side
    # the inner face runs from where it meets the shaft's side to the tip
    start = t / 2 / max(np.sin(angle), 1e-6) + t / 2 * abs(np.cos(angle)) / max(np.sin(angle), 1e-6)
    start = min(start, 0.8 * leg)
    mid = corner + inner * t / 2 + u * (start + leg) / 2
    region = FunctionalRegion(
        "pull", mid, inner, u, half_length=(leg - start) / 2, half_width=t / 2 * 0.8
    )
    params = {"thickness": t, "shaft": shaft, "leg": leg, "angle": angle, "round": float(round_bar)}
    return ObjectModel("hook", "tool", mesh, (region,), params)


def draw_crook(rng: np.random.Generator) -> ObjectModel:
    """A ``crook``: see the module docstring."""
    bend = float(rng.uniform(0.02, 0.08))
    tube = float(rng.uniform(0.005, min(0.0125, 0.6 * bend)))
    shaft = float(rng.uniform(0.30, 0.50))
    tip = float(rng.uniform(0.0, 1.0)) * bend
    z = tube
    arc = shapes.arc_path([shaft, bend, z], bend, -np.pi / 2, np.pi / 2, 28)
    path = np.vstack([[0.0, 0.0, z], arc[1:], [shaft - tip - 1e-3, 2 * bend, z]])
    mesh = shapes.sweep(shapes.circle_profile(tube, 20), path)
    deepest = np.array([shaft + bend - tube, bend, z])
    region = FunctionalRegion("pull", deepest, np.array([-1.0, 0.0, 0.0]))
    params = {"bend": bend, "tube": tube, "shaft": shaft, "tip": tip}
    return ObjectModel("crook", "tool", mesh, (region,), params)


def _scaled(name: str, rng: np.random.Generator, low: float, high: float) -> ObjectModel:
    """The library object ``name`` with every size parameter scaled by U(low, high)."""
    params = load_params(name)
    return make_object(name, {k: v * float(rng.uniform(low, high)) for k, v in params.items()})


def draw_plate(rng: np.random.Generator) -> ObjectModel:
    """A ``plate``: see the module docstring."""
    e = [
        float(rng.uniform(0.15, 0.30)),
        float(rng.uniform(0.15, 0.30)),
        float(rng.uniform(0.008, 0.02)),
    ]
    return ObjectModel("plate", "distractor", shapes.box(e, [0, 0, e[2] / 2]), (), {})


FAMILIES: dict[str, Callable[[np.random.Generator], ObjectModel]] = {
    "hook": draw_hook,
    "crook": draw_crook,
    "l_shape": lambda rng: _scaled("l_tool", rng, 0.5, 2.0),
    "t_shape": lambda rng: _scaled("t_tool", rng, 0.5, 2.0),
    "cup": lambda rng: _scaled("mug", rng, 0.6, 1.4),
    "bottle": lambda rng: _scaled("bottle", rng, 0.6, 1.4),
    "ball": lambda rng: _scaled("ball", rng, 0.6, 1.4),
    "box": lambda rng: _scaled("box", rng, 0.6, 1.4),
    "plate": draw_plate,
}
DISTRACTOR_FAMILIES = ("cup", "bottle", "ball", "box", "plate")


def draw_family(family: str, rng: np.random.Generator) -> ObjectModel:
    """One member of ``family`` (a key of :data:`FAMILIES`), drawn by ``rng``."""
    from toolcog.errors import ToolcogError

    if family not in FAMILIES:
        raise ToolcogError(f"unknown object family {family!r}; families: {', '.join(FAMILIES)}")
    return FAMILIES[family](rng)
