"""The tabletop scene of the tool-use task (paper Sec. 4.6, Tables S2-S4) and its file.

A scene file (``config/scenes/*.yaml``) places the object (a yellow cylinder), the target
disc and the obstacles on the table, and names the library objects hung on the rack::

    name: s3_trial1            # optional, default: the file's stem
    object: [0.78, 0.28]       # [x, y] of the object's centre
    target: [1.07, -0.03]      # [x, y] of the target disc's centre
    obstacles: [[0.94, 0.16]]  # optional, [x, y] of each obstacle's centre
    rack: [l_tool, umbrella, mug, bottle]
    task: push                 # optional: push | pull (default: default_motion)
    seed: 3                    # optional

World frame of Tables S2-S4: origin at the robot's base joint, x towards the table, y to
the robot's left; metres. Every object must stand fully on the table top of the layout
given (:class:`~toolcog.layout.WorldLayout` in the simulated world), the target must lie on
it, and nothing may overlap (the object with an obstacle, an obstacle with another, the
target with an obstacle widened by the object's radius).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Annotated, Any, Literal

import numpy as np
from pydantic import BaseModel, ConfigDict, Field, FiniteFloat

from toolcog.config import did_you_mean, parse_model, read_yaml
from toolcog.errors import ConfigError, GeometryError
from toolcog.kinematics.poses import FloatArray
from toolcog.limits import MAX_SEED
from toolcog.motion.planning_scene import TabletopLayout
from toolcog.objects.library import OBJECT_NAMES
from toolcog.planar.task import Circle, PlanarTask, check_task_geometry

#: The object: a cylinder 0.08 m across and 0.1 m high (Sec. 4.6) [m].
OBJECT_RADIUS = 0.04
OBJECT_HEIGHT = 0.10
#: The target: a red disc 0.05 m across [m].
TARGET_RADIUS = 0.025
#: An obstacle: a cylinder 0.04 m across and 0.15 m high [m].
OBSTACLE_RADIUS = 0.02
OBSTACLE_HEIGHT = 0.15
#: Most obstacles in one scene (the paper's have one; via points go round one only).
MAX_OBSTACLES = 8
#: Most objects on the rack.
MAX_RACK = 16

Motion = Literal["push", "pull"]
Point = tuple[FiniteFloat, FiniteFloat]


@dataclass(frozen=True)
class Scene:
    """One tool-use scene, world frame [m].

    Fields:
        name: the scene's name.
        object_xy: (2,) the object's centre; target_xy: (2,) the target's centre.
        obstacles_xy: (K, 2) the obstacles' centres.
        rack: library object names on the rack, in order.
        task: "push" or "pull", or None to let :func:`default_motion` decide.
        seed: the scene's seed, or None.
    """

    name: str
    object_xy: FloatArray
    target_xy: FloatArray
    obstacles_xy: FloatArray
    rack: tuple[str, ...]
    task: Motion | None = None
    seed: int | None = None

    def planar_task(self) -> PlanarTask:
        """The planar pushing problem of this scene (object, target, obstacles as discs)."""
        return PlanarTask(
            name=self.name,
            object=Circle(self.object_xy.copy(), OBJECT_RADIUS),
            target=self.target_xy.copy(),
            obstacles=tuple(Circle(o.copy(), OBSTACLE_RADIUS) for o in self.obstacles_xy),
        )

    @property
    def motion(self) -> Motion:
        """The file's ``task``, or the one the geometry asks for."""
        return self.task or default_motion(self.planar_task())

    def to_mapping(self) -> dict[str, Any]:
        """The scene file's mapping (what :func:`parse_scene` reads back as this scene)."""
        data: dict[str, Any] = {
            "name": self.name,
            "object": [float(v) for v in self.object_xy],
            "target": [float(v) for v in self.target_xy],
            "obstacles": [[float(v) for v in o] for o in self.obstacles_xy],
            "rack": list(self.rack),
        }
        if self.task is not None:
            data["task"] = self.task
        if self.seed is not None:
            data["seed"] = self.seed
        return data


class _SceneFile(BaseModel):
    """The scene YAML (module docstring)."""

    model_config = ConfigDict(extra="forbid")
    name: str | None = None
    object: Point
    target: Point
    obstacles: Annotated[list[Point], Field(max_length=MAX_OBSTACLES)] = Field(default_factory=list)
    rack: Annotated[list[str], Field(min_length=1, max_length=MAX_RACK)]
    task: Motion | None = None
    seed: Annotated[int, Field(ge=0, le=MAX_SEED)] | None = None


def parse_scene(
    data: object, source: str = "<scene>", name: str = "scene", *, layout: TabletopLayout
) -> Scene:
    """Validate a parsed scene mapping; ConfigError / GeometryError name the bad field."""
    spec = parse_model(_SceneFile, data, source)
    for i, item in enumerate(spec.rack):
        if item not in OBJECT_NAMES:
            raise ConfigError(
                f"{source}: field 'rack.{i}': no library object {item!r}"
                f"{did_you_mean(item, OBJECT_NAMES, 'objects')}"
            )
    if len(set(spec.rack)) != len(spec.rack):
        raise ConfigError(f"{source}: field 'rack': an object is named twice")
    _check_on_table(layout, source, "object", spec.object, OBJECT_RADIUS)
    _check_on_table(layout, source, "target", spec.target, 0.0)
    for i, obstacle in enumerate(spec.obstacles):
        _check_on_table(layout, source, f"obstacles.{i}", obstacle, OBSTACLE_RADIUS)
    obstacles = np.array(spec.obstacles, dtype=float).reshape(-1, 2)
    for i in range(len(obstacles)):
        for j in range(i):
            if np.linalg.norm(obstacles[i] - obstacles[j]) < 2 * OBSTACLE_RADIUS:
                raise GeometryError(f"{source}: field 'obstacles.{i}' overlaps obstacles.{j}")
    scene = Scene(
        name=spec.name or name,
        object_xy=np.array(spec.object, dtype=float),
        target_xy=np.array(spec.target, dtype=float),
        obstacles_xy=obstacles,
        rack=tuple(spec.rack),
        task=spec.task,
        seed=spec.seed,
    )
    check_task_geometry(scene.planar_task(), source)
    return scene


def load_scene(path: str | Path, *, layout: TabletopLayout) -> Scene:
    """Load and check a scene YAML file."""
    path = Path(path)
    return parse_scene(read_yaml(path), str(path), path.stem, layout=layout)


def default_motion(task: PlanarTask) -> Motion:
    """ "pull" when the object must come back towards the robot, else "push".

    The rule: the path from the object to the target points back towards the robot (world
    -x, across the table's depth) more than it points sideways, i.e. within 45 degrees of
    -x: ``-dx > |dy|``. A hand or tool must then reach beyond the object and draw it in
    (the umbrella's hook, the pull-back task); otherwise it pushes from behind (the
    push-forward and push-sideways tasks).
    """
    dx, dy = task.target - task.object.centre
    return "pull" if -dx > abs(dy) else "push"


def _check_on_table(
    layout: TabletopLayout, source: str, field: str, xy: Point, radius: float
) -> None:
    """A ConfigError unless the disc at ``xy`` of ``radius`` lies on the table top."""
    cx, cy = layout.table_center
    depth, width = layout.table_size
    x_lo, x_hi = cx - depth / 2 + radius, cx + depth / 2 - radius
    y_lo, y_hi = cy - width / 2 + radius, cy + width / 2 - radius
    x, y = xy
    if not (x_lo <= x <= x_hi and y_lo <= y <= y_hi):
        raise ConfigError(
            f"{source}: field '{field}': [{x}, {y}] is off the table (its centre must lie in "
            f"x [{x_lo:.3f}, {x_hi:.3f}], y [{y_lo:.3f}, {y_hi:.3f}] m)"
        )
