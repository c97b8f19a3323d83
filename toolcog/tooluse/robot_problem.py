"""The tool augmentation problem on the full robot: candidates and the reward of any action.

Paper Sec. 4.3 and S4, eqs. 21-23 and Alg. 4/6, with the planar problem's 2D geometry (the
tool's outline on the table plane, :mod:`toolcog.planar.sweep`) and the real robot in 3D:

1. The tool lies on the table plane at the use height (its underside ``table_clearance``
   above the table), push point p meeting the object's desired contact (eq. 21), its
   outward normal along the push (C1); its outline must clear the object beyond the
   contact and the obstacles (C4, in 2D).
2. The hand follows through the grasp: ``T_world_tcp = T_world_plane_use @ T_plane_tcp``,
   with ``T_plane_tcp`` the rack grasp of candidate g, turned by pi about its approach for
   orientation o = 1.
3. IK of the planning joints at every sampled pose of the sweep, warm-started along it (a
   failed IK is an infeasible push, never an exception), no joint jumping more than
   ``max_joint_step`` between samples (C2, C3: the IK keeps the joint limits).
4. Coal collisions at every sample: the robot against itself and the static world (table,
   rack, pedestal, obstacles), the held tool (grown voxel hulls of its perceived cloud)
   against the arm and the rack, the robot against the pushed object (C4).
5. The reward of Alg. 4: ``min(1, c1 L_min) + c2`` with L_min the smallest det(JJ^T) of the
   6 x n TCP Jacobian along the sweep; two legs through a via point as eq. 23.

The rack grasp itself is checked first (IK along the whole pick, collision-free, the other
objects on the rack included): a grasp the robot cannot take from the rack scores 0.
Actions are index tuples as in :class:`~toolcog.planar.problem.PlanarProblem`: ``go = 2 g + o``, push point ``p``; with
via points ``(go, v, p1, p2)``. Each push is checked once and cached per (go, leg), so an
MCTS revisit is a look-up; the cheap stages (2D geometry, reach) are vectorised per leg.
World frame: x towards the table, y left, z up; metres, radians.
"""

from __future__ import annotations

from collections import Counter
from dataclasses import dataclass, replace

import coal
import numpy as np
from numpy.typing import NDArray

from toolcog.kinematics.poses import SE3, FloatArray, rotation_z, wrap_angle
from toolcog.kinematics.tool_geometry import convex_hull, grown_cells
from toolcog.layout import backstops
from toolcog.perception.detect import GraspCandidate, grasps_from_tool2d
from toolcog.planar.routes import plan_routes
from toolcog.planar.sweep import ToolSweep, outline_clear_of_object, tool_hits_task, tool_sweep
from toolcog.planar.task import PlanarTask
from toolcog.planar.tool2d import chord_across
from toolcog.tooluse.grasp_sequence import GraspParams, fitted_grasp_pose, plan_grasp_sequence
from toolcog.tooluse.perceived_tool import Motion, PerceivedTool
from toolcog.tooluse.robot_params import ToolUseParams
from toolcog.tooluse.tooluse_robot import RigidShapes, Shapes, ToolUseRobot, shapes_overlap

BoolArray = NDArray[np.bool_]

#: Why a push or a grasp is infeasible (keys of ``RobotToolProblem.failures``).
FAIL_RACK = "rack grasp out of reach or in collision"
FAIL_NEIGHBOUR = "rack grasp touches another rack object"
FAIL_2D = "tool outline hits the object or an obstacle"
FAIL_REACH = "hand beyond the arm's reach"
FAIL_TOOL_WORLD = "tool hits the rack"
FAIL_IK = "no IK solution along the push"
FAIL_JUMP = "IK jumps between branches along the push"
FAIL_COLLISION = "robot collides with the world or itself"
FAIL_TOOL_ARM = "held tool hits the arm"
FAIL_OBJECT = "robot hits the pushed object"
#: Opening [m] left beyond the tool's width by the fingers closed on it, in the pick's
#: checks after the grasp (they close on the tool before it is lifted off the pegs).
HELD_SLACK = 0.01


@dataclass(frozen=True)
class RackGrasp:
    """Grasp ``go`` taken from the rack.

    T_world_tcp: TCP at the grasp; T_plane_tcp: the same in the tool's plane frame;
    q: planning joints (n,) at the grasp, None when the robot cannot take it; lift: the
    pick's lift off the pegs [m] (0 when it cannot be taken).
    """

    T_world_tcp: SE3
    T_plane_tcp: SE3
    q: FloatArray | None
    lift: float = GraspParams().lift


@dataclass(frozen=True)
class PushOutcome:
    """One push (go, p) along one leg.

    feasible: every check held over the whole sweep; reason: the first that failed ("" if
    none); lmin: smallest det(JJ^T) along the sweep; q: planning joints (K, n) at the K
    samples ((0, n) when infeasible); T_world_tcp_start / _end: the hand at both ends;
    T_world_plane_start / _end: the tool's plane frame (z up) at both ends.
    """

    feasible: bool
    reason: str
    lmin: float
    q: FloatArray
    T_world_tcp_start: SE3
    T_world_tcp_end: SE3
    T_world_plane_start: SE3
    T_world_plane_end: SE3


class RobotToolProblem:
    """One task, one perceived tool, one robot: the candidate sets and the reward of any
    action (see the module docstring)."""

    def __init__(
        self,
        task: PlanarTask,
        tool: PerceivedTool,
        robot: ToolUseRobot,
        motion: Motion,
        params: ToolUseParams | None = None,
        neighbours: Shapes | None = None,
    ):
        self.task = task
        self.tool = tool
        self.robot = robot
        self.motion = motion
        self.params = params or robot.params
        self.neighbours = neighbours if neighbours is not None else Shapes.at_poses([])
        self.legs, self.routes = plan_routes(
            task, self.params.via_distance, self.params.farther_vias
        )
        tool2d = tool.tool2d
        self.usable = tool.usable(motion)
        self._use_frame(tool)
        self._grasps: tuple[GraspCandidate, ...] = (
            grasps_from_tool2d(
                tool.points, tool.T_world_plane, tool2d.grasp_points, tool2d.grasp_axes
            )
            if tool2d.n_grasp
            else ()
        )
        self._rack: dict[int, RackGrasp] = {}
        self._grasp_poses: dict[int, SE3] = {}
        self._pushes: dict[tuple[int, int], dict[int, PushOutcome]] = {}
        self._sweeps: dict[int, tuple[ToolSweep, BoolArray]] = {}
        self._reach: dict[tuple[int, int], BoolArray] = {}
        self._first: dict[tuple[int, int, int], FloatArray | None] = {}
        self._start_bounds: dict[tuple[int, int, int], float] = {}
        self._frames: dict[
            tuple[int, int, int], tuple[FloatArray, FloatArray, FloatArray, FloatArray]
        ] = {}
        self.failures: Counter[str] = Counter()
        self.pushes_checked = 0  # pushes that reached the sweep's IK: the real compute
        self.first_samples = 0  # first-sample IKs (bounds and sweeps share them)

    def _use_frame(self, tool: PerceivedTool) -> None:
        """The use height of the plane frame and the tool's collision pieces (plane frame).

        The seen face is the top in use (plane z up); the tool reaches ``thickness`` below
        it (or below its lowest seen point), so the plane's origin stands at
        ``table_z + table_clearance - bottom`` and touches the object at mid-thickness.
        """
        local = tool.T_world_plane.inverse().apply(tool.points)
        top = float(np.percentile(local[:, 2], 99.0))
        bottom = min(float(local[:, 2].min()), top - tool.thickness)
        self.z_use = self.robot.layout.table_z + self.params.table_clearance - bottom
        self.contact_z = 0.5 * (top + bottom)
        prm = self.params
        # The pieces depend on the tool alone: kept on the robot, with the tool (so that its
        # id is not reused), for the next task or re-plan with the same tool.
        key = (id(tool), bottom, prm.tool_cell, prm.tool_margin)
        cached = self.robot.tool_cache.get(key)
        if cached is None or cached[0] is not tool:
            back = local.copy()
            back[:, 2] = bottom
            cells = grown_cells(np.vstack([local, back]), prm.tool_cell, prm.tool_margin)
            cached = (tool, RigidShapes.of([convex_hull(c) for c in cells]))
            self.robot.tool_cache[key] = cached
        self.pieces = cached[1]  # plane frame
        h = self.params.object_height
        self._object = RigidShapes.of([coal.Cylinder(float(self.task.object.radius), float(h))])
        self._object_z = self.robot.layout.table_z + h / 2

    # --- candidate sets -------------------------------------------------------------------
    @property
    def n_go(self) -> int:
        return 2 * self.tool.tool2d.n_grasp

    @property
    def has_via(self) -> bool:
        return any(route.via is not None for route in self.routes)

    def candidates(self, go: int) -> BoolArray:
        """(P,) push points usable for the motion and not under the hand of grasp go // 2."""
        return self.usable & ~self.tool.tool2d.covered[go // 2]

    # --- the rack grasp -------------------------------------------------------------------
    def rack_grasp(self, go: int) -> RackGrasp:
        """Grasp ``go`` on the rack, checked once along the whole pick: IK at the pre-grasp
        (from home, with seeded restarts), then warm-started in straight lines in to the
        grasp with the fingers open, up by the lift and out by the retreat with them closed
        on the tool (:func:`plan_grasp_sequence`; a hand as wide as olivia's, rising beside
        a peg, hits it), collision-free throughout: the robot against the world and the
        other rack objects (``neighbours``), the lifted tool against those objects. The
        lift is the highest of ``params.grasp.lifts`` that passes, a lower one tried only
        when another rack object stops the higher (a tool hung under another has little
        room above)."""
        grasp = self._rack.get(go)
        if grasp is not None:
            return grasp
        T_world_tcp = self._world_tcp(go)
        T_plane_tcp = self.tool.T_world_plane.inverse() @ T_world_tcp
        q_grasp, lift = self._pick(go, T_world_tcp, T_plane_tcp)
        planning = None if q_grasp is None else self.robot.config.planning_from_full(q_grasp)
        grasp = RackGrasp(T_world_tcp, T_plane_tcp, planning, lift)
        self._rack[go] = grasp
        return grasp

    def _pick(self, go: int, T_world_tcp: SE3, T_plane_tcp: SE3) -> tuple[FloatArray | None, float]:
        """The full configuration at grasp ``go`` and the pick's lift [m], or (None, 0.0)
        with the failure counted when no lift's pick passes."""
        robot = self.robot
        gripper = robot.config.gripper
        fingers = np.asarray(gripper.q_indices, dtype=int)
        start = robot.config.home.copy()
        start[fingers] = gripper.joint_positions(gripper.open_width)
        rng = np.random.default_rng(1000 + go)
        sequence = plan_grasp_sequence(T_world_tcp, self.params.grasp)
        inward = [sequence.pre_grasp, *_between(sequence.pre_grasp, sequence.grasp, 3)]
        q_grasp, why = self._walk(inward, start, rng, free_start=True)
        if q_grasp is None:
            self.failures[why] += 1
            return None, 0.0
        held = q_grasp.copy()
        held[fingers] = gripper.joint_positions(self._held_width(go // 2))
        for lift in self.params.grasp.lifts:
            sequence = plan_grasp_sequence(T_world_tcp, replace(self.params.grasp, lift=lift))
            outward = [
                *_between(sequence.grasp, sequence.lifted, 2),
                *_between(sequence.lifted, sequence.retreated, 2),
            ]
            out, why = self._walk(outward, held, rng, T_plane_tcp=T_plane_tcp)
            if out is not None:
                return q_grasp, lift
            if why != FAIL_NEIGHBOUR:
                # A lower lift is for the room under another tool. Where the world stops
                # the full lift (a peg, the board), the lower one would leave a tool held
                # far from its centre hanging on its other peg.
                break
        self.failures[why] += 1
        return None, 0.0

    def _walk(
        self,
        poses: list[SE3],
        q_start: FloatArray,
        rng: np.random.Generator,
        free_start: bool = False,
        T_plane_tcp: SE3 | None = None,
    ) -> tuple[FloatArray | None, str]:
        """IK through the TCP ``poses`` in order from ``q_start``, each collision-free (the
        world, the other rack objects) and no branch jump from the one before; with
        ``free_start`` the first is reached by a planned move (IK restarts, no jump
        check); with ``T_plane_tcp`` the tool moves with the hand, clear of the other rack
        objects. The last configuration and "", or None and the failure."""
        robot, neighbours = self.robot, self.neighbours
        q = q_start
        for k, target in enumerate(poses):
            free = free_start and k == 0
            found = robot.solve_tcp(target, q, rng, self.params.ik_restarts if free else 0)
            if (
                found is None
                or robot.collides_with_world(found)
                or (not free and _jump(found, q, robot))
            ):
                return None, FAIL_RACK
            if robot.hits(found, [(neighbours, False)]) is not None:
                return None, FAIL_NEIGHBOUR
            if T_plane_tcp is not None:
                T_world_plane = target @ T_plane_tcp.inverse()
                tool = self.pieces.placed(T_world_plane.rotation, T_world_plane.translation)
                if shapes_overlap(tool, neighbours, self.params.world_margin):
                    return None, FAIL_NEIGHBOUR
            q = found
        return q, ""

    def _held_width(self, g: int) -> float:
        """The fingers' opening [m] once closed on the tool at grasp candidate ``g``: its
        outline's width across the grasp axis, plus HELD_SLACK, at most fully open."""
        tool2d, gripper = self.tool.tool2d, self.robot.config.gripper
        reach = 0.5 * gripper.open_width
        width = chord_across(tool2d.outline, tool2d.grasp_points[g], tool2d.grasp_axes[g], reach)
        return min(gripper.open_width, width + HELD_SLACK)

    # --- the cheap stages, per leg --------------------------------------------------------
    def leg_sweep(self, leg: int) -> tuple[ToolSweep, BoolArray]:
        """The tool's 2D poses along ``leg`` for every push point, and (P,) whether its
        outline clears the object beyond the contact and the obstacles over the sweep."""
        cached = self._sweeps.get(leg)
        if cached is not None:
            return cached
        tool2d = self.tool.tool2d
        points = np.arange(tool2d.n_push)
        sweep = tool_sweep(self.task, tool2d, points, self.legs[leg], self.params.sweep_step)
        outline = np.einsum("mij,nj->mni", sweep.rot, tool2d.outline)  # (P, N, 2)
        clear = outline_clear_of_object(self.task, outline, sweep, self.params.contact_tolerance)
        m, k = np.nonzero(np.broadcast_to(clear[:, None], sweep.tool_origin.shape[:2]))
        hits = np.zeros(sweep.tool_origin.shape[:2], dtype=bool)
        hits[m, k] = tool_hits_task(self.task, sweep.tool_origin[m, k][:, None, :] + outline[m])
        clear &= ~hits.any(axis=1)
        self._sweeps[leg] = (sweep, clear)
        return sweep, clear

    def reachable(self, go: int, leg: int) -> BoolArray:
        """(P,) False where the hand at some sample is certainly beyond reach (the robot's
        admissible reach bound on the TCP positions)."""
        key = (go, leg)
        cached = self._reach.get(key)
        if cached is not None:
            return cached
        sweep, _ = self.leg_sweep(leg)
        T_plane_tcp = self._plane_tcp(go)
        # TCP position = origin + Rz(psi) t_plane_tcp (the plane frame is z up, turned by psi)
        t = T_plane_tcp.translation
        c, s = np.cos(sweep.heading), np.sin(sweep.heading)
        offset = np.stack([c * t[0] - s * t[1], s * t[0] + c * t[1]], axis=-1)  # (P, 2)
        xy = sweep.tool_origin + offset[:, None, :]
        z = np.full((*xy.shape[:2], 1), self.z_use + t[2])
        ok = np.asarray(self.robot.reach.within(np.concatenate([xy, z], axis=-1)).all(axis=1))
        self._reach[key] = ok
        return ok

    def _plane_tcp(self, go: int) -> SE3:
        """``T_plane_tcp`` of grasp ``go`` without the rack's IK check."""
        cached = self._rack.get(go)
        if cached is not None:
            return cached.T_plane_tcp
        return self.tool.T_world_plane.inverse() @ self._world_tcp(go)

    def _world_tcp(self, go: int) -> SE3:
        """``T_world_tcp`` of grasp ``go`` on the rack: :func:`fitted_grasp_pose` of
        candidate go // 2 (once per candidate, from the cloud near it; sunk to the tool's
        widest chord, short of the board), turned by pi about the approach for orientation
        1."""
        g, o = divmod(go, 2)
        T = self._grasp_poses.get(g)
        if T is None:
            tool, candidate = self.tool, self._grasps[g]
            # grasp_pose reads the cloud within 8 cm of the candidate at most
            near = tool.points[np.linalg.norm(tool.points - candidate.position, axis=1) < 0.15]
            T = fitted_grasp_pose(
                candidate, near, tool.approach, self.params.grasp, backstops(self.robot.layout)
            )
            self._grasp_poses[g] = T
        return T @ SE3(rotation_z(np.pi), np.zeros(3)) if o == 1 else T

    def cheap_ok(self, go: int, p: int, leg: int) -> bool:
        """The push passes the checks that need no IK: a candidate, its outline clear in 2D
        and the hand within reach. Exact for 0: a push failing them is infeasible."""
        if not self.candidates(go)[p]:
            return False
        _, clear = self.leg_sweep(leg)
        return bool(clear[p]) and bool(self.reachable(go, leg)[p])

    # --- one push -------------------------------------------------------------------------
    def push(self, go: int, p: int, leg: int) -> PushOutcome:
        """Push point ``p`` of grasp ``go`` along ``leg``, every check (cached)."""
        table = self._pushes.setdefault((go, leg), {})
        outcome = table.get(p)
        if outcome is None:
            outcome = self._check_push(go, p, leg)
            table[p] = outcome
            if not outcome.feasible:
                self.failures[outcome.reason] += 1
        return outcome

    def _sweep_frames(
        self, go: int, p: int, leg: int
    ) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray]:
        """The tool's plane frame (z up) and the TCP along the sweep: rotations (3, 3) and
        positions (K, 3) of each, world frame [m]. Cached."""
        key = (go, p, leg)
        frames = self._frames.get(key)
        if frames is None:
            frames = self._compute_frames(go, p, leg)
            self._frames[key] = frames
        return frames

    def _compute_frames(
        self, go: int, p: int, leg: int
    ) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray]:
        sweep, _ = self.leg_sweep(leg)
        R_plane = rotation_z(float(sweep.heading[p]))
        t_planes = np.column_stack([sweep.tool_origin[p], np.full(len(sweep.centres), self.z_use)])
        T_plane_tcp = self._plane_tcp(go)
        return (
            R_plane,
            t_planes,
            R_plane @ T_plane_tcp.rotation,
            t_planes + R_plane @ T_plane_tcp.translation,
        )

    def first_configuration(self, go: int, p: int, leg: int) -> FloatArray | None:
        """The full configuration (nq,) at the push's first sample: IK from home with
        seeded restarts (the same whoever asks first: the bound or the sweep); None when
        it fails or the robot collides with the world there. Cached."""
        key = (go, p, leg)
        if key in self._first:
            return self._first[key]
        robot = self.robot
        self.first_samples += 1
        _, _, R_tcp, t_tcps = self._sweep_frames(go, p, leg)
        rng = np.random.default_rng(((go * 997 + p) * 31 + leg) * 7)
        q = robot.solve_tcp(
            _proper_pose(R_tcp, t_tcps[0]), robot.config.home, rng, self.params.ik_restarts
        )
        if q is not None and robot.collides_with_world(q):
            q = None
        self._first[key] = q
        return q

    def start_bound(self, go: int, p: int, leg: int) -> float:
        """An upper bound on the push's utility from its first sample alone: 0 when a
        check without IK fails, the rack grasp cannot be taken or the first IK fails, else
        min(1, c1 det(JJ^T)) + c2 there (L_min along the sweep is at most that)."""
        key = (go, p, leg)
        bound = self._start_bounds.get(key)
        if bound is None:
            bound = 0.0
            if self.cheap_ok(go, p, leg) and self.rack_grasp(go).q is not None:
                q = self.first_configuration(go, p, leg)
                if q is not None:
                    bound = min(1.0, self.robot.c1 * self.robot.manipulability(q)) + self.params.c2
            self._start_bounds[key] = bound
        return bound

    def _check_push(self, go: int, p: int, leg: int) -> PushOutcome:
        robot, prm = self.robot, self.params
        sweep, clear = self.leg_sweep(leg)
        R_plane, t_planes, R_tcp, t_tcps = self._sweep_frames(go, p, leg)
        ends = (0, len(t_planes) - 1)
        planes = [SE3(R_plane, t_planes[k]) for k in ends]
        tcps = [SE3(R_tcp, t_tcps[k]) for k in ends]

        def failed(reason: str) -> PushOutcome:
            return PushOutcome(
                False, reason, 0.0, np.zeros((0, robot.n)), tcps[0], tcps[1], planes[0], planes[1]
            )

        if not self.candidates(go)[p]:
            return failed("not a candidate push point")
        if self.rack_grasp(go).q is None:
            return failed(FAIL_RACK)
        if not clear[p]:
            return failed(FAIL_2D)
        if not self.reachable(go, leg)[p]:
            return failed(FAIL_REACH)
        tool_shapes = [self.pieces.placed(R_plane, t) for t in t_planes]
        if any(shapes_overlap(s, robot.static_shapes, prm.world_margin) for s in tool_shapes):
            return failed(FAIL_TOOL_WORLD)
        self.pushes_checked += 1
        first = self.first_configuration(go, p, leg)
        if first is None:
            return failed(FAIL_IK)
        q = first
        qs, lmin = [], np.inf
        eye = np.eye(3)
        rng = np.random.default_rng(0)  # unused: no restarts along the sweep
        for k, shapes in enumerate(tool_shapes):
            if k > 0:
                previous = q
                solved = robot.solve_tcp(_proper_pose(R_tcp, t_tcps[k]), q, rng, 0)
                if solved is None:
                    return failed(FAIL_IK)
                q = solved
                if _jump(q, previous, robot):
                    return failed(FAIL_JUMP)
                if robot.collides_with_world(q):
                    return failed(FAIL_COLLISION)
            obj = self._object.placed(eye, np.array([*sweep.centres[k], self._object_z]))
            hit = robot.hits(q, [(shapes, True), (obj, False)])
            if hit is not None:
                return failed((FAIL_TOOL_ARM, FAIL_OBJECT)[hit])
            lmin = min(lmin, robot.manipulability(q))
            qs.append(robot.config.planning_from_full(q))
        return PushOutcome(
            True, "", float(lmin), np.array(qs), tcps[0], tcps[1], planes[0], planes[1]
        )

    # --- utility --------------------------------------------------------------------------
    def push_utility(self, outcome: PushOutcome) -> float:
        """Alg. 4: min(1, c1 L_min) + c2 for a feasible push, else 0."""
        if not outcome.feasible:
            return 0.0
        return min(1.0, self.robot.c1 * outcome.lmin) + self.params.c2

    def via_utility(self, first: PushOutcome, second: PushOutcome) -> float:
        """Alg. 6 with eq. 23: the two pushes' utility, penalised in log space by the TCP's
        pose change (position [m], rotation [rad]) and the joints' change at the via point."""
        if not (first.feasible and second.feasible):
            return 0.0
        lmin = min(first.lmin, second.lmin)
        a, b = first.T_world_tcp_end, second.T_world_tcp_start
        penalty = pose_change(a.rotation, a.translation, b.rotation, b.translation)
        dq = wrap_angle(first.q[-1] - second.q[0])
        penalty += float(dq @ dq)
        u = min(1.0, self.robot.c1 * lmin) + self.params.c2
        return float(u * np.exp(-self.params.beta * penalty))

    def via_penalty_bound(self, go: int, route: int, p1: int, p2: int, joints: bool) -> float:
        """A lower bound on eq. 23's penalty of (go, route, p1, p2): the TCP's pose change at
        the via point (known without IK), and with ``joints`` the joints' change too, from
        the full first push and the second push's first-sample IK (both exact)."""
        first_leg, second_leg = self.routes[route].legs
        _, _, R1, t1 = self._sweep_frames(go, p1, first_leg)
        _, _, R2, t2 = self._sweep_frames(go, p2, second_leg)
        penalty = pose_change(R1, t1[-1], R2, t2[0])
        if joints:
            first = self.push(go, p1, first_leg)
            q2 = self.first_configuration(go, p2, second_leg)
            if first.feasible and q2 is not None:
                dq = wrap_angle(first.q[-1] - self.robot.config.planning_from_full(q2))
                penalty += float(dq @ dq)
        return penalty

    def first_push_bound(self, go: int, route: int, p: int) -> float:
        """The first push's own utility: it bounds any action starting with it (a via
        action's utility never exceeds its first push's, and is 0 if that one fails)."""
        return self.push_utility(self.push(go, p, self.routes[route].legs[0]))

    def utility(self, action: tuple[int, ...]) -> float:
        """Reward of a full action: (go, p) for a direct route, (go, v, p1, p2) for via."""
        if not self.routes:
            return 0.0
        if not self.has_via:
            go, p = action
            return self.push_utility(self.push(go, p, self.routes[0].legs[0]))
        go, v, p1, p2 = action
        if not (self.candidates(go)[p1] and self.candidates(go)[p2]):
            return 0.0
        first, second = self.routes[v].legs
        outcome = self.push(go, p1, first)
        if not outcome.feasible:
            return 0.0
        return self.via_utility(outcome, self.push(go, p2, second))

    def actions(self) -> list[tuple[int, ...]]:
        """Every action of the space: candidate push points only."""
        out: list[tuple[int, ...]] = []
        if not self.routes:
            return out
        for go in range(self.n_go):
            points = [int(p) for p in np.nonzero(self.candidates(go))[0]]
            if not self.has_via:
                out += [(go, p) for p in points]
                continue
            for v in range(len(self.routes)):
                out += [(go, v, p1, p2) for p1 in points for p2 in points]
        return out


def pose_change(R_a: FloatArray, t_a: FloatArray, R_b: FloatArray, t_b: FloatArray) -> float:
    """|t_a - t_b|^2 [m^2] + angle(R_a^T R_b)^2 [rad^2]: eq. 23's pose term."""
    cos = np.clip((np.trace(R_a.T @ R_b) - 1.0) / 2.0, -1.0, 1.0)
    return float(np.sum((t_a - t_b) ** 2)) + float(np.arccos(cos)) ** 2


def _proper_pose(rotation: FloatArray, translation: FloatArray) -> SE3:
    """An SE3 of a rotation composed of proper ones, without SE3's check: on the IK's hot
    path that check costs more than the IK step it feeds."""
    pose = object.__new__(SE3)
    object.__setattr__(pose, "rotation", rotation)
    object.__setattr__(pose, "translation", translation)
    return pose


def _between(a: SE3, b: SE3, samples: int) -> list[SE3]:
    """``samples`` poses evenly along the straight line from ``a`` (left out) to ``b``,
    with ``a``'s rotation (the pick's straight moves keep the hand's)."""
    return [
        SE3(a.rotation, (1.0 - s) * a.translation + s * b.translation)
        for s in np.arange(1, samples + 1) / samples
    ]


def _jump(q: FloatArray, previous: FloatArray, robot: ToolUseRobot) -> bool:
    """Whether a planning joint moved more than ``max_joint_step`` between two samples."""
    step = robot.config.planning_from_full(q) - robot.config.planning_from_full(previous)
    return bool(np.max(np.abs(step)) > robot.params.max_joint_step)
