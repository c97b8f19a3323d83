"""The robot's operations over the bus: a SimRobotIO served on the in-process bus and asked
through RemoteRobotIO does what the same SimRobotIO does when called directly, and a bad
request is refused with its reason while the robot keeps serving."""

from __future__ import annotations

import threading

import numpy as np
import pytest

from toolcog.functionality.objects import ObjectSpec
from toolcog.kinematics.poses import SE3
from toolcog.messages import Keys, decode, encode
from toolcog.messages.common import ErrorReport, Health
from toolcog.messages.robot_io import ROBOT_OPS, RobotQuery, WaitFor
from toolcog.motion.executor import ExecutionResult
from toolcog.motion.timing import TimingOptions, time_path
from toolcog.motion.trajectory import TimedTrajectory, robot_limits
from toolcog.sim.sim_robot_io import SimRobotIO
from toolcog.sim.world import PlacedObject, World
from toolcog_services.local_bus import LocalBus
from toolcog_services.node import ServiceNode
from toolcog_services.robot_io_remote import RemoteRobotIO, RobotIOError, serve_robot_io

KEYS = Keys("unit")


@pytest.fixture(scope="module")
def served():
    """One world's robot served on a local bus: (world, local io, remote io, bus)."""
    world = World(cameras=())
    far_box = SE3.from_translation([2.0, 0.0, 1.0])  # out of reach, watched by the tests
    world.add_object(PlacedObject("box", ObjectSpec("box", (0.05,) * 3), far_box), kinematic=True)
    io = SimRobotIO(world)
    bus = LocalBus()
    node = ServiceNode(bus, KEYS, "sim", "test", log=lambda _text: None)
    serve_robot_io(node, io, threading.Lock())
    node.start()
    return world, io, RemoteRobotIO(bus, KEYS, timeout_s=30.0), bus


def swing(world: World, io: SimRobotIO) -> TimedTrajectory:
    """Home -> arm reaching out -> back, timed at the robot's control period."""
    config = world.robot_config
    q0 = config.planning_from_full(config.home)
    reach = q0 + np.array([0.1, -0.6, -0.1, 0.4, 0.3, -0.3, 0.5, 0.4, -0.2, 0.5])
    return time_path(
        np.array([q0, reach, q0]),
        robot_limits(config),
        config.planning_joints,
        TimingOptions(period=io.control_period),
    )


def at_home(world: World) -> None:
    world.set_joint_positions(world.robot_config.home)


def same_result(a: ExecutionResult, b: ExecutionResult) -> None:
    assert (a.success, a.reason, a.message, a.time) == (b.success, b.reason, b.message, b.time)
    np.testing.assert_array_equal(a.final_q, b.final_q)
    np.testing.assert_array_equal(a.tracking_error.max_per_joint, b.tracking_error.max_per_joint)
    assert a.tracking_error.cycles == b.tracking_error.cycles
    assert a.contacts == b.contacts


def test_every_operation_is_served(served) -> None:
    _, _, remote, bus = served
    health = decode(bus.query(KEYS.health("sim"), b"", timeout_s=1)[0].payload, Health)
    robot = sorted(k for k in health.answers if k != KEYS.health("sim"))
    assert robot == sorted(KEYS.sim_robot(op) for op in ROBOT_OPS)
    assert remote.joint_names == tuple(served[0].joint_names)
    assert remote.control_period == served[1].control_period


def test_a_trajectory_executed_remotely_is_the_one_executed_locally(served) -> None:
    world, io, remote, _ = served
    at_home(world)
    trajectory = swing(world, io)
    io.watch("box")  # not in the hand: it "slips" as the hand moves away
    local = io.execute(trajectory)
    local_slip = io.worst_slip()
    local_tcp = io.tcp_pose()
    at_home(world)
    remote.watch("box")
    far = remote.execute(trajectory)
    assert far.success, far.message
    same_result(local, far)
    assert remote.worst_slip() == local_slip and local_slip.mm > 10.0
    np.testing.assert_array_equal(remote.tcp_pose().as_matrix(), local_tcp.as_matrix())
    np.testing.assert_array_equal(remote.joint_positions(), world.joint_positions())
    box = world.object_pose("box").as_matrix()
    np.testing.assert_array_equal(remote.object_pose("box").as_matrix(), box)


def test_a_contact_stops_it_remotely_as_locally(served) -> None:
    world, io, remote, _ = served
    trajectory = swing(world, io)
    config = world.robot_config
    world.set_joint_positions(config.full_from_planning(trajectory.q[len(trajectory.q) // 4]))
    where = world.link_pose("panda_hand").translation
    world.add_object(
        PlacedObject(
            "obstacle", ObjectSpec("box", (0.08, 0.08, 0.08)), SE3.from_translation(where)
        ),
        kinematic=True,
    )
    try:
        at_home(world)
        local = io.execute(trajectory)
        at_home(world)
        far = remote.execute(trajectory)
        assert far.reason == "contact" and {c.other for c in far.contacts} == {"obstacle"}
        same_result(local, far)
        at_home(world)
        assert remote.execute(trajectory, allowed_contacts={"obstacle"}).reason != "contact"
    finally:
        world.remove_object("obstacle")
        at_home(world)


def test_the_gripper_and_waits_run_on_the_robot(served) -> None:
    world, io, remote, _ = served
    at_home(world)
    fingers = io.fingers
    remote.hold_fingers(np.full(len(fingers), 0.01))
    np.testing.assert_allclose(world.joint_positions()[fingers], 0.01)
    remote.open_gripper()
    np.testing.assert_allclose(world.joint_positions()[fingers], io.gripper.open)
    before = world.time
    opening = remote.close_gripper(timeout=1.0, settle=0.1)
    assert opening < io.gripper.open - 0.01  # nothing between the fingers: they closed
    remote.wait(0.2)
    assert world.time - before >= 0.3
    np.testing.assert_array_equal(remote.joint_targets(), world.joint_targets())
    remote.open_gripper()


def test_a_bad_request_is_refused_with_its_reason(served) -> None:
    world, _, remote, bus = served
    errors = len([k for k, _ in bus.published if k == KEYS.error("sim")])
    cases = [
        ("execute", b"not a message", "does not start with"),
        ("execute", encode(RobotQuery()), "expected a ExecuteTrajectory"),
        ("wait", encode(WaitFor.model_construct(duration_s=-1.0)), "duration_s"),
    ]
    for op, payload, says in cases:
        (reply,) = bus.query(KEYS.sim_robot(op), payload, timeout_s=5)
        assert not reply.ok
        assert says in decode(reply.payload, ErrorReport).reason
    with pytest.raises(RobotIOError, match="no object 'ghost'"):
        remote.object_pose("ghost")
    zero = np.zeros((1, 1))
    bad = TimedTrajectory(("no_such_joint",), remote.control_period, np.zeros(1), zero, zero, zero)
    with pytest.raises(RobotIOError, match="no joint"):
        remote.execute(bad)
    published = [k for k, _ in bus.published if k == KEYS.error("sim")]
    assert len(published) == errors + len(cases) + 2
    assert remote.joint_positions().shape == (len(world.joint_names),)  # still serving


def test_no_robot_on_the_bus_is_an_error_not_a_hang() -> None:
    with pytest.raises(RobotIOError, match="robot/info: no service serves"):
        RemoteRobotIO(LocalBus(), KEYS, timeout_s=0.5)
