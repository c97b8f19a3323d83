"""Seeded random placements of the tool-use task.

:func:`random_scenes` draws placements like those of Tables S2-S3: the object out of the
bare hand's reach (the bare-hand check fails) and within a tool's (the object and the
target no farther than a held tool reaches; with a ``tool_can_do`` check, one of the rack's
tools has a plan), with no obstacle or one across the path.
:func:`near_scenes` draws placements near the robot, in front of its arm, that the hand is
expected to do alone.

World frame of Tables S2-S4: x towards the table, y left; metres.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from toolcog.errors import ToolcogError
from toolcog.kinematics.robot_config import RobotConfig
from toolcog.motion.planning_scene import TabletopLayout
from toolcog.planar.routes import plan_routes
from toolcog.tooluse.hand_check import HandParams, plan_by_hand
from toolcog.tooluse.scene import OBJECT_RADIUS, OBSTACLE_RADIUS, Scene, parse_scene

#: The rack of the random placements: the two tools of the paper and two distractors.
DEFAULT_RACK = ("l_tool", "umbrella", "mug", "bottle")
#: Where random placements put the object and the target [m]: beyond the hand's reach
#: and within the tools' (the TCP reaches x ~ 0.8 m holding a tool 0.3-0.4 m long).
TOOL_X = (0.65, 1.10)
TOOL_Y = (-0.50, 0.40)
#: How far the target is from the object [m] (Tables S2-S4: 0.10-0.40 m).
PATH_LENGTH = (0.10, 0.30)
#: The near region: in front of the arm (mounted at y = -0.24 m), close to the robot [m].
NEAR_X = (0.42, 0.60)
NEAR_Y = (-0.35, 0.00)
NEAR_PATH_LENGTH = (0.08, 0.18)
#: Draws tried per placement before giving up.
MAX_DRAWS = 200


def random_scenes(
    n: int,
    seed: int,
    robot_config: RobotConfig,
    layout: TabletopLayout,
    rack: tuple[str, ...] = DEFAULT_RACK,
    params: HandParams | None = None,
    tool_can_do: Callable[[Scene], bool] | None = None,
) -> list[Scene]:
    """``n`` placements the hand cannot do (the bare-hand check fails) and a tool can reach,
    each with no obstacle or one (half of them, seeded) near the middle of the path, with a
    route round it (eq. 22's via points clear of it).

    A tool reaches the placement when the object and target lie in the box
    (:data:`TOOL_X`, :data:`TOOL_Y`) and, given ``tool_can_do`` (e.g.
    :class:`toolcog.sim.true_tools.ToolReach`: the rack's tools as they truly are), that
    says one of them has a plan."""
    rng = np.random.default_rng(seed)
    scenes: list[Scene] = []
    for k in range(n):
        for _ in range(MAX_DRAWS):
            scene = _draw(rng, f"random_{seed}_{k}", k, TOOL_X, TOOL_Y, PATH_LENGTH, rack, layout)
            if scene is None:
                continue
            obstacle = rng.random() < 0.5
            if obstacle:
                scene = _with_obstacle(scene, rng, layout)
                if scene is None or not has_route(scene, params):
                    continue
            plan = plan_by_hand(scene.planar_task(), robot_config, scene.motion, layout, params)
            if not plan.feasible and (tool_can_do is None or tool_can_do(scene)):
                scenes.append(scene)
                break
        else:
            raise ToolcogError(
                f"no placement out of the hand's reach and within a tool's in {MAX_DRAWS} draws"
            )
    return scenes


def has_route(scene: Scene, params: HandParams | None = None) -> bool:
    """Whether the object has a route to the target clear of the obstacles (straight, or
    through a via point of eq. 22)."""
    _, routes = plan_routes(scene.planar_task(), (params or HandParams()).via_distance)
    return bool(routes)


def near_scenes(
    n: int, seed: int, layout: TabletopLayout, rack: tuple[str, ...] = DEFAULT_RACK
) -> list[Scene]:
    """``n`` placements with the object and the target in front of the arm within
    x <= 0.6 m (:data:`NEAR_X`, :data:`NEAR_Y`), no obstacle."""
    rng = np.random.default_rng(seed)
    scenes: list[Scene] = []
    for k in range(n):
        for _ in range(MAX_DRAWS):
            scene = _draw(
                rng, f"near_{seed}_{k}", k, NEAR_X, NEAR_Y, NEAR_PATH_LENGTH, rack, layout
            )
            if scene is not None:
                scenes.append(scene)
                break
        else:
            raise ToolcogError(f"no near placement in {MAX_DRAWS} draws")
    return scenes


def _draw(
    rng: np.random.Generator,
    name: str,
    index: int,
    xs: tuple[float, float],
    ys: tuple[float, float],
    lengths: tuple[float, float],
    rack: tuple[str, ...],
    layout: TabletopLayout,
) -> Scene | None:
    """An object in the box (xs, ys), a target ``lengths`` away in a random direction and
    in the same box; None when the target falls outside it."""
    obj = np.array([rng.uniform(*xs), rng.uniform(*ys)])
    angle = rng.uniform(-np.pi, np.pi)
    target = obj + rng.uniform(*lengths) * np.array([np.cos(angle), np.sin(angle)])
    if not (xs[0] <= target[0] <= xs[1] and ys[0] <= target[1] <= ys[1]):
        return None
    data = {
        "name": name,
        "object": [round(float(v), 3) for v in obj],
        "target": [round(float(v), 3) for v in target],
        "rack": list(rack),
        "seed": index,
    }
    return parse_scene(data, name, name, layout=layout)


def _with_obstacle(scene: Scene, rng: np.random.Generator, layout: TabletopLayout) -> Scene | None:
    """``scene`` with one obstacle across the middle of its path (within 3 cm of it), or
    None when it would overlap the object or the target."""
    path = scene.target_xy - scene.object_xy
    normal = np.array([-path[1], path[0]]) / np.linalg.norm(path)
    centre = scene.object_xy + rng.uniform(0.4, 0.6) * path + rng.uniform(-0.03, 0.03) * normal
    # checked where the scene file puts it (mm), or a draw just clear could overlap there
    centre = np.round(centre, 3)
    gap = OBJECT_RADIUS + OBSTACLE_RADIUS
    if (
        min(np.linalg.norm(centre - scene.object_xy), np.linalg.norm(centre - scene.target_xy))
        < gap
    ):
        return None
    data = {
        "name": scene.name,
        "object": scene.object_xy.tolist(),
        "target": scene.target_xy.tolist(),
        "obstacles": [[float(v) for v in centre]],
        "rack": list(scene.rack),
        "seed": scene.seed,
    }
    return parse_scene(data, scene.name, scene.name, layout=layout)
