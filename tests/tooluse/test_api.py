"""plan_tool_use: the library call without SAPIEN or Zenoh."""

from __future__ import annotations

import numpy as np
import pytest

from toolcog.errors import ToolcogError
from toolcog.kinematics.kinematics import forward_kinematics
from toolcog.kinematics.poses import SE3, rotation_z
from toolcog.kinematics.robot_config import load_robot_config
from toolcog.tooluse.api import plan_tool_use
from toolcog.tooluse.tool_motion import TOUCH_FRAME, held_tool

from .test_pipeline import VIEWPOINT, rack_cloud

S2_TRIAL1 = ((0.89, 0.16), (0.94, -0.09))


@pytest.fixture(scope="module")
def cloud() -> np.ndarray:
    return rack_cloud("l_tool", (0.15, -1.04, 1.1), np.random.default_rng(0))


@pytest.fixture(scope="module")
def planned(cloud: np.ndarray):
    return plan_tool_use(cloud, *S2_TRIAL1, viewpoint=VIEWPOINT, nsim=200)


def test_a_plan_with_timed_trajectories_that_move_the_touching_frame(planned) -> None:
    assert planned.feasible, planned.reason
    plan = planned.plan
    assert len(planned.trajectories) == len(plan.pushes) == len(planned.functionality_poses)
    trajectory = planned.trajectories[0]
    assert trajectory.q.shape[1] == 10 and trajectory.period == pytest.approx(0.004)
    assert np.allclose(trajectory.qd[[0, -1]], 0.0, atol=1e-9)  # rest to rest
    # The last sample puts the touching frame (tool held as planned) at the push's end.
    config = load_robot_config("olivia")
    held, _ = held_tool(config.robot, config.tcp, plan.T_tcp_plane, planned.tool, plan.pushes[0])
    q = config.full_from_planning(trajectory.q[-1])
    end = forward_kinematics(held, q, TOUCH_FRAME)
    assert np.linalg.norm(end.translation - planned.functionality_poses[0][1].translation) < 2e-3


def test_the_cloud_may_come_in_any_frame(cloud: np.ndarray, planned) -> None:
    T_world_camera = SE3(rotation_z(0.7), np.array([0.3, -0.2, 1.0]))
    moved = T_world_camera.inverse().apply(cloud)
    view = T_world_camera.inverse().apply(VIEWPOINT)
    again = plan_tool_use(moved, *S2_TRIAL1, viewpoint=view, T_world_cloud=T_world_camera, nsim=200)
    assert again.feasible
    assert again.plan.utility == pytest.approx(planned.plan.utility, rel=0.05)


def test_an_object_hung_in_front_of_the_tool_blocks_its_pick(cloud: np.ndarray) -> None:
    in_front = cloud + np.array([0.0, 0.05, 0.0])  # another tool 5 cm nearer the robot
    blocked = plan_tool_use(cloud, *S2_TRIAL1, viewpoint=VIEWPOINT, nsim=100, beside=[in_front])
    assert not blocked.feasible and "another rack object" in blocked.reason


def test_out_of_reach_is_infeasible_with_a_reason(cloud: np.ndarray) -> None:
    far = plan_tool_use(cloud, (1.25, 0.8), (1.3, 0.9), viewpoint=VIEWPOINT, nsim=100)
    assert not far.feasible and far.reason and far.trajectories == ()


def test_bad_input_names_the_problem(cloud: np.ndarray) -> None:
    bad = cloud.copy()
    bad[3] = np.nan
    with pytest.raises(ToolcogError, match=r"NaN|finite"):
        plan_tool_use(bad, *S2_TRIAL1, viewpoint=VIEWPOINT)
    with pytest.raises(ToolcogError, match="object_xy is 1e"):
        plan_tool_use(cloud, (1e6, 0.0), S2_TRIAL1[1], viewpoint=VIEWPOINT)
    with pytest.raises(ToolcogError, match="motion"):
        plan_tool_use(cloud, *S2_TRIAL1, viewpoint=VIEWPOINT, motion="lift")  # type: ignore[arg-type]


def test_a_pull_without_hook_faces_is_planned_with_the_push_faces() -> None:
    """No pull template finds anything, so the umbrella's own pull faces are none; the
    faces the push template found are the second choice (as in the pipeline)."""
    from toolcog.perception.template import example_template_sets

    umbrella = rack_cloud("umbrella", (0.15, -1.04, 1.3), np.random.default_rng(0))
    push_only = {"push": list(example_template_sets()["push-forward"]), "pull": []}
    pull = ((0.90, -0.16), (0.76, -0.15))  # Table S2 trial 3
    planned = plan_tool_use(
        umbrella, *pull, viewpoint=VIEWPOINT, templates=push_only, motion="pull", nsim=200
    )
    assert planned.feasible, planned.reason
    assert not planned.tool.functional["pull"].all()
    assert np.array_equal(planned.tool.usable("pull"), planned.tool.usable("push"))
    assert all(planned.tool.usable("pull")[p] for p in planned.plan.points)
