"""Procedural library of unseen tool-like objects and distractors, with their true functional regions.

Object frame: the object rests on the table plane z = 0 in its natural lying pose, the tools'
handles along +x starting at x = 0; metres and radians. Every size comes from
``config/objects/<name>.yaml``; :func:`draw_variant` draws new sizes from a generator.

A :class:`FunctionalRegion` is a point, segment or flat patch on the object surface with the
outward surface normal there, which is the way a touched object moves:
``push`` the flat end faces, ``pull`` the inner face of a hook (its deepest part), ``lift`` the
whole flat floor of a pan or dustpan, or a spatula's blade, facing up.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Annotated, Literal

import numpy as np
import trimesh
from numpy.typing import NDArray
from pydantic import BaseModel, ConfigDict, Field

from toolcog.config import did_you_mean, load_model
from toolcog.errors import ConfigError
from toolcog.kinematics.poses import unit_vector
from toolcog.objects import shapes

FloatArray = NDArray[np.float64]
Task = Literal["push", "pull", "lift"]
TASKS: tuple[Task, ...] = ("push", "pull", "lift")

CONFIG_DIR = Path(__file__).resolve().parents[2] / "config" / "objects"


@dataclass(frozen=True)
class FunctionalRegion:
    """A true functional region in the object frame: a flat patch on the surface.

    position: centre (3,) [m]; normal: outward unit normal (3,); axis: unit direction in
    the patch (3,). The patch is the rectangle of ``half_length`` [m] along ``axis`` and
    ``half_width`` [m] along ``normal × axis``, grown by ``radius`` [m] in its plane: a
    point when all three are 0, a segment (a hook's inner edge) with ``half_length`` alone,
    a disc (a pan's floor) with ``radius`` alone.
    """

    task: Task
    position: FloatArray
    normal: FloatArray
    axis: FloatArray = field(default_factory=lambda: np.array([1.0, 0.0, 0.0]))
    half_length: float = 0.0
    half_width: float = 0.0
    radius: float = 0.0

    @property
    def side(self) -> FloatArray:
        """The patch's second in-plane direction, ``normal × axis`` (3,)."""
        return np.cross(self.normal, self.axis)

    def distance(self, points: FloatArray) -> FloatArray:
        """Distance [m] from points (..., 3) to the region's patch."""
        rel = np.asarray(points, dtype=float) - self.position
        along = np.clip(rel @ self.axis, -self.half_length, self.half_length)
        across = np.clip(rel @ self.side, -self.half_width, self.half_width)
        height = rel @ self.normal
        in_plane = rel - height[..., None] * self.normal
        in_plane -= along[..., None] * self.axis + across[..., None] * self.side
        spread = np.maximum(np.linalg.norm(in_plane, axis=-1) - self.radius, 0.0)
        return np.hypot(spread, height)

    def transformed(self, rotation: FloatArray, translation: FloatArray) -> FunctionalRegion:
        """The region expressed in another frame (``rotation`` (3, 3), ``translation`` (3,))."""
        return dataclasses.replace(
            self,
            position=rotation @ self.position + translation,
            normal=rotation @ self.normal,
            axis=rotation @ self.axis,
        )


@dataclass(frozen=True)
class ObjectModel:
    """A procedural object: its mesh and true functional regions, both in the object frame."""

    name: str
    category: Literal["tool", "distractor"]
    mesh: trimesh.Trimesh
    regions: tuple[FunctionalRegion, ...]
    params: dict[str, float]

    def regions_for(self, task: Task) -> tuple[FunctionalRegion, ...]:
        return tuple(r for r in self.regions if r.task == task)


def _region(
    task: Task,
    position: list[float],
    normal: list[float],
    axis: list[float] | None = None,
    half_length: float = 0.0,
    half_width: float = 0.0,
    radius: float = 0.0,
) -> FunctionalRegion:
    n = np.asarray(normal, dtype=float)
    a = np.asarray(axis if axis is not None else [1.0, 0.0, 0.0], dtype=float)
    return FunctionalRegion(
        task,
        np.asarray(position, float),
        unit_vector(n, f"{task} region normal"),
        unit_vector(a, f"{task} region axis"),
        half_length,
        half_width,
        radius,
    )


Built = tuple[trimesh.Trimesh, list[FunctionalRegion]]


def _l_tool(p: dict[str, float]) -> Built:
    big, short, w, t = p["long_length"], p["short_length"], p["width"], p["thickness"]
    mesh = shapes.merge(
        [
            shapes.box([big, w, t], [big / 2, 0, t / 2]),
            shapes.box([w, short, t], [big - w / 2, w / 2 + short / 2, t / 2]),
        ]
    )
    regions = [
        _region("push", [0, 0, t / 2], [-1, 0, 0]),
        _region("push", [big - w / 2, w / 2 + short, t / 2], [0, 1, 0]),
        _region(
            "pull", [big - w, w / 2 + short / 2, t / 2], [-1, 0, 0], [0, 1, 0], short / 2, t / 2
        ),
    ]
    return mesh, regions


def _stick(p: dict[str, float]) -> Built:
    r, length = p["radius"], p["length"]
    mesh = shapes.cylinder_x(r, [0, 0, r], length)
    regions = [
        _region("push", [0, 0, r], [-1, 0, 0]),
        _region("push", [length, 0, r], [1, 0, 0]),
    ]
    return mesh, regions


def _j_handle(
    shaft_end: float, z: float, bend: float, tube: float, tip: float
) -> tuple[trimesh.Trimesh, FunctionalRegion]:
    """A J-shaped hook continuing a shaft along +x and curving towards +y, and its crook."""
    arc = shapes.arc_path([shaft_end, bend, z], bend, -np.pi / 2, np.pi / 2, 28)
    path = np.vstack([arc, [shaft_end - tip, 2 * bend, z]])
    mesh = shapes.sweep(shapes.circle_profile(tube, 20), path)
    crook = _region("pull", [shaft_end + bend - tube, bend, z], [-1, 0, 0])
    return mesh, crook


def _umbrella(p: dict[str, float]) -> Built:
    z = p["canopy_radius"]
    length = p["shaft_length"]
    handle, crook = _j_handle(
        length, z, p["handle_bend_radius"], p["handle_radius"], p["handle_tip"]
    )
    mesh = shapes.merge(
        [
            shapes.cylinder_x(p["shaft_radius"], [0, 0, z], length),
            shapes.cylinder_x(z, [p["canopy_start"], 0, z], p["canopy_length"]),
            handle,
        ]
    )
    return mesh, [crook]


def _cane(p: dict[str, float]) -> Built:
    r, length = p["shaft_radius"], p["shaft_length"]
    handle, crook = _j_handle(length, r, p["handle_bend_radius"], r, p["handle_tip"])
    mesh = shapes.merge([shapes.cylinder_x(r, [0, 0, r], length), handle])
    return mesh, [crook, _region("push", [0, 0, r], [-1, 0, 0])]


def _hockey_stick(p: dict[str, float]) -> Built:
    length, w, hs = p["shaft_length"], p["shaft_width"], p["shaft_height"]
    bl, bt, bh, phi = p["blade_length"], p["blade_thickness"], p["blade_height"], p["blade_angle"]
    d = np.array([np.cos(phi), np.sin(phi), 0.0])
    n_in = np.array([-np.sin(phi), np.cos(phi), 0.0])
    start = np.array([length - w / 2, 0.0, 0.0])
    # the blade is inset by half the shaft width so both parts join without a gap
    inner_start = start + d * (w / 2)
    mesh = shapes.merge(
        [
            shapes.box([length, w, hs], [length / 2, 0, hs / 2]),
            shapes.box([bl, bt, bh], start + d * bl / 2 + [0, 0, bh / 2], yaw=phi),
        ]
    )
    inner_mid = inner_start + d * (bl - w / 2) / 2 + n_in * bt / 2 + [0, 0, bh / 2]
    regions = [
        _region("push", [0, 0, hs / 2], [-1, 0, 0]),
        _region("push", list(start + d * bl + [0, 0, bh / 2]), list(d)),
        # the blade's whole inner face, along the blade and up its height
        _region("pull", list(inner_mid), list(n_in), list(d), (bl - w / 2) / 2, bh / 2),
    ]
    return mesh, regions


def _t_tool(p: dict[str, float]) -> Built:
    length, w, t, bar, bw = (
        p["shaft_length"],
        p["width"],
        p["thickness"],
        p["bar_length"],
        p["bar_width"],
    )
    mesh = shapes.merge(
        [
            shapes.box([length, w, t], [length / 2, 0, t / 2]),
            shapes.box([bw, bar, t], [length + bw / 2, 0, t / 2]),
        ]
    )
    half = (bar / 2 - w / 2) / 2
    mid = w / 2 + half
    regions = [
        _region("push", [0, 0, t / 2], [-1, 0, 0]),
        _region("push", [length + bw / 2, bar / 2, t / 2], [0, 1, 0]),
        _region("push", [length + bw / 2, -bar / 2, t / 2], [0, -1, 0]),
        _region("pull", [length, mid, t / 2], [-1, 0, 0], [0, 1, 0], half, t / 2),
        _region("pull", [length, -mid, t / 2], [-1, 0, 0], [0, 1, 0], half, t / 2),
    ]
    return mesh, regions


def _rake(p: dict[str, float]) -> Built:
    length, hr = p["handle_length"], p["handle_radius"]
    hd, hw, hh = p["head_depth"], p["head_width"], p["head_height"]
    tl, tw, n = p["tine_length"], p["tine_width"], round(p["tine_count"])
    z = hh / 2
    parts = [
        shapes.cylinder_x(hr, [0, 0, z], length + hd / 2),
        shapes.box([hd, hw, hh], [length + hd / 2, 0, z]),
    ]
    for y in np.linspace(-hw / 2 + tw / 2, hw / 2 - tw / 2, max(n, 2)):
        parts.append(shapes.box([tl, tw, hh * 0.6], [length + hd + tl / 2, y, hh * 0.3]))
    half = (hw / 2 - hr) / 2
    mid = hr + half
    regions = [
        _region("push", [length + hd / 2, hw / 2, z], [0, 1, 0]),
        _region("push", [length + hd / 2, -hw / 2, z], [0, -1, 0]),
        _region("pull", [length, mid, z], [-1, 0, 0], [0, 1, 0], half, hh / 2),
        _region("pull", [length, -mid, z], [-1, 0, 0], [0, 1, 0], half, hh / 2),
    ]
    return shapes.merge(parts), regions


def _dustpan(p: dict[str, float], pitch: float) -> Built:
    depth, width, ft = p["floor_depth"], p["floor_width"], p["floor_thickness"]
    wt, bh, sh = p["wall_thickness"], p["back_height"], p["side_height"]
    hl, hr = p["handle_length"], p["handle_radius"]
    start = np.array([-wt, 0.0, bh * 0.8])
    end = start + hl * np.array([-np.cos(pitch), 0.0, np.sin(pitch)])
    parts = [
        shapes.box([depth, width, ft], [depth / 2, 0, ft / 2]),
        shapes.box([wt, width, bh], [-wt / 2, 0, bh / 2]),
        shapes.box([depth, wt, sh], [depth / 2, width / 2 - wt / 2, sh / 2]),
        shapes.box([depth, wt, sh], [depth / 2, -width / 2 + wt / 2, sh / 2]),
        shapes.sweep(shapes.circle_profile(hr, 16), [start, end]),
    ]
    # the floor between the back wall and the side walls
    floor = _region("lift", [depth / 2, 0, ft], [0, 0, 1], [1, 0, 0], depth / 2, width / 2 - wt)
    return shapes.merge(parts), [floor]


def _dustpan_a(p: dict[str, float]) -> Built:
    return _dustpan(p, 0.0)


def _dustpan_b(p: dict[str, float]) -> Built:
    return _dustpan(p, p["handle_pitch"])


def _frying_pan(p: dict[str, float]) -> Built:
    r, bt, wh, wt = p["radius"], p["bottom_thickness"], p["wall_height"], p["wall_thickness"]
    hl, hw, ht = p["handle_length"], p["handle_width"], p["handle_thickness"]
    parts = [
        shapes.vertical_cylinder(r, bt, [0, 0, 0]),
        shapes.vertical_tube(r - wt, r, wh, [0, 0, 0]),
        shapes.box([hl, hw, ht], [-r - hl / 2 + wt, 0, wh * 0.75]),
    ]
    return shapes.merge(parts), [_region("lift", [0, 0, bt], [0, 0, 1], radius=r - wt)]


def _spatula(p: dict[str, float]) -> Built:
    hl, hw, ht = p["handle_length"], p["handle_width"], p["handle_thickness"]
    bl, bw, bt = p["blade_length"], p["blade_width"], p["blade_thickness"]
    parts = [
        shapes.box([hl, hw, ht], [hl / 2, 0, ht / 2]),
        shapes.box([bl, bw, bt], [hl + bl / 2, 0, bt / 2]),
    ]
    blade = _region("lift", [hl + bl / 2, 0, bt], [0, 0, 1], [1, 0, 0], bl / 2, bw / 2)
    return shapes.merge(parts), [blade]


def _ball(p: dict[str, float]) -> Built:
    r = p["radius"]
    mesh = trimesh.creation.icosphere(subdivisions=3, radius=r)
    mesh.apply_translation([0, 0, r])
    return mesh, []


def _mug(p: dict[str, float]) -> Built:
    r, h, wall = p["radius"], p["height"], p["wall_thickness"]
    bend, tube = p["handle_bend_radius"], p["handle_tube_radius"]
    a = np.linspace(-np.pi / 2, np.pi / 2, 20)
    path = np.column_stack(
        [r - tube + bend * np.cos(a), np.zeros_like(a), h / 2 + bend * np.sin(a)]
    )
    parts = [
        shapes.vertical_cylinder(r, wall, [0, 0, 0]),
        shapes.vertical_tube(r - wall, r, h, [0, 0, 0]),
        shapes.sweep(shapes.circle_profile(tube, 12), path, up=(0.0, 1.0, 0.0)),
    ]
    return shapes.merge(parts), []


def _bottle(p: dict[str, float]) -> Built:
    r, bh, sh = p["radius"], p["body_height"], p["shoulder_height"]
    nr, nh = p["neck_radius"], p["neck_height"]
    outline = np.array(
        [[0, 0], [r, 0], [r, bh], [nr, bh + sh], [nr, bh + sh + nh], [0, bh + sh + nh]]
    )
    return trimesh.creation.revolve(outline, sections=40), []


def _box(p: dict[str, float]) -> Built:
    e = [p["length"], p["width"], p["height"]]
    return shapes.box(e, [0, 0, e[2] / 2]), []


BUILDERS: dict[str, tuple[Literal["tool", "distractor"], Callable[[dict[str, float]], Built]]] = {
    "l_tool": ("tool", _l_tool),
    "umbrella": ("tool", _umbrella),
    "stick": ("tool", _stick),
    "hockey_stick": ("tool", _hockey_stick),
    "t_tool": ("tool", _t_tool),
    "rake": ("tool", _rake),
    "cane": ("tool", _cane),
    "dustpan_a": ("tool", _dustpan_a),
    "dustpan_b": ("tool", _dustpan_b),
    "frying_pan": ("tool", _frying_pan),
    "spatula": ("tool", _spatula),
    "ball": ("distractor", _ball),
    "mug": ("distractor", _mug),
    "bottle": ("distractor", _bottle),
    "box": ("distractor", _box),
}
OBJECT_NAMES: tuple[str, ...] = tuple(BUILDERS)
TOOL_NAMES = tuple(n for n, (c, _) in BUILDERS.items() if c == "tool")
DISTRACTOR_NAMES = tuple(n for n, (c, _) in BUILDERS.items() if c == "distractor")


PositiveSize = Annotated[float, Field(strict=True, gt=0)]


class ObjectFile(BaseModel):
    """``config/objects/<name>.yaml``: the object's default parameters [m, rad], each > 0."""

    model_config = ConfigDict(extra="forbid")

    params: dict[str, PositiveSize]


def load_params(name: str, config_dir: Path | None = None) -> dict[str, float]:
    """Default parameters of object ``name`` from ``<config_dir>/<name>.yaml`` [m, rad]."""
    if name not in BUILDERS:
        raise ConfigError(f"unknown object {name!r}{did_you_mean(name, BUILDERS, 'objects')}")
    path = (config_dir or CONFIG_DIR) / f"{name}.yaml"
    return {key: float(value) for key, value in load_model(ObjectFile, path).params.items()}


def make_object(
    name: str, overrides: dict[str, float] | None = None, config_dir: Path | None = None
) -> ObjectModel:
    """Build object ``name`` from its YAML defaults, with some parameters overridden."""
    params = load_params(name, config_dir)
    for key, value in (overrides or {}).items():
        if key not in params:
            raise ConfigError(
                f"object {name!r} has no parameter {key!r}{did_you_mean(key, params, 'parameters')}"
            )
        if not np.isfinite(value) or value <= 0:
            raise ConfigError(f"object {name!r}: parameter {key} must be positive, got {value!r}")
        params[key] = float(value)
    category, builder = BUILDERS[name]
    try:
        mesh, regions = builder(params)
    except KeyError as exc:
        raise ConfigError(f"object {name!r}: config lacks parameter {exc.args[0]!r}") from exc
    return ObjectModel(name, category, mesh, tuple(regions), params)


def draw_variant(
    name: str, rng: np.random.Generator, spread: float = 0.2, config_dir: Path | None = None
) -> ObjectModel:
    """A new variant of ``name``: each default parameter scaled by U(1 - spread, 1 + spread)."""
    if not 0.0 <= spread < 0.5:
        raise ConfigError(f"variant spread must be in [0, 0.5), got {spread}")
    params = load_params(name, config_dir)
    scaled = {k: v * float(rng.uniform(1.0 - spread, 1.0 + spread)) for k, v in params.items()}
    return make_object(name, scaled, config_dir)
