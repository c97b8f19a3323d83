"""The planar tool augmentation problem: candidate sets and the reward of any action.

Paper Sec. 4.3 and 4.5, S4: eq. 21 (desired functionality poses), Alg. 4 and 6 (reward: IK
at every desired pose, L_min = min det(JJ^T), constraints C1-C4) and eq. 23 (penalty on pose
and joint changes at via points). World frame: the arm's base at the origin; metres, radians.

A *push* is one straight leg of the object's path (see ``routes``). The pushes of one grasp
along one route are checked together, vectorised over push points and over the sampled
sweep of each push, and the resulting table of utilities is cached, so that an MCTS reward
evaluation, or a revisit, is a look-up.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from toolcog.kinematics.planar_ik import planar3_ik, planar3_manipulability
from toolcog.kinematics.poses import FloatArray, wrap_angle
from toolcog.planar import geometry2d as g2
from toolcog.planar.arm import PlanarArm, joint_positions
from toolcog.planar.params import PlanarParams
from toolcog.planar.routes import plan_routes
from toolcog.planar.sweep import ToolSweep, outline_clear_of_object, tool_hits_task, tool_sweep
from toolcog.planar.task import PlanarTask
from toolcog.planar.tool2d import Tool2D

BoolArray = NDArray[np.bool_]
IntArray = NDArray[np.int_]


@dataclass(frozen=True)
class LegOutcome:
    """Results of M pushes, for both elbow branches (axis 1).

    feasible: (M, 2) C1-C4 hold over the whole sweep; lmin: (M, 2) min det(JJ^T) at the leg's
    two desired poses [m^4]; q_start / q_end: (M, 2, 3) [rad]; ee_start / ee_end: (M, 2) [m].
    """

    feasible: BoolArray
    lmin: FloatArray
    q_start: FloatArray
    q_end: FloatArray
    ee_start: FloatArray
    ee_end: FloatArray


class PlanarProblem:
    """One task and one tool: the candidate sets and the reward of any action.

    Actions are index tuples: ``go`` = 2 * grasp + orientation (the gripper closes across the
    tool's medial axis, approaching from either side), push points ``p`` (the segment is
    ``tool.push_segment[p]``), and for via routes the route index ``v``.
    """

    def __init__(
        self, task: PlanarTask, tool: Tool2D, arm: PlanarArm, params: PlanarParams | None = None
    ):
        self.task = task
        self.tool = tool
        self.arm = arm
        self.params = params or PlanarParams()
        self.legs, self.routes = plan_routes(task, self.params.via_distance)
        self.c1 = 1.0 / arm.max_manipulability
        self._tables: dict[tuple[int, int], FloatArray] = {}
        self._legs: dict[tuple[int, int], LegOutcome] = {}
        self.pushes_checked = 0  # pushes run through evaluate_legs: the real compute

    # --- candidate sets -------------------------------------------------------------------
    @property
    def n_go(self) -> int:
        return 2 * self.tool.n_grasp

    @property
    def has_via(self) -> bool:
        return any(route.via is not None for route in self.routes)

    def valid_push(self, go: int) -> BoolArray:
        """(P,) push points not under the hand for grasp ``go // 2``."""
        return ~self.tool.covered[go // 2]

    def grasp_pose_in_tool(self, go: IntArray) -> tuple[FloatArray, FloatArray]:
        """theta_g of eq. 18: positions (M, 2) [m] and angles (M,) [rad] of the hand frame."""
        g, o = go // 2, go % 2
        axis = self.tool.grasp_axes[g]
        approach = (
            np.stack([-axis[:, 1], axis[:, 0]], axis=-1) * np.where(o == 0, 1.0, -1.0)[:, None]
        )
        return self.tool.grasp_points[g], np.arctan2(approach[:, 1], approach[:, 0])

    # --- legs -----------------------------------------------------------------------------
    def evaluate_legs(self, go: IntArray, p: IntArray, leg: int) -> LegOutcome:
        """Check M pushes (grasp ``go``, push point ``p``) along leg ``leg``, vectorised.

        Reachability and joint limits at the leg's two desired poses are checked first; only
        pushes that pass them get the full sweep and collision checks.
        """
        go = np.asarray(go, dtype=int)
        p = np.asarray(p, dtype=int)
        self.pushes_checked += len(go)
        arm = self.arm
        poses = self.push_poses(go, p, leg)
        ends = [0, poses.ee_xy.shape[1] - 1]
        q_ends, reach_ends = planar3_ik(
            poses.ee_xy[:, ends, 0], poses.ee_xy[:, ends, 1], poses.ee_phi[:, ends], arm.lengths
        )  # (M, 2 ends, 2 branches, 3)
        ends_ok = np.all(reach_ends & _in_limits(q_ends, arm), axis=1)  # (M, 2)
        feasible = ends_ok.copy()
        alive = np.nonzero(ends_ok.any(axis=1))[0]
        if len(alive):
            feasible[alive] &= self._sweep_ok(poses.subset(alive), leg)
        manip = planar3_manipulability(q_ends, arm.lengths)  # (M, 2 ends, 2 branches)
        return LegOutcome(
            feasible=feasible,
            lmin=np.min(manip, axis=1),
            q_start=q_ends[:, 0],
            q_end=q_ends[:, 1],
            ee_start=poses.ee_xy[:, 0],
            ee_end=poses.ee_xy[:, -1],
        )

    def push_poses(self, go: IntArray, p: IntArray, leg: int) -> PushPoses:
        """Tool and hand poses of M pushes at the K sampled object positions of ``leg``."""
        sweep = tool_sweep(self.task, self.tool, p, self.legs[leg], self.params.sweep_step)
        # The hand: X_g = T_w->t theta_g, eq. 19.
        grasp_xy, grasp_angle = self.grasp_pose_in_tool(go)
        ee_xy = sweep.tool_origin + np.einsum("mij,mj->mi", sweep.rot, grasp_xy)[:, None, :]
        ee_phi = np.broadcast_to((sweep.heading + grasp_angle)[:, None], ee_xy.shape[:2])
        return PushPoses(sweep.heading, sweep.rot, sweep.tool_origin, ee_xy, ee_phi, sweep.centres)

    def _sweep_ok(self, poses: PushPoses, leg: int) -> BoolArray:
        """(M, 2): C2-C4 over the whole sweep, per elbow branch.

        A branch fails as soon as one sampled pose fails, so each stage only checks the
        (push, pose, branch) entries still alive: the cheap tests first, segment tests last.
        """
        arm, task, prm = self.arm, self.task, self.params
        outline = np.einsum("mij,nj->mni", poses.rot, self.tool.outline)  # (M, N, 2)
        sweep = ToolSweep(poses.heading, poses.rot, poses.tool_origin, poses.centres)
        object_ok = outline_clear_of_object(task, outline, sweep, prm.contact_tolerance)
        q, reachable = planar3_ik(
            poses.ee_xy[..., 0], poses.ee_xy[..., 1], poses.ee_phi, arm.lengths
        )  # (M, K, 2, 3)
        joints = joint_positions(q, arm.lengths)  # (M, K, 2, 4, 2)
        ok = reachable & _in_limits(q, arm) & object_ok[:, None, None]
        ok &= ~self._arm_hits_circles(joints, poses.centres)
        ok &= ok.all(axis=1, keepdims=True)

        pose_alive = ok.any(axis=2)  # (M, K): tool checks where some branch still stands
        m, k = np.nonzero(pose_alive)
        vertices = poses.tool_origin[m, k][:, None, :] + outline[m]  # (n, N, 2)
        tool_bad = np.zeros(pose_alive.shape, dtype=bool)
        tool_bad[m, k] = tool_hits_task(self.task, vertices)
        ok &= ~tool_bad[..., None]
        ok &= ok.all(axis=1, keepdims=True)

        m, k, b = np.nonzero(ok)
        vertices = poses.tool_origin[m, k][:, None, :] + outline[m]
        ok[m, k, b] = ~self._arm_hits_segments(joints[m, k, b], vertices)
        return np.asarray(ok.all(axis=1))

    def _arm_hits_circles(self, joints: FloatArray, centres: FloatArray) -> BoolArray:
        """(M, K, 2): a link (joints (M, K, 2, 4, 2)) hits the object at ``centres`` (K, 2) or
        an obstacle."""
        a, b = joints[..., :-1, :], joints[..., 1:, :]
        radius = self.arm.link_radii
        circles = [(centres[None, :, None, None, :], self.task.object.radius)]
        circles += [(obs.centre, obs.radius) for obs in self.task.obstacles]
        hits = np.zeros(joints.shape[:3], dtype=bool)
        for centre, r in circles:
            hits |= np.any(g2.point_segment_distance(centre, a, b) < r + radius, axis=-1)
        return hits

    def _arm_hits_segments(self, joints: FloatArray, vertices: FloatArray) -> BoolArray:
        """(n,): a link (joints (n, 4, 2)) touches a channel wall, or link 1-2 the tool
        polygon (n, N, 2) it holds."""
        a, b = joints[:, :-1, :], joints[:, 1:, :]  # (n, 3, 2)
        hits = np.zeros(len(joints), dtype=bool)
        walls = self.task.walls
        if len(walls):
            d = g2.segment_segment_distance(
                a[..., None, :], b[..., None, :], walls[:, :2], walls[:, 2:]
            )
            hits |= np.any(d < self.arm.link_radii[:, None], axis=(-1, -2))
        for link in (0, 1):
            hits |= g2.capsules_hit_polygons(
                a[:, link], b[:, link], self.arm.link_radii[link], vertices
            )
        return hits

    # --- utility --------------------------------------------------------------------------
    def single_leg_utility(self, feasible: BoolArray, lmin: FloatArray) -> FloatArray:
        """Alg. 4: c1 L_min + c2 for the best feasible elbow branch, else 0. Shapes (..., 2)."""
        u = np.where(feasible, self.c1 * lmin + self.params.c2, 0.0)
        return np.max(u, axis=-1)

    def two_leg_utility(self, first: LegOutcome, second: LegOutcome) -> FloatArray:
        """Alg. 6 with eq. 23 for a via route, over all first x second pushes -> (M1, M2).

        At the via point the arm goes from the first leg's end to the second leg's start; the
        penalty on that change is applied in log space, (c1 L_min + c2) exp(-beta sum(|dX|^2 +
        |dq|^2)), so that the utility stays positive for a feasible action.
        """
        f1, f2 = first.feasible[:, None, :, None], second.feasible[None, :, None, :]
        lmin = np.minimum(first.lmin[:, None, :, None], second.lmin[None, :, None, :])
        dq = wrap_angle(first.q_end[:, None, :, None, :] - second.q_start[None, :, None, :, :])
        dx = first.ee_end[:, None, :] - second.ee_start[None, :, :]
        penalty = np.sum(dq * dq, axis=-1) + np.sum(dx * dx, axis=-1)[:, :, None, None]
        u = (self.c1 * lmin + self.params.c2) * np.exp(-self.params.beta * penalty)
        return np.max(np.where(f1 & f2, u, 0.0), axis=(-1, -2))  # best elbow-branch pair

    def leg_outcome(self, go: int, leg: int) -> LegOutcome:
        """Every push point of grasp ``go`` along ``leg``, checked once and cached."""
        key = (go, leg)
        outcome = self._legs.get(key)
        if outcome is None:
            points = np.arange(self.tool.n_push)
            outcome = self.evaluate_legs(np.full(len(points), go), points, leg)
            self._legs[key] = outcome
        return outcome

    def push_utility(self, go: int, route: int, k: int) -> FloatArray:
        """(P,) Alg. 4 utility of the ``k``-th push of ``route`` alone, 0 under the hand."""
        outcome = self.leg_outcome(go, self.routes[route].legs[k])
        return np.where(
            self.valid_push(go), self.single_leg_utility(outcome.feasible, outcome.lmin), 0.0
        )

    def first_push_utility(self, go: int, route: int) -> FloatArray:
        """(P,) Alg. 4 utility of the first push of ``route`` alone, 0 under the hand.

        It bounds the utility of any action starting with that push: a via action's utility
        (c1 min(L1, L2) + c2) exp(-beta penalty) never exceeds c1 L1 + c2, and it is 0 when
        the first push is infeasible. MCTS uses it to prune and order (``PlanarSpace.bound``).
        """
        first = self.leg_outcome(go, self.routes[route].legs[0])
        return np.where(
            self.valid_push(go), self.single_leg_utility(first.feasible, first.lmin), 0.0
        )

    def route_table(self, go: int, route: int) -> FloatArray:
        """Utilities of every push choice for grasp ``go`` on ``route``: (P,) or (P, P).

        Computed for all push points at once on first use and cached; pushes under the hand
        score 0. This is what makes an MCTS reward evaluation (and a revisit) cheap.
        """
        key = (go, route)
        table = self._tables.get(key)
        if table is None:
            legs = [self.leg_outcome(go, leg) for leg in self.routes[route].legs]
            valid = self.valid_push(go)
            if len(legs) == 1:
                table = np.where(
                    valid, self.single_leg_utility(legs[0].feasible, legs[0].lmin), 0.0
                )
            else:
                table = np.where(valid[:, None] & valid[None, :], self.two_leg_utility(*legs), 0.0)
            self._tables[key] = table
        return table

    def utility(self, action: tuple[int, ...]) -> float:
        """Reward of a full action: (go, p) for a direct route, (go, v, p1, p2) for via routes."""
        if not self.routes:
            return 0.0
        if not self.has_via:
            go, p = action
            return float(self.route_table(go, 0)[p])
        go, v, p1, p2 = action
        return float(self.route_table(go, v)[p1, p2])

    def utility_grid(self) -> FloatArray:
        """Utilities of every action: (GO, P) direct, or (GO, V, P, P) via (0 = infeasible)."""
        if not self.routes or self.n_go == 0:
            shape = (self.n_go, len(self.routes), self.tool.n_push, self.tool.n_push)
            return np.zeros(shape if self.has_via else shape[:1] + shape[2:3])
        grid = np.array(
            [[self.route_table(go, v) for v in range(len(self.routes))] for go in range(self.n_go)]
        )
        return grid if self.has_via else grid[:, 0]


@dataclass(frozen=True)
class PushPoses:
    """Poses along a leg for M pushes at K object positions (world frame).

    heading: (M,) tool orientation [rad], constant along a push; rot: (M, 2, 2) its rotation
    matrices; tool_origin: (M, K, 2) [m]; ee_xy: (M, K, 2) [m]; ee_phi: (M, K) [rad];
    centres: (K, 2) object centres [m].
    """

    heading: FloatArray
    rot: FloatArray
    tool_origin: FloatArray
    ee_xy: FloatArray
    ee_phi: FloatArray
    centres: FloatArray

    def subset(self, rows: IntArray) -> PushPoses:
        return PushPoses(
            self.heading[rows],
            self.rot[rows],
            self.tool_origin[rows],
            self.ee_xy[rows],
            self.ee_phi[rows],
            self.centres,
        )


def _in_limits(q: FloatArray, arm: PlanarArm) -> BoolArray:
    """(...) whether configurations q (..., 3) respect the joint limits."""
    return np.all((q >= arm.lower) & (q <= arm.upper), axis=-1)
