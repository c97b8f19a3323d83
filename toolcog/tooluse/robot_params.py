"""Parameters of the full-robot tool augmentation (reward, sweep checks, IK, collisions)."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from itertools import pairwise

from toolcog.errors import ToolcogError
from toolcog.tooluse.grasp_sequence import GraspParams
from toolcog.validation import require_at_least, require_non_negative, require_positive


@dataclass(frozen=True)
class ToolUseParams:
    """Reward, checks and search settings of :class:`~toolcog.tooluse.robot_problem.
    RobotToolProblem`; the reward constants are the planar problem's (paper eqs. 16, 23).

    Fields:
        c2: constant of a feasible reward, eq. 16 (c1 normalises det(JJ^T) of the 6 x n TCP
            Jacobian by its largest value over sampled configurations, so c1 L <= 1).
        beta: weight of the via-point TCP pose and joint changes of eq. 23
            [1/m^2, 1/rad^2].
        via_distance: d_1 of eq. 22 (via points at d_1 (r_obj + r_obs) from the obstacle).
        farther_vias: d_2, d_3, ... of eq. 22, increasing: a farther pair is used only when
            the nearer ones leave no route whose legs clear the obstacle (an obstacle close
            to a short path, seen a few millimetres off).
        sweep_step: spacing [m] of the object positions at which a push is checked (IK,
            Jacobian, collisions at each).
        contact_tolerance: how far [m] the tool may overlap the object's outline at the
            contact.
        exploration: UCT constant Cp.
        table_clearance: gap [m] between the held tool's underside and the table (the
            fingers around it must clear the table too).
        object_height: height [m] of the pushed cylinder (its radius is the task's).
        obstacle_height: height [m] of the obstacle cylinders (radii are the task's).
        world_margin: robot-world pairs closer than this collide [m].
        ik_tol: IK success threshold, position [m] and rotation [rad].
        ik_iters: IK iterations per attempt.
        ik_restarts: random restarts when the IK from the seed configuration fails.
        max_joint_step: largest change of any planning joint between two sweep samples
            [rad or m]; a bigger jump is the IK switching branches, not a smooth push.
        tool_cell / tool_margin: voxel side and growth [m] of the held tool's collision
            pieces (grown voxel hulls of its perceived cloud).
        manipulability_samples: random configurations to find the largest det(JJ^T).
        grasp: the rack grasp's depth and pre-grasp stand-off.
    """

    c2: float = 0.01
    beta: float = 0.05
    via_distance: float = 1.3
    farther_vias: tuple[float, ...] = (1.6, 2.0)
    sweep_step: float = 0.04
    contact_tolerance: float = 0.002
    exploration: float = math.sqrt(2.0)
    table_clearance: float = 0.025
    object_height: float = 0.10
    obstacle_height: float = 0.15
    world_margin: float = 0.005
    ik_tol: float = 1e-3
    ik_iters: int = 100
    ik_restarts: int = 2
    max_joint_step: float = 0.5
    tool_cell: float = 0.04
    tool_margin: float = 0.005
    manipulability_samples: int = 4000
    grasp: GraspParams = field(default_factory=GraspParams)

    def __post_init__(self) -> None:
        require_positive(
            "tool use",
            c2=self.c2,
            sweep_step=self.sweep_step,
            table_clearance=self.table_clearance,
            object_height=self.object_height,
            obstacle_height=self.obstacle_height,
            ik_tol=self.ik_tol,
            max_joint_step=self.max_joint_step,
            tool_cell=self.tool_cell,
            tool_margin=self.tool_margin,
        )
        require_non_negative(
            "tool use",
            beta=self.beta,
            contact_tolerance=self.contact_tolerance,
            exploration=self.exploration,
            world_margin=self.world_margin,
        )
        if self.via_distance <= 1.0:
            raise ToolcogError(f"tool use: via_distance must be > 1, got {self.via_distance}")
        distances = (self.via_distance, *self.farther_vias)
        if any(b <= a for a, b in pairwise(distances)):
            raise ToolcogError(
                f"tool use: farther_vias must increase beyond via_distance, got {distances}"
            )
        require_at_least(
            "tool use",
            1,
            ik_iters=self.ik_iters,
            manipulability_samples=self.manipulability_samples,
        )
        require_at_least("tool use", 0, ik_restarts=self.ik_restarts)
