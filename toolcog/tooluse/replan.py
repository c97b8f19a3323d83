"""Re-planning with the tool already in the hand: the same search as
:func:`toolcog.tooluse.robot_solve.solve_tool`, its grasp and orientation fixed.

After a push the object may not be where the plan expected it, or the tool may have
slipped in the hand (closed loop, see :mod:`toolcog.tooluse.pipeline`). The robot keeps
the tool it holds, so only the push points (and via route) are searched again, from the
object's perceived position and with the tool where the in-hand measurement puts it.
"""

from __future__ import annotations

import time
from collections.abc import Sequence

import numpy as np

from toolcog.augmentation.mcts import Action, mcts
from toolcog.kinematics.poses import SE3, FloatArray
from toolcog.planar.task import PlanarTask
from toolcog.tooluse.perceived_tool import Motion, PerceivedTool
from toolcog.tooluse.robot_problem import RackGrasp, RobotToolProblem
from toolcog.tooluse.robot_solve import ToolAugmentation, augmentation_result
from toolcog.tooluse.robot_space import RobotToolSpace
from toolcog.tooluse.tooluse_robot import ToolUseRobot


class HeldGraspSpace(RobotToolSpace):
    """:class:`RobotToolSpace` with the grasp and orientation of the tool in the hand."""

    def __init__(self, problem: RobotToolProblem, grasp: int, orientation: int) -> None:
        super().__init__(problem)
        self.held = (grasp, orientation)

    @property
    def empty(self) -> bool:
        return self.held[0] not in super().children(())

    def children(self, prefix: Action) -> Sequence[int]:
        if len(prefix) < 2:
            return (self.held[len(prefix)],)
        return super().children(prefix)

    def bound(self, prefix: Action) -> float:
        # the grasp's bound is the held orientation's: the other one is not taken from the
        # rack again (its rack check would cost IKs and count as a failure of this search)
        if len(prefix) == 1:
            return self.bound((prefix[0], self.held[1]))
        return super().bound(prefix)


def held_problem(
    task: PlanarTask,
    tool: PerceivedTool,
    robot: ToolUseRobot,
    motion: Motion,
    go: int,
    T_tcp_plane: SE3,
    q_grasp: FloatArray,
) -> RobotToolProblem:
    """The problem of ``tool`` held with grasp ``go`` (taken: no rack check), the tool at
    ``T_tcp_plane`` in the hand; ``q_grasp`` (n,) the joints it was taken with."""
    problem = RobotToolProblem(task, tool, robot, motion)
    T_plane_tcp = T_tcp_plane.inverse()
    problem._rack[go] = RackGrasp(tool.T_world_plane @ T_plane_tcp, T_plane_tcp, q_grasp)
    return problem


def replan_held(
    task: PlanarTask,
    tool: PerceivedTool,
    robot: ToolUseRobot,
    motion: Motion,
    grasp: int,
    orientation: int,
    T_tcp_plane: SE3,
    q_grasp: FloatArray,
    nsim: int = 400,
    seed: int = 0,
) -> ToolAugmentation:
    """The best push points of the held ``tool`` (grasped at ``grasp``, ``orientation``,
    now at ``T_tcp_plane`` in the hand) for ``task``; infeasible with a reason when none
    works."""
    started = time.perf_counter()
    go = 2 * grasp + orientation
    problem = held_problem(task, tool, robot, motion, go, T_tcp_plane, q_grasp)
    space = HeldGraspSpace(problem, grasp, orientation)
    rewards: dict[tuple[int, ...], float] = {}
    evaluations = bounded = 0
    if not space.empty:
        result = mcts(
            space,
            nsim,
            np.random.default_rng(seed),
            problem.params.exploration,
            prune_dominated=True,
            greedy_rollouts=True,
        )
        rewards = {space.to_problem_action(a): r for a, r in result.rewards.items()}
        evaluations, bounded = result.evaluations, result.bounds
    return augmentation_result(
        problem, "mcts", nsim, seed, rewards, evaluations, bounded, started, gos=[go]
    )
