"""The executor in SAPIEN: olivia tracks a timed trajectory, stops on an obstacle in its way
and on an excessive tracking error, and runs a tracked push with the same code."""

from __future__ import annotations

import numpy as np
import pytest

from toolcog.errors import ToolcogError
from toolcog.functionality.limb import frame_in_limb, limb_geometry, surface_samples
from toolcog.functionality.objects import ObjectSpec
from toolcog.kinematics.poses import SE3
from toolcog.kinematics.robot_config import load_robot_config
from toolcog.motion.cartesian_tracking import track_motion
from toolcog.motion.executor import Executor, ExecutorOptions
from toolcog.motion.task_controllers import MotionParams, plan_push
from toolcog.motion.task_trajectory import timed_from_joint_path
from toolcog.motion.timing import TimingOptions, time_path
from toolcog.motion.trajectory import robot_limits
from toolcog.motion.trajectory_checks import limit_ratios
from toolcog.sim.world import PlacedObject, World
from toolcog.sim.world_drive import WorldJointDrive

# Control at the physics rate (250 Hz) on the World's drives (K = 1e5, D = 2e3, with
# velocity feed-forward): at up to ~1.5 rad/s the joints stay within ~1.5 mrad.
PERIOD = 0.004
TRACKING_BOUND = 3e-3  # [rad] largest error of any joint along the motion


@pytest.fixture(scope="module")
def olivia():
    return load_robot_config("olivia")


@pytest.fixture(scope="module")
def world():
    return World(cameras=())


@pytest.fixture()
def fresh(world, olivia):
    """The world with the robot at its configured home and no objects."""
    for name in list(world.objects):
        world.remove_object(name)
    world.set_joint_positions(olivia.home)
    return world


def swing(olivia) -> np.ndarray:
    """Home -> waist turned and arm reaching out -> back: a 3-waypoint path (3, 10)."""
    q0 = olivia.planning_from_full(olivia.home)
    # the waist turns right and leans back: olivia's torso turns and leans only that way
    reach = q0 + np.array([0.1, -0.8, -0.15, 0.5, 0.4, -0.4, 0.6, 0.5, -0.3, 0.6])
    return np.array([q0, reach, q0])


def test_a_timed_trajectory_is_tracked_closely(fresh, olivia):
    trajectory = time_path(
        swing(olivia), robot_limits(olivia), olivia.planning_joints, TimingOptions(period=PERIOD)
    )
    hand: list[np.ndarray] = []
    result = Executor(WorldJointDrive(fresh)).execute(
        trajectory, on_cycle=lambda t: hand.append(fresh.link_pose("panda_hand").translation)
    )
    assert result.success, result.message
    assert result.reason == "completed"
    assert len(hand) == result.tracking_error.cycles
    error = result.tracking_error
    assert error.max < TRACKING_BOUND
    assert error.rms < 0.5 * TRACKING_BOUND
    assert error.max_per_joint.shape == (olivia.n_planning,)
    assert error.cycles >= len(trajectory.times) - 1
    np.testing.assert_allclose(result.final_q, trajectory.q[-1], atol=TRACKING_BOUND)
    # It really moved: the arm went out and came back.
    assert np.max(np.abs(trajectory.q - trajectory.q[0])) > 0.5


def test_an_obstacle_in_the_way_stops_it_with_the_contact(fresh, olivia):
    path = swing(olivia)
    trajectory = time_path(path, robot_limits(olivia), olivia.planning_joints)
    # A box where the hand passes half way out.
    fresh.set_joint_positions(olivia.full_from_planning(0.5 * (path[0] + path[1])))
    where = fresh.link_pose("panda_hand").translation
    fresh.set_joint_positions(olivia.home)
    box = PlacedObject(
        "obstacle", ObjectSpec("box", (0.08, 0.08, 0.08)), SE3.from_translation(where)
    )
    fresh.add_object(box, kinematic=True)
    result = Executor(WorldJointDrive(fresh)).execute(trajectory)
    assert not result.success
    assert result.reason == "contact", result.message
    assert {c.other for c in result.contacts} == {"obstacle"}
    assert 0.0 < result.time < 0.5 * trajectory.duration
    # Allowed to touch it, the robot is blocked by it instead: the tracking error stops it.
    fresh.set_joint_positions(olivia.home)
    blocked = Executor(WorldJointDrive(fresh)).execute(trajectory, allowed_contacts={"obstacle"})
    assert blocked.reason == "tracking_error", blocked.message


def test_an_absurd_error_threshold_stops_it_at_once(fresh, olivia):
    trajectory = time_path(swing(olivia), robot_limits(olivia), olivia.planning_joints)
    options = ExecutorOptions(max_tracking_error=1e-7)
    result = Executor(WorldJointDrive(fresh), options).execute(trajectory)
    assert result.reason == "tracking_error"
    assert result.tracking_error.cycles <= 3
    assert result.tracking_error.max > 1e-7


def test_a_robot_away_from_the_start_does_not_move(fresh, olivia):
    path = swing(olivia)
    trajectory = time_path(path[1:], robot_limits(olivia), olivia.planning_joints)
    result = Executor(WorldJointDrive(fresh)).execute(trajectory)
    assert result.reason == "start_mismatch"
    assert result.tracking_error.cycles == 0
    np.testing.assert_allclose(fresh.joint_positions(), olivia.home, atol=1e-6)


def test_a_period_other_than_the_drives_is_refused(fresh, olivia):
    trajectory = time_path(
        swing(olivia), robot_limits(olivia), olivia.planning_joints, TimingOptions(period=0.01)
    )
    with pytest.raises(ToolcogError, match="control period"):
        Executor(WorldJointDrive(fresh)).execute(trajectory)
    with pytest.raises(ToolcogError, match="whole number"):
        WorldJointDrive(fresh, 0.005)


def test_a_tracked_push_runs_on_the_executor(fresh, olivia):
    robot = olivia.robot
    limb = limb_geometry(robot, 0.0)
    body = frame_in_limb(robot, "palm").inverse().apply(surface_samples(limb, 0.004)[0])
    table_z = fresh.layout.table_z
    # within the palm's reach, where the tracked path is smooth (no fast joint motion)
    center = np.array([0.65, -0.25, table_z + 0.03])
    motion = plan_push((1, 0, 0), center, 0.025, 0.06, table_z, body, 0.1, MotionParams())
    held = {"torso_lift_joint": 0.1, "torso_pitch_joint": 0.0}
    held |= {"panda_finger_joint1": 0.0, "panda_finger_joint2": 0.0}
    # A tight IK tolerance: the 1 mm default lets samples jitter, which is jerk.
    path = track_motion(robot, "palm", motion, olivia.home, rate=50, fixed_joints=held, tol=1e-5)
    assert path.success
    limits = robot_limits(olivia)
    trajectory = timed_from_joint_path(
        path, olivia.planning_q, olivia.planning_joints, limits, PERIOD
    )
    v, a, j = limit_ratios(trajectory, limits)
    assert max(v, a, j) <= 1 + 1e-6
    assert motion.duration <= trajectory.duration < 2 * motion.duration
    cylinder = PlacedObject(
        "object", ObjectSpec("cylinder", (0.05, 0.05, 0.06)), SE3.from_translation(center)
    )
    fresh.add_object(cylinder)
    fresh.set_joint_positions(path.q[0])
    result = Executor(WorldJointDrive(fresh)).execute(trajectory, allowed_contacts={"object"})
    assert result.success, result.message
    assert result.tracking_error.max < TRACKING_BOUND
    moved = fresh.object_pose("object").translation - center
    assert np.linalg.norm(moved - [0.1, 0.0, 0.0]) < 0.02
    # The same push is stopped when the object is not among the allowed contacts.
    fresh.set_object_pose("object", SE3.from_translation(center))
    fresh.set_joint_positions(path.q[0])
    result = Executor(WorldJointDrive(fresh)).execute(trajectory)
    assert result.reason == "contact" and result.contacts[0].other == "object"
