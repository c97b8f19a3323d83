"""The bare-hand check on olivia: the paper's placements need a tool, near ones do not, and a
feasible plan's joint path really puts the touching frame on the controller's motion."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from toolcog.errors import ToolcogError
from toolcog.kinematics.kinematics import forward_kinematics
from toolcog.kinematics.robot_config import RobotConfig, load_robot_config
from toolcog.layout import WorldLayout
from toolcog.planar.task import Circle, PlanarTask
from toolcog.tooluse.hand_check import HandParams, plan_by_hand
from toolcog.tooluse.placements import NEAR_X, NEAR_Y, TOOL_X, near_scenes, random_scenes
from toolcog.tooluse.scene import load_scene

LAYOUT = WorldLayout()
SCENES = Path(__file__).resolve().parents[2] / "config" / "scenes"
PAPER_FILES = sorted(SCENES.glob("s[234]_*.yaml"))
#: Placements the bare hand still does on olivia (docs/deviations.md, "Scenes and the
#: bare-hand check"): Table S2 trial 2 pushes diagonally ahead and to the left, from
#: (0.75, -0.47) to (0.90, -0.33), right of the arm, within the side of the palm's reach.
BY_HAND = {"s2_trial2"}


@pytest.fixture(scope="module")
def olivia() -> RobotConfig:
    return load_robot_config("olivia")


@pytest.mark.parametrize(
    "path",
    [
        pytest.param(
            p,
            marks=pytest.mark.xfail(strict=True, reason="within the palm's reach")
            if p.stem in BY_HAND
            else (),
        )
        for p in PAPER_FILES
    ],
    ids=lambda p: p.stem,
)
def test_the_paper_placements_are_out_of_the_hands_reach(olivia: RobotConfig, path: Path) -> None:
    scene = load_scene(path, layout=LAYOUT)
    plan = plan_by_hand(scene.planar_task(), olivia, scene.motion, LAYOUT)
    assert not plan.feasible, plan.reason
    assert plan.pushes == () and "leg" in plan.reason


def test_near_placements_are_done_by_hand(olivia: RobotConfig) -> None:
    for scene in near_scenes(3, seed=0, layout=LAYOUT):
        assert NEAR_X[0] <= scene.object_xy[0] <= NEAR_X[1]
        assert NEAR_Y[0] <= scene.target_xy[1] <= NEAR_Y[1]
        plan = plan_by_hand(scene.planar_task(), olivia, scene.motion, LAYOUT)
        assert plan.feasible, f"{scene.name}: {plan.reason}"
        _follows_the_touching_frame(olivia, plan.frame, plan.pushes)
        np.testing.assert_allclose(plan.pushes[-1].object_to, scene.target_xy)


def _follows_the_touching_frame(olivia: RobotConfig, frame: str, pushes: tuple) -> None:
    for push in pushes:
        assert push.q.shape == (len(push.times), olivia.robot.nq)
        for t, q in zip(push.times[::5], push.q[::5], strict=True):
            T = forward_kinematics(olivia.robot, q, frame)
            want = push.motion.pose_at(float(t))
            assert np.linalg.norm(T.translation - want.translation) < 2e-3
            assert np.allclose(T.rotation, want.rotation, atol=2e-3)
        lower, upper = olivia.lower, olivia.upper
        qp = push.q[:, olivia.planning_q]
        assert np.all(qp >= lower - 1e-9) and np.all(qp <= upper + 1e-9)


def test_a_pull_near_the_robot_is_done_by_hand(olivia: RobotConfig) -> None:
    task = PlanarTask("pull", Circle(np.array([0.58, -0.2]), 0.04), np.array([0.45, -0.2]))
    plan = plan_by_hand(task, olivia, "pull", LAYOUT)
    assert plan.feasible, plan.reason
    # The learnt hook (palm_hook) turns the hand back towards the robot and does not reach
    # here; the side of the palm drags the object back.
    assert plan.functionality == "push-sideways" and plan.frame == "palm_side"
    _follows_the_touching_frame(olivia, plan.frame, plan.pushes)


def test_an_obstacle_on_the_hands_path_makes_it_infeasible(olivia: RobotConfig) -> None:
    # the same near push, with an obstacle where the palm sweeps: the hand hits it
    free = PlanarTask("free", Circle(np.array([0.45, -0.25]), 0.04), np.array([0.58, -0.25]))
    assert plan_by_hand(free, olivia, "push", LAYOUT).feasible
    blocked = PlanarTask(
        "blocked",
        free.object,
        free.target,
        (Circle(np.array([0.40, -0.17]), 0.02),),
    )
    plan = plan_by_hand(blocked, olivia, "push", LAYOUT, HandParams(attempts=2))
    assert not plan.feasible and "obstacle_0" in plan.reason


def test_an_unknown_motion_is_refused(olivia: RobotConfig) -> None:
    task = PlanarTask("t", Circle(np.array([0.5, -0.2]), 0.04), np.array([0.6, -0.2]))
    with pytest.raises(ToolcogError, match="unknown motion"):
        plan_by_hand(task, olivia, "shove", LAYOUT)  # type: ignore[arg-type]


def test_random_placements_need_a_tool_and_repeat_with_the_seed(olivia: RobotConfig) -> None:
    scenes = random_scenes(1, 3, olivia, LAYOUT)
    again = random_scenes(1, 3, olivia, LAYOUT)
    for scene, same in zip(scenes, again, strict=True):
        np.testing.assert_array_equal(scene.object_xy, same.object_xy)
        np.testing.assert_array_equal(scene.obstacles_xy, same.obstacles_xy)
        assert TOOL_X[0] <= scene.object_xy[0] <= TOOL_X[1]
        assert 0.1 <= np.linalg.norm(scene.target_xy - scene.object_xy) <= 0.3 + 1e-9
        assert not plan_by_hand(scene.planar_task(), olivia, scene.motion, LAYOUT).feasible
