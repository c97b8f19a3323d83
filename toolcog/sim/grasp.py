"""A physical grasp in SAPIEN: the fingers close with a bounded force on a free tool and
friction carries it; nothing welds, attaches or teleports the tool.

The gripper's finger joints get PD drives whose force is capped at the grip force, so
commanding them past the tool's width squeezes it with that force; their pads and the tool
get high-friction PhysX materials. :class:`Picker` runs a :class:`GraspSequence`: the arm
goes to the pre-grasp, straight in, the fingers close, the arm lifts and retreats; every
arm motion goes through :meth:`Picker.execute`, the one place that streams joint targets.
The slip of the tool in the hand (pose change in the TCP frame) is measured on the way.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import sapien

from toolcog.errors import ToolcogError
from toolcog.kinematics.ik import solve_ik
from toolcog.kinematics.kinematics import forward_kinematics
from toolcog.kinematics.poses import SE3, FloatArray
from toolcog.kinematics.robot_config import GripperSpec, RobotConfig
from toolcog.kinematics.robot_model import RobotModel
from toolcog.motion.cartesian_tracking import JointPath, lock_joints, track_motion
from toolcog.motion.grasp_sequence import GraspSequence, straight_move
from toolcog.motion.slip import NO_SLIP, Slip, in_hand_pose, slip_between
from toolcog.motion.task_controllers import TaskMotion
from toolcog.sim.world import World

#: Friction of the finger pads (rubber).
PAD_FRICTION = 1.2
#: Radius of the pads' contact patch for torsional friction [m] (PhysX models none at a
#: point contact; a rubber pad squeezed flat resists twisting).
PAD_PATCH_RADIUS = 0.005


@dataclass(frozen=True)
class GripperDrive:
    """The gripper as SAPIEN drives it: its fingers coupled as one mechanism that squeezes
    with a set force.

    Every physics step each finger's drive target is the fingers' mean position less
    ``force / stiffness``: a stiff spring keeps the fingers symmetric (as the one motor
    and its linkage of a parallel gripper do) and squeezes with ``force`` once they touch;
    ``damping`` sets the free closing speed to about ``force / damping``.

    Fields:
        joints: finger joint names.
        open: joint position of each finger when open [m].
        force: grip force [N].
        speed: free closing speed [m/s].
        stiffness: finger drive stiffness [N/m].
    """

    joints: tuple[str, ...]
    open: float
    force: float
    speed: float = 0.05
    stiffness: float = 1.0e5

    @property
    def damping(self) -> float:
        """Drive damping [N s/m] giving the closing speed."""
        return self.force / self.speed

    @staticmethod
    def from_spec(spec: GripperSpec) -> GripperDrive:
        """The drives of a configured gripper: its open width as joint positions, its grip
        force."""
        return GripperDrive(
            joints=spec.joints, open=spec.joint_per_width * spec.open_width, force=spec.force
        )


def prepare_gripper(world: World, gripper: GripperDrive, friction: float = PAD_FRICTION) -> None:
    """Force-capped drives on the finger joints and rubber pads on the finger links."""
    joints = {j.name: j for j in world.robot.get_active_joints()}
    missing = [n for n in gripper.joints if n not in joints]
    if missing:
        raise ToolcogError(f"the robot has no joint(s) {missing}; joints: {', '.join(joints)}")
    material = sapien.physx.PhysxMaterial(friction, friction, 0.0)
    for name in gripper.joints:
        joint = joints[name]
        # the cap leaves room for the centring spring on top of the squeeze
        joint.set_drive_property(
            gripper.stiffness, gripper.damping, force_limit=3.0 * gripper.force, mode="force"
        )
        for shape in joint.child_link.get_collision_shapes():
            shape.set_physical_material(material)
            shape.set_patch_radius(PAD_PATCH_RADIUS)
            shape.set_min_patch_radius(PAD_PATCH_RADIUS)


@dataclass
class PickReport:
    """What happened during a pick.

    Fields:
        lifted: the tool left its support and stayed in the hand to the end.
        slip_carry: worst slip while lifting, retreating and holding (after closing).
        slip_hold: worst slip during the final hold.
        tool_rise: height the tool's origin rose from where it rested [m].
        tracking_error: largest joint tracking error of the arm over the moves [rad].
        reason: why it failed ("" when it did not).
        T_tcp_tool_grasped: the tool's pose in the TCP frame right after closing.
    """

    lifted: bool = False
    slip_carry: Slip = NO_SLIP
    slip_hold: Slip = NO_SLIP
    tool_rise: float = 0.0
    tracking_error: float = 0.0
    reason: str = ""
    T_tcp_tool_grasped: SE3 | None = None


@dataclass
class PushReport:
    """What happened during a push with a held tool: ``done`` (the motion ran), the worst
    slip of the tool in the hand during the push and while carrying it to the push's start,
    and why it did not run ("" when it did)."""

    done: bool = False
    slip: Slip = NO_SLIP
    slip_carry: Slip = NO_SLIP
    reason: str = ""


class Picker:
    """Runs a pick in ``world`` with the robot of its configuration.

    The arm moves the configured planning joints; the gripper is the configured one; the
    TCP's pose in the simulation is that of the end-effector link composed with the
    model's fixed ``T_ee_tcp``.
    """

    def __init__(self, world: World, config: RobotConfig | None = None) -> None:
        config = config or world.robot_config
        robot = config.robot
        if list(world.joint_names) != robot.joint_names:
            raise ToolcogError(
                f"world joints {world.joint_names} differ from the model's {robot.joint_names}"
            )
        self.world, self.config, self.robot = world, config, robot
        self.tcp = config.tcp
        self.gripper = GripperDrive.from_spec(config.gripper)
        self.arm = np.asarray(config.planning_q, dtype=int)
        self.fingers = np.asarray(config.gripper.q_indices, dtype=int)
        self.held = [n for n in robot.joint_names if n not in config.planning_joints]
        self.T_ee_tcp = forward_kinematics(robot, config.home, config.end_effector).inverse() @ (
            forward_kinematics(robot, config.home, config.tcp)
        )
        prepare_gripper(world, self.gripper)
        self.squeezing = False
        self._watch: list[tuple[str, SE3, FloatArray]] = []  # (tool name, T_tcp_tool reference)
        self.worst = NO_SLIP

    # -- the one place that moves the arm ------------------------------------------------
    def execute(self, path: JointPath) -> float:
        """Stream ``path`` to the joint drives at the physics rate; returns the largest arm
        tracking error seen [rad]."""
        world = self.world
        dt = world.layout.timestep
        worst = 0.0
        for k in range(int(np.ceil(path.times[-1] / dt))):
            q = path.at((k + 1) * dt)
            self._command(q[self.arm])
            world.step()
            self._measure()
            worst = max(
                worst, float(np.max(np.abs(world.joint_positions()[self.arm] - q[self.arm])))
            )
        return worst

    def _command(self, q_arm: FloatArray) -> None:
        targets = self.world.joint_targets()
        targets[self.arm] = q_arm
        targets[self.fingers] = self._finger_targets()
        self.world.set_joint_targets(targets)

    def _finger_targets(self) -> FloatArray:
        g = self.gripper
        if not self.squeezing:
            return np.full(len(self.fingers), g.open)
        mean = float(np.mean(self.world.joint_positions()[self.fingers]))
        return np.full(len(self.fingers), mean - g.force / g.stiffness)

    def wait(self, duration: float) -> None:
        """Hold the arm's targets for ``duration`` [s]."""
        q = self.world.joint_targets()[self.arm]
        for _ in range(round(duration / self.world.layout.timestep)):
            self._command(q)
            self.world.step()
            self._measure()

    # -- gripper ---------------------------------------------------------------------------
    def open_gripper(self) -> None:
        """Fingers to the open position at once (before an approach)."""
        self.squeezing = False
        q = self.world.joint_positions()
        q[self.fingers] = self.gripper.open
        self.world.set_joint_positions(q)

    def close_gripper(self, timeout: float = 2.0, settle: float = 0.3) -> float:
        """Close the fingers until they stop (on the tool, or shut), then squeeze for
        ``settle`` [s]; returns the opening left (mean finger position) [m]."""
        self.squeezing = True
        dt = self.world.layout.timestep
        q_arm = self.world.joint_targets()[self.arm]
        t, still = 0.0, 0.0
        while t < timeout and still < 0.05:
            self._command(q_arm)
            self.world.step()
            t += dt
            speed = np.abs(self.world.robot.get_qvel()[self.fingers]).max()
            still = still + dt if speed < 0.1 * self.gripper.speed and t > 0.1 else 0.0
        self.wait(settle)
        return float(np.mean(self.world.joint_positions()[self.fingers]))

    # -- slip --------------------------------------------------------------------------------
    def tcp_pose(self) -> SE3:
        """``T_world_tcp`` in the simulation now."""
        return self.world.link_pose(self.config.end_effector) @ self.T_ee_tcp

    def in_hand(self, tool: str) -> SE3:
        """``T_tcp_tool`` of object ``tool`` now, from the simulator."""
        return in_hand_pose(self.tcp_pose(), self.world.object_pose(tool))

    def watch(self, tool: str) -> None:
        """Measure the slip of ``tool`` from now on, against its pose in the hand now, at
        the tool point now at the TCP (the sliding between pads and tool)."""
        ref = self.in_hand(tool)
        self._watch = [(tool, ref, ref.inverse().translation)]
        self.worst = NO_SLIP

    def slip(self, tool: str, T_tcp_tool_ref: SE3) -> Slip:
        """Slip of ``tool`` since ``T_tcp_tool_ref``, at the tool point then at the TCP."""
        return slip_between(
            T_tcp_tool_ref, self.in_hand(tool), T_tcp_tool_ref.inverse().translation
        )

    def _measure(self) -> None:
        for tool, ref, point in self._watch:
            self.worst = self.worst.worst(slip_between(ref, self.in_hand(tool), point))

    # -- paths ---------------------------------------------------------------------------------
    def joint_move(self, q_goal: FloatArray, speed: float = 0.6) -> JointPath:
        """Minimum-jerk joint interpolation from the current targets to ``q_goal``, the
        fastest joint at mean ``speed`` [rad/s] (to be replaced by a planned, timed path)."""
        q0 = self.world.joint_targets()
        q1 = np.asarray(q_goal, dtype=float)
        duration = max(0.5, float(np.max(np.abs(q1 - q0)[self.arm])) / speed)
        times = np.linspace(0.0, duration, max(2, int(duration * 50) + 1))
        s = times / duration
        s = s**3 * (10.0 - 15.0 * s + 6.0 * s * s)
        q = q0 + s[:, None] * (q1 - q0)
        zeros = np.zeros(len(times))
        return JointPath(times, q, zeros, zeros, True)

    def straight(
        self,
        T_start: SE3,
        T_end: SE3,
        q0: FloatArray,
        speed: float,
        model: RobotModel | None = None,
        frame: str | None = None,
    ) -> JointPath:
        """Joint path moving ``frame`` (default the TCP) of ``model`` (default the robot's)
        on a straight line (IK tracking from ``q0``), non-arm joints held."""
        model = model or self.robot
        held = {n: float(q0[self.robot.joint_names.index(n)]) for n in self.held}
        motion = straight_move(T_start, T_end, speed)
        return track_motion(model, frame or self.tcp, motion, q0, fixed_joints=held)

    def solve(
        self,
        T_world_frame: SE3,
        rng: np.random.Generator,
        model: RobotModel | None = None,
        frame: str | None = None,
        restarts: int = 30,
    ) -> FloatArray | None:
        """An IK solution (nq,) putting ``frame`` (default the TCP) of ``model`` (default the
        robot's) at ``T_world_frame``, non-arm joints as commanded now; None when none."""
        model = model or self.robot
        q0 = self.world.joint_targets()
        q0[self.fingers] = self.world.joint_positions()[self.fingers]
        held = {n: float(q0[self.robot.joint_names.index(n)]) for n in self.held}
        reduced, kept = lock_joints(model, held) if held else (model, np.arange(len(q0)))
        result = solve_ik(
            reduced, frame or self.tcp, T_world_frame, q0[kept], rng=rng, restarts=restarts
        )
        if not result.success:
            return None
        q = q0.copy()
        q[kept] = result.q
        return q

    def straight_in(
        self,
        T_target: SE3,
        T_outside: SE3,
        rng: np.random.Generator,
        speed: float,
        model: RobotModel | None = None,
        frame: str | None = None,
    ) -> JointPath | None:
        """A straight joint path of ``frame`` from ``T_outside`` in to ``T_target``, found
        from an IK solution at the target tracked back out (so the target is reached on
        the branch it was solved on); None when there is none."""
        q_target = self.solve(T_target, rng, model, frame)
        if q_target is None:
            return None
        out = self.straight(T_target, T_outside, q_target, speed, model, frame)
        if not out.success:
            return None
        return JointPath(
            out.times, out.q[::-1].copy(), out.position_error[::-1], out.rotation_error[::-1], True
        )

    # -- the pick ------------------------------------------------------------------------------
    def pick(
        self,
        tool: str,
        sequence: GraspSequence,
        rng: np.random.Generator,
        speed: float = 0.08,
        hold: float = 2.0,
    ) -> PickReport:
        """Pick object ``tool``: pre-grasp, straight in, close, lift, retreat, hold."""
        report = PickReport()
        lift_height = float(sequence.lifted.translation[2] - sequence.grasp.translation[2])
        start_z = self.world.object_pose(tool).translation[2]
        self.open_gripper()
        inward = self.straight_in(sequence.grasp, sequence.pre_grasp, rng, speed)
        if inward is None:
            report.reason = "no IK path straight in to the grasp"
            return report
        err = self.execute(self.joint_move(inward.q[0]))
        err = max(err, self.execute(inward))
        self.close_gripper()
        report.T_tcp_tool_grasped = self.in_hand(tool)
        self.watch(tool)
        lift = self.straight(sequence.grasp, sequence.lifted, inward.q[-1], speed)
        err = max(err, self.execute(lift))
        retreat = self.straight(sequence.lifted, sequence.retreated, lift.q[-1], speed)
        err = max(err, self.execute(retreat))
        report.slip_carry = self.worst
        self.watch(tool)
        self.wait(hold)
        report.slip_hold = self.worst
        report.slip_carry = report.slip_carry.worst(self.slip(tool, report.T_tcp_tool_grasped))
        report.tracking_error = err
        report.tool_rise = float(self.world.object_pose(tool).translation[2] - start_z)
        report.lifted = report.tool_rise > 0.5 * lift_height and report.slip_carry.mm < 20.0
        if not (lift.success and retreat.success):
            report.reason = "the lift or retreat has no IK path"
        elif not report.lifted:
            report.reason = "the tool did not come up with the hand"
        return report

    # -- tool use ----------------------------------------------------------------------------
    def push(
        self,
        tool: str,
        held: RobotModel,
        frame: str,
        motion: TaskMotion,
        rng: np.random.Generator,
        clearance: float = 0.3,
        speed: float = 0.1,
    ) -> PushReport:
        """Push with the held ``tool``: ``held`` is the robot model holding it (the tool's
        ``frame`` on it, eq. 20); the frame goes to ``clearance`` [m] above the motion's
        start, straight down to it, then along ``motion`` (a task controller's), tracked
        exactly as the hand's own frames are. The slip is measured during the push."""
        report = PushReport()
        start = motion.pose_at(0.0)
        above = SE3(start.rotation, start.translation + np.array([0.0, 0.0, clearance]))
        down = self.straight_in(start, above, rng, speed, held, frame)
        if down is None:
            report.reason = "no IK path down to the push's start"
            return report
        self.watch(tool)
        self.execute(self.joint_move(down.q[0]))
        self.execute(down)
        report.slip_carry = self.worst
        held_joints = {n: float(down.q[-1][self.robot.joint_names.index(n)]) for n in self.held}
        path = track_motion(held, frame, motion, down.q[-1], fixed_joints=held_joints)
        if not path.success:
            report.reason = "the push has no IK path"
            return report
        self.watch(tool)
        self.execute(path)
        report.slip = self.worst
        report.done = True
        return report
