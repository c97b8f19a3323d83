"""A planar pushing task (paper Sec. 4.5): object, target, obstacles and channel walls.

World frame: the planar arm's base at the origin, x towards the table; metres.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from numpy.typing import NDArray
from pydantic import BaseModel, ConfigDict, Field, FiniteFloat

from toolcog.config import parse_model, read_yaml
from toolcog.errors import GeometryError
from toolcog.limits import MAX_WORKSPACE_M, check_range, check_workspace_point
from toolcog.planar.geometry2d import point_segment_distance

FloatArray = NDArray[np.float64]


@dataclass(frozen=True)
class Circle:
    """A disc in the world frame: centre (2,) [m] and radius [m]."""

    centre: FloatArray
    radius: float


@dataclass(frozen=True)
class PlanarTask:
    """Push ``object`` until its centre is at ``target`` (2,) [m], avoiding the rest.

    walls: (W, 4) channel wall segments [x0, y0, x1, y1] [m].
    """

    name: str
    object: Circle
    target: FloatArray
    obstacles: tuple[Circle, ...] = ()
    walls: FloatArray = field(default_factory=lambda: np.zeros((0, 4)))

    @property
    def obstacle_centres(self) -> FloatArray:
        return np.array([o.centre for o in self.obstacles]).reshape(-1, 2)

    @property
    def obstacle_radii(self) -> FloatArray:
        return np.array([o.radius for o in self.obstacles], dtype=float)


class _CircleFile(BaseModel):
    model_config = ConfigDict(extra="forbid")
    position: tuple[FiniteFloat, FiniteFloat]
    radius: FiniteFloat = Field(gt=0.0)


class _ChannelFile(BaseModel):
    model_config = ConfigDict(extra="forbid")
    walls: list[tuple[FiniteFloat, FiniteFloat, FiniteFloat, FiniteFloat]] = Field(min_length=1)


class _TaskFile(BaseModel):
    """The planar task YAML (README, "File formats")."""

    model_config = ConfigDict(extra="forbid")
    name: str | None = None
    object: _CircleFile
    target: tuple[FiniteFloat, FiniteFloat]
    obstacles: list[_CircleFile] = Field(default_factory=list)
    channel: _ChannelFile | None = None


def parse_task(data: object, name: str = "task", source: str = "<task>") -> PlanarTask:
    """Validate a parsed task mapping and check its geometry is possible."""
    spec = parse_model(_TaskFile, data, source)
    _check_workspace(spec, source)
    task = PlanarTask(
        name=spec.name or name,
        object=Circle(np.array(spec.object.position, dtype=float), spec.object.radius),
        target=np.array(spec.target, dtype=float),
        obstacles=tuple(
            Circle(np.array(o.position, dtype=float), o.radius) for o in spec.obstacles
        ),
        walls=np.array(spec.channel.walls if spec.channel else [], dtype=float).reshape(-1, 4),
    )
    check_task_geometry(task, source)
    return task


def _check_workspace(spec: _TaskFile, source: str) -> None:
    """Every position and radius within the arm's workspace (toolcog.limits), before any work:
    the work of a push grows with its length."""
    circles = [("object", spec.object)] + [
        (f"obstacles.{i}", o) for i, o in enumerate(spec.obstacles)
    ]
    for name, circle in circles:
        check_workspace_point(f"{source}: {name}.position", circle.position)
        check_range(f"{source}: {name}.radius", circle.radius, high=MAX_WORKSPACE_M, why="metres")
    check_workspace_point(f"{source}: target", spec.target)
    for i, wall in enumerate(spec.channel.walls if spec.channel else []):
        check_workspace_point(f"{source}: channel.walls.{i}", wall)


def load_task(path: str | Path) -> PlanarTask:
    """Load a planar task YAML file."""
    path = Path(path)
    return parse_task(read_yaml(path), path.stem, str(path))


def check_task_geometry(task: PlanarTask, source: str) -> None:
    """Raise GeometryError when the object or target overlaps an obstacle or a wall."""
    obj = task.object
    if np.linalg.norm(task.target - obj.centre) < 1e-6:
        raise GeometryError(f"{source}: the object is already at the target")
    for i, obstacle in enumerate(task.obstacles):
        gap = obj.radius + obstacle.radius
        if np.linalg.norm(obj.centre - obstacle.centre) < gap:
            raise GeometryError(f"{source}: the object overlaps obstacle {i}")
        if np.linalg.norm(task.target - obstacle.centre) < gap:
            raise GeometryError(
                f"{source}: the target is inside obstacle {i} (with the object's radius)"
            )
    for i, wall in enumerate(task.walls):
        if np.linalg.norm(wall[2:] - wall[:2]) < 1e-9:
            raise GeometryError(f"{source}: channel wall {i} has zero length")
        for what, point in (("object", obj.centre), ("target", task.target)):
            if point_segment_distance(point, wall[:2], wall[2:]) < obj.radius:
                raise GeometryError(f"{source}: the {what} overlaps channel wall {i}")
