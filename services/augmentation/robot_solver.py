"""The full-robot augmentation's core in the service: read a request's trees into the
library's dataclasses (checked), keep the robots built, and run the library's searches.

A robot (:class:`~toolcog.tooluse.tooluse_robot.ToolUseRobot`) takes seconds to build, so
one is built per (robot, layout, fixtures) and kept, and its copy among a task's
obstacles (``with_obstacles``) is kept per obstacle set. Perceived tools are kept by
content, so a tool asked about again (the next task, a re-plan) is the same object, and
the robot's per-tool cache (keyed by the tool object) hits instead of growing.

The robot's modules (Coal and Pinocchio, and OMPL and trimesh through the planning scene)
are imported on first use, so this module loads on a planar-only worker.
"""

from __future__ import annotations

import hashlib
import json
import threading
import time
from collections import OrderedDict
from collections.abc import Callable, Hashable, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, Generic, TypeVar

import numpy as np

from toolcog.errors import ToolcogError
from toolcog.kinematics.poses import SE3, FloatArray
from toolcog.kinematics.robot_config import RobotConfig, load_robot_config
from toolcog.layout import WorldLayout
from toolcog.limits import MAX_CLOUD_POINTS, check_cloud_extent, check_workspace_point
from toolcog.messages.sim import FixtureBox, planning_boxes
from toolcog.messages.tooluse import RobotToolResult
from toolcog.messages.tree import from_tree, to_tree
from toolcog.motion.planning_scene import Box
from toolcog.planar.task import PlanarTask
from toolcog.tooluse.perceived_tool import Motion, PerceivedTool

if TYPE_CHECKING:  # the robot's modules need the sim and motion extras: imported on use
    from toolcog.tooluse.rack_bodies import RackBody
    from toolcog.tooluse.tooluse_robot import ToolUseRobot

K = TypeVar("K", bound=Hashable)
V = TypeVar("V")


@dataclass(frozen=True)
class RobotWorld:
    """What a ToolUseRobot is built from: the robot's name, the layout, the fixture boxes
    (name, centre (3,), half extents (3,) [m])."""

    robot: str
    layout: WorldLayout
    fixtures: tuple[tuple[str, tuple[float, ...], tuple[float, ...]], ...]

    def boxes(self) -> list[Box]:
        """The fixtures as the pipeline's planners take them (``SapienTaskWorld.fixtures``)."""
        return [
            Box(name, tuple(2.0 * h for h in half), SE3.from_translation(centre))  # type: ignore[arg-type]
            for name, centre, half in self.fixtures
        ]


def world_of(
    robot: str, layout: dict[str, Any] | None, fixtures: Sequence[FixtureBox]
) -> RobotWorld:
    """The world of a request's fields; raises ToolcogError naming a bad layout."""
    built = WorldLayout() if layout is None else from_tree(WorldLayout, layout, "layout")
    boxes = planning_boxes(fixtures)
    return RobotWorld(
        robot,
        built,
        tuple(
            (b.name, tuple(f.centre), tuple(f.half)) for b, f in zip(boxes, fixtures, strict=True)
        ),
    )


class _Lru(Generic[K, V]):
    """At most ``size`` values by key, the least recently used dropped first; ``make``
    runs outside the lock, once per key at a time."""

    def __init__(self, size: int) -> None:
        self._size = size
        self._values: OrderedDict[K, V] = OrderedDict()
        self._lock = threading.Lock()
        self._making: dict[K, threading.Lock] = {}

    def get(self, key: K, make: Callable[[], V]) -> V:
        with self._lock:
            if key in self._values:
                self._values.move_to_end(key)
                return self._values[key]
            making = self._making.setdefault(key, threading.Lock())
        with making:
            with self._lock:
                if key in self._values:
                    return self._values[key]
            try:
                value = make()
                with self._lock:
                    self._values[key] = value
                    while len(self._values) > self._size:
                        self._values.popitem(last=False)
                return value
            finally:
                with self._lock:
                    self._making.pop(key, None)

    def values(self) -> list[V]:
        with self._lock:
            return list(self._values.values())


class RobotCache:
    """Robots built once per world, their copies per obstacle set, configs per name,
    perceived tools per content."""

    def __init__(self, worlds: int = 4, among: int = 16, tools: int = 32) -> None:
        self._robots: _Lru[RobotWorld, ToolUseRobot] = _Lru(worlds)
        self._among: _Lru[tuple[RobotWorld, Hashable], ToolUseRobot] = _Lru(among)
        self._configs: _Lru[str, RobotConfig] = _Lru(worlds)
        self._tools: _Lru[str, PerceivedTool] = _Lru(tools)
        self.builds = 0  # robots built (not found kept), for health and tests

    def config(self, name: str) -> RobotConfig:
        """The robot's configuration (``config/robots/<name>.yaml``)."""
        return self._configs.get(name, lambda: load_robot_config(name))

    def robot(self, world: RobotWorld) -> ToolUseRobot:
        """The robot in ``world`` with no task obstacles (as the pipeline builds it)."""

        from toolcog.tooluse.tooluse_robot import ToolUseRobot

        def build() -> ToolUseRobot:
            self.builds += 1
            return ToolUseRobot(self.config(world.robot), world.layout, fixtures=world.boxes())

        return self._robots.get(world, build)

    def among(self, world: RobotWorld, task: PlanarTask) -> ToolUseRobot:
        """The robot among ``task``'s obstacles (``ToolUseRobot.with_obstacles``)."""
        key = tuple((tuple(o.centre.tolist()), float(o.radius)) for o in task.obstacles)
        robot = self.robot(world)
        among = self._among.get((world, key), lambda: robot.with_obstacles(task.obstacles))
        self._forget_old_tools(robot)
        return among

    def tool(self, tree: dict[str, Any], where: str = "tool") -> PerceivedTool:
        """The perceived tool of ``tree`` (checked), the same object for the same content."""
        digest = hashlib.sha256(
            json.dumps(tree, sort_keys=True, separators=(",", ":")).encode()
        ).hexdigest()
        return self._tools.get(digest, lambda: parse_tool(tree, where))

    def _forget_old_tools(self, robot: ToolUseRobot) -> None:
        """Drop the robot's per-tool geometry of tools no longer kept (bounded memory)."""
        kept = {id(t) for t in self._tools.values()}
        for key in [k for k, (tool, _) in robot.tool_cache.items() if id(tool) not in kept]:
            robot.tool_cache.pop(key, None)


# --- reading and checking the trees ------------------------------------------------------


def _shape(array: np.ndarray, shape: tuple[int | None, ...], what: str, kind: str = "f") -> None:
    ok = array.ndim == len(shape) and all(
        s is None or s == n for s, n in zip(shape, array.shape, strict=True)
    )
    if not ok:
        dims = ", ".join("n" if s is None else str(s) for s in shape)
        raise ToolcogError(f"{what}: expected shape ({dims}), got {array.shape}")
    if array.dtype.kind not in (kind, "i" if kind == "f" else kind) or (
        kind == "f" and not np.all(np.isfinite(array))
    ):
        raise ToolcogError(f"{what}: expected finite {'numbers' if kind == 'f' else 'booleans'}")


def parse_task(tree: dict[str, Any]) -> PlanarTask:
    """The planar task of a request; raises ToolcogError naming the bad part."""
    task: PlanarTask = from_tree(PlanarTask, tree, "task")
    _shape(np.asarray(task.object.centre), (2,), "task.object.centre")
    _shape(np.asarray(task.target), (2,), "task.target")
    _shape(np.asarray(task.walls), (None, 4), "task.walls")
    circles = [("task.object", task.object)] + [
        (f"task.obstacles[{i}]", o) for i, o in enumerate(task.obstacles)
    ]
    for where, circle in circles:
        _shape(np.asarray(circle.centre), (2,), f"{where}.centre")
        if not (np.isfinite(circle.radius) and 0 < circle.radius <= 1.0):
            raise ToolcogError(f"{where}.radius must be in (0, 1] m, got {circle.radius}")
        check_workspace_point(f"{where}.centre", circle.centre)
    check_workspace_point("task.target", task.target)
    return task


def parse_tool(tree: dict[str, Any], where: str = "tool") -> PerceivedTool:
    """A perceived tool of a request; raises ToolcogError naming the bad part."""
    tool: PerceivedTool = from_tree(PerceivedTool, tree, where)
    _shape(tool.points, (None, 3), f"{where}.points")
    if not 1 <= len(tool.points) <= MAX_CLOUD_POINTS:
        raise ToolcogError(
            f"{where}.points: 1 to {MAX_CLOUD_POINTS} points, got {len(tool.points)}"
        )
    check_cloud_extent(f"{where}.points", tool.points)
    t2 = tool.tool2d
    n_out, n_push, n_grasp = len(t2.outline), len(t2.push_points), len(t2.grasp_points)
    _shape(t2.outline, (None, 2), f"{where}.tool2d.outline")
    if n_out < 3:
        raise ToolcogError(f"{where}.tool2d.outline: needs 3 vertices or more, got {n_out}")
    _shape(t2.push_points, (None, 2), f"{where}.tool2d.push_points")
    _shape(t2.push_normals, (n_push, 2), f"{where}.tool2d.push_normals")
    _shape(t2.push_segment, (n_push,), f"{where}.tool2d.push_segment", "i")
    if n_push and not (t2.push_segment.min() >= 0 and t2.push_segment.max() < n_out):
        raise ToolcogError(f"{where}.tool2d.push_segment: edges must be in 0..{n_out - 1}")
    _shape(t2.grasp_points, (None, 2), f"{where}.tool2d.grasp_points")
    _shape(t2.grasp_axes, (n_grasp, 2), f"{where}.tool2d.grasp_axes")
    _shape(t2.covered, (n_grasp, n_push), f"{where}.tool2d.covered", "b")
    _shape(t2.rejected_grasps, (None, 2), f"{where}.tool2d.rejected_grasps")
    for motion, mask in tool.functional.items():
        if motion not in ("push", "pull"):
            raise ToolcogError(f"{where}.functional: unknown motion {motion!r}")
        _shape(mask, (n_push,), f"{where}.functional[{motion!r}]", "b")
    if not (np.isfinite(tool.thickness) and 0 < tool.thickness <= 0.5):
        raise ToolcogError(f"{where}.thickness must be in (0, 0.5] m, got {tool.thickness}")
    return tool


def parse_rack(trees: Sequence[dict[str, Any]]) -> tuple[RackBody, ...]:
    """The rack bodies of a request; raises ToolcogError naming the bad one."""
    from toolcog.tooluse.rack_bodies import RackBody

    bodies = []
    for i, tree in enumerate(trees):
        where = f"rack[{i}]"
        body: RackBody = from_tree(RackBody, tree, where)
        _shape(np.asarray(body.points), (None, 3), f"{where}.points")
        if len(body.points) > MAX_CLOUD_POINTS:
            raise ToolcogError(
                f"{where}.points: at most {MAX_CLOUD_POINTS} points, got {len(body.points)}"
            )
        check_cloud_extent(f"{where}.points", body.points)
        bodies.append(body)
    return tuple(bodies)


def parse_joints(tree: dict[str, Any], n: int, where: str = "q_grasp") -> FloatArray:
    """(n,) planning joints of a request."""
    q: np.ndarray = from_tree(np.ndarray, tree, where)
    _shape(q, (n,), where)
    return np.asarray(q, dtype=float)


# --- the searches ------------------------------------------------------------------------


def search_tool(
    task: PlanarTask,
    index: int,
    tool: PerceivedTool,
    robot: ToolUseRobot,
    *,
    motion: Motion,
    method: str,
    nsim: int,
    seed: int,
    instance: str,
    progress: Callable[[int], None] | None = None,
    rack: Sequence[RackBody] = (),
) -> RobotToolResult:
    """One tool's :func:`~toolcog.tooluse.robot_solve.solve_tool` as a result message
    (its pick clear of the other ``rack`` bodies); ``instance`` labels who searched it."""
    from toolcog.tooluse.robot_solve import solve_tool

    start = time.perf_counter()
    found = solve_tool(task, tool, robot, motion, method, nsim, seed, progress=progress, rack=rack)
    return RobotToolResult(
        index=index,
        tool=tool.label,
        instance=instance,
        augmentation=to_tree(found),
        solve_s=time.perf_counter() - start,
    )
