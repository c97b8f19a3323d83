"""A small synthetic task recorded to a .rrd file and read back: entity paths, row counts,
and the robot's TCP where Pinocchio puts it."""

from __future__ import annotations

import json
from dataclasses import replace
from pathlib import Path

import matplotlib.image
import numpy as np
import pytest
import rerun as rr

from toolcog.errors import ToolcogError
from toolcog.kinematics.kinematics import forward_kinematics
from toolcog.kinematics.poses import SE3, rotation_x
from toolcog.kinematics.robot_config import load_robot_config
from toolcog.layout import WorldLayout
from toolcog.messages.sensors import RgbdFrame
from toolcog.planar.tool2d import Tool2D
from toolcog.recording import ENTITY, TaskRecorder, read_entities, record_report
from toolcog.recording.recorder import JOINT_BATCH
from toolcog.tooluse.perceive_tools import TablePerception
from toolcog.tooluse.perceived_tool import PerceivedTool
from toolcog.tooluse.robot_solve import ToolPlan, ToolPush

FRAMES = 3
STEPS = 8
H, W = 24, 32
K = np.array([[30.0, 0.0, 16.0], [0.0, 30.0, 12.0], [0.0, 0.0, 1.0]])
HEAD_POSE = SE3(rotation_x(-2.0), np.array([0.1, 0.0, 1.6]))


@pytest.fixture(autouse=True)
def strict_rerun():
    """Rerun raises on bad input instead of warning."""
    rr.set_strict_mode(True)
    yield
    rr.set_strict_mode(False)


@pytest.fixture(scope="module")
def olivia():
    return load_robot_config("olivia")


def a_tool() -> PerceivedTool:
    tool2d = Tool2D.from_outline([[0, 0], [0.3, 0], [0.3, 0.04], [0, 0.04]], "stick")
    plane = SE3(rotation_x(np.pi / 2), np.array([0.15, -1.0, 1.2]))
    points = plane.apply(np.random.default_rng(0).uniform([0, 0, 0], [0.3, 0.04, 0], (200, 3)))
    functional = {"push": np.arange(tool2d.n_push) % 2 == 0}
    return PerceivedTool("rack0", points, plane, tool2d, functional)


def a_plan(tool: PerceivedTool) -> ToolPlan:
    """A two-push plan of ``tool`` (poses only; the joints are not looked at)."""
    lying = SE3(np.eye(3), np.array([0.8, 0.0, 0.75]))
    push = ToolPush(
        np.array([0.9, 0.1]),
        np.array([1.0, 0.0]),
        lying,
        SE3(np.eye(3), np.array([0.9, -0.1, 0.75])),
        SE3.identity(),
        np.zeros(10),
        np.zeros(10),
    )
    second = replace(push, object_from=push.object_to, object_to=np.array([1.1, -0.2]))
    return ToolPlan(
        tool.label,
        "push",
        1.0,
        1,
        0,
        (0, 1),
        None,
        SE3.identity(),
        SE3.identity(),
        np.zeros(10),
        (push, second),
    )


def trajectory(olivia) -> tuple[np.ndarray, list[str], np.ndarray]:
    names = list(olivia.planning_joints)
    start = olivia.planning_from_full(olivia.home)
    end = start + np.linspace(-0.3, 0.3, len(names)) * np.array([0.5] + [1.0] * (len(names) - 1))
    end = np.clip(end, olivia.lower, olivia.upper)
    s = np.linspace(0.0, 1.0, STEPS)[:, None]
    return np.linspace(0.0, 1.4, STEPS), names, (1 - s) * start + s * end


def record_task(
    path: Path, olivia, png: Path, geometry: str = "collision"
) -> tuple[np.ndarray, list[str], np.ndarray]:
    times, names, qs = trajectory(olivia)
    rng = np.random.default_rng(1)
    with TaskRecorder(path, olivia, robot_geometry=geometry) as recorder:
        recorder.log_boxes(WorldLayout().static_boxes())
        for i in range(FRAMES):
            frame = RgbdFrame(
                camera="head",
                stamp_s=0.5 * i,
                seq=i,
                rgb=rng.integers(0, 256, (H, W, 3), dtype=np.uint8),
                depth=np.full((H, W), 1.5, dtype=np.float32),
                K=K,
                T_world_camera=HEAD_POSE.as_matrix(),
            )
            recorder.log_rgbd(frame)
        recorder.log_camera("table", 0.0, None, np.full((H, W), np.nan), K, SE3.identity())
        recorder.log_trajectory(times, names, qs)
        recorder.log_cloud("rack_cloud", rng.uniform(-1, 1, (100, 3)), t=0.2)
        view = TablePerception(
            np.array([0.9, 0.1]),
            np.array([1.1, -0.2]),
            np.array([[1.0, 0.0]]),
            np.array([0.04]),
            0.72,
            0.1,
        )
        recorder.log_table_view(view)
        tool = a_tool()
        plan = a_plan(tool)
        recorder.log_rack([tool], t=0.3, plan=plan)
        recorder.log_plan(plan, tool)
        recorder.log_path("planned", [[0.5, 0, 1], [0.6, 0, 1], [0.7, 0.1, 1]])
        recorder.log_image_file("heatmaps", "rack0", png)
        recorder.log_text("augmentation", t=0.4)
        recorder.log_outcome({"scene": "synthetic", "success": True, "stages": {"perception": 1.0}})
    return times, names, qs


@pytest.fixture(scope="module")
def png(tmp_path_factory) -> Path:
    path = tmp_path_factory.mktemp("figures") / "heatmap_rack0.png"
    matplotlib.image.imsave(path, np.random.default_rng(2).random((10, 12, 3)))
    return path


def first_row(path: Path, entity: str) -> dict[str, object]:
    """The first logged row of ``entity``: component name -> its (single) value."""
    for chunk in rr.chunk.RrdReader(path).stream().to_chunks():
        if chunk.entity_path == entity and not chunk.is_static:
            batch = chunk.to_record_batch()
            return {n: batch.column(n).to_pylist()[0][0] for n in batch.schema.names if ":" in n}
    raise AssertionError(f"no rows of {entity}")


def grasp_colours(path: Path) -> list[tuple[int, int, int]]:
    """The colours of rack0's grasp arrows, as (r, g, b)."""
    for chunk in rr.chunk.RrdReader(path).stream().to_chunks():
        if chunk.entity_path == "/world/perception/rack0/grasps":
            packed = chunk.to_record_batch().column("Arrows3D:colors").to_pylist()[0]
            return [((c >> 24) & 255, (c >> 16) & 255, (c >> 8) & 255) for c in packed]
    raise AssertionError("no grasps recorded")


def joint_plot(path: Path) -> np.ndarray:
    """The recorded joint plot (k, joints), in time order."""
    rows = []
    for chunk in rr.chunk.RrdReader(path).stream().to_chunks():
        if chunk.entity_path == "/" + ENTITY["joints"] and not chunk.is_static:
            batch = chunk.to_record_batch()
            times = batch.column("sim_time").to_pylist()
            values = batch.column("Scalars:scalars").to_pylist()
            rows += list(zip(times, values, strict=True))
    return np.array([v for _, v in sorted(rows, key=lambda r: r[0])])


def tcp_path(path: Path) -> np.ndarray:
    """The recorded TCP path's points (k, 3)."""
    for chunk in rr.chunk.RrdReader(path).stream().to_chunks():
        if chunk.entity_path == "/" + ENTITY["tcp_path"]:
            return np.array(chunk.to_record_batch().column("LineStrips3D:strips").to_pylist()[0][0])
    raise AssertionError("no TCP path recorded")


def tcp_positions(path: Path, timeline: str = "sim_time") -> np.ndarray:
    """The recorded world/tcp points on ``timeline``, in time order."""
    rows = []
    for chunk in rr.chunk.RrdReader(path).stream().to_chunks():
        if chunk.entity_path == "/" + ENTITY["tcp"] and timeline in chunk.timeline_names:
            batch = chunk.to_record_batch()
            times = batch.column(timeline).to_pylist()
            points = batch.column("Points3D:positions").to_pylist()
            rows += [(t, p[0]) for t, p in zip(times, points, strict=True)]
    return np.array([p for _, p in sorted(rows, key=lambda r: r[0])])


def mesh_media_types(path: Path) -> set[str]:
    """The media types of the recorded robot meshes."""
    types = set()
    for chunk in rr.chunk.RrdReader(path).stream().to_chunks():
        batch = chunk.to_record_batch()
        if (
            chunk.entity_path.startswith("/world/robot/")
            and "Asset3D:media_type" in batch.schema.names
        ):
            types.update(row[0] for row in batch.column("Asset3D:media_type").to_pylist())
    return types


def test_a_synthetic_task_reads_back_with_every_part(tmp_path, olivia, png):
    path = tmp_path / "task.rrd"
    record_task(path, olivia, png, geometry="visual")
    assert mesh_media_types(path) == {"model/vnd.collada+xml"}  # the Panda's visual meshes
    entities = read_entities(path)
    rows = {name: e.rows for name, e in entities.items()}

    assert rows["/world/cameras/head"] == FRAMES
    assert rows["/world/cameras/head/rgb"] == FRAMES
    assert "EncodedImage:blob" in entities["/world/cameras/head/rgb"].components  # JPEG
    assert rows["/world/cameras/head/depth"] == FRAMES
    assert rows["/world/cameras/table/depth"] == 1 and "/world/cameras/table/rgb" not in rows
    camera = first_row(path, "/world/cameras/head")
    assert np.allclose(camera["Transform3D:translation"], HEAD_POSE.translation)
    # Rerun's matrices are column-major
    assert np.allclose(np.reshape(camera["Transform3D:mat3x3"], (3, 3)).T, HEAD_POSE.rotation)
    assert np.allclose(np.reshape(camera["Pinhole:image_from_camera"], (3, 3)).T, K)
    assert np.allclose(camera["Pinhole:resolution"], [W, H])
    assert "sim_time" in entities["/world/cameras/head"].timelines
    for link in ("base_link", "torso_link", "panda_link4", "panda_hand", "tcp"):
        assert rows[f"/world/robot/{link}"] == STEPS, link
    shapes = [n for n, e in entities.items() if n.startswith("/world/robot/") and e.static]
    assert any("Asset3D:blob" in entities[n].components for n in shapes)
    assert any("Cylinders3D:radii" in entities[n].components for n in shapes)  # the torso
    assert rows["/plots/joints"] == STEPS
    assert rows["/world/tcp_path"] == 1
    assert rows["/world/perception/rack_cloud"] == 1
    for part in ("cloud", "outline", "push_points", "grasps"):
        assert rows[f"/world/perception/rack0/{part}"] == 1, part
    assert "Arrows3D:vectors" in entities["/world/perception/rack0/grasps"].components
    assert entities["/world/perception/table"].static == 1
    assert entities["/world/perception/table/obstacles"].static == 1
    assert entities["/world/plan/planned"].static == 1
    for part in ("object_path", "tcp_grasp", "tool_poses"):
        assert entities[f"/world/plan/rack0/{part}"].static == 1, part
    colours = grasp_colours(path)  # the plan's grasp (1) in red
    assert len(colours) == a_tool().tool2d.n_grasp >= 2
    assert colours[1] == (230, 30, 30) and colours[0] == (250, 140, 20)
    assert entities["/report/heatmaps/rack0"].static == 1
    assert "EncodedImage:blob" in entities["/report/heatmaps/rack0"].components
    assert rows["/log"] == 1
    assert entities["/outcome"].static == 1
    names = {box.name for box in WorldLayout().static_boxes()}
    assert {n for n in entities if n.startswith("/world/scene/")} == {
        f"/world/scene/{name}" for name in names
    }


def test_the_recorded_tcp_is_where_pinocchio_puts_it(tmp_path, olivia, png):
    path = tmp_path / "task.rrd"
    qs = record_task(path, olivia, png)[2]
    assert mesh_media_types(path) == {"model/stl"}  # the collision meshes
    recorded = tcp_positions(path)
    expected = [
        forward_kinematics(olivia.robot, olivia.full_from_planning(q), olivia.tcp).translation
        for q in qs
    ]
    assert recorded.shape == (STEPS, 3)
    assert np.allclose(recorded, expected, atol=1e-5)
    assert np.linalg.norm(recorded[-1] - recorded[0]) > 0.05  # the arm did move


def test_joint_states_keep_unnamed_joints_and_respect_the_period(tmp_path, olivia):
    path = tmp_path / "sparse.rrd"
    with TaskRecorder(path, olivia, robot_geometry="collision", joint_period_s=0.1) as recorder:
        assert recorder.log_joint_states(0.0, ["panda_joint1"], [0.3])
        assert not recorder.log_joint_states(0.05, ["panda_joint1"], [0.4])
        assert recorder.log_joint_states(0.2, ["torso_lift_joint"], [0.2])
    q = olivia.home.copy()
    q[olivia.robot.joint_names.index("panda_joint1")] = 0.3
    q[olivia.robot.joint_names.index("torso_lift_joint")] = 0.2
    last = tcp_positions(path)[-1]
    assert np.allclose(last, forward_kinematics(olivia.robot, q, olivia.tcp).translation)
    assert read_entities(path)["/world/robot/panda_link7"].rows == 2
    assert np.allclose(joint_plot(path)[-1], q)  # olivia's q is one value per joint


def test_more_joint_states_than_a_batch_all_arrive(tmp_path, olivia):
    path = tmp_path / "long.rrd"
    n = JOINT_BATCH + 44
    with TaskRecorder(path, olivia, robot_geometry="collision") as recorder:
        for i in range(n):
            recorder.log_joint_states(0.01 * i, ["panda_joint1"], [0.001 * i])
    entities = read_entities(path)
    assert entities["/world/robot/panda_hand"].rows == n
    assert entities["/plots/joints"].rows == n
    plot = joint_plot(path)
    assert plot.shape == (n, olivia.robot.nq)
    assert np.allclose(
        plot[:, olivia.robot.joint_names.index("panda_joint1")], 0.001 * np.arange(n)
    )


def depth_buffers(path: Path, entity: str) -> list[np.ndarray]:
    """The raw buffers of a recorded depth image entity, in time order (flat bytes)."""
    rows = []
    for chunk in rr.chunk.RrdReader(path).stream().to_chunks():
        if chunk.entity_path == entity:
            batch = chunk.to_record_batch()
            times = batch.column("sim_time").to_pylist()
            buffers = batch.column("DepthImage:buffer").to_pylist()
            rows += [
                (t, np.array(b[0], dtype=np.uint8)) for t, b in zip(times, buffers, strict=True)
            ]
    return [b for _, b in sorted(rows, key=lambda r: r[0])]


@pytest.mark.parametrize("compress", [True, False])
def test_camera_frames_keep_their_depth_and_respect_the_period(tmp_path, olivia, compress):
    path = tmp_path / "frames.rrd"
    depth = np.random.default_rng(3).uniform(0.3, 2.0, (H, W)).astype(np.float32)
    depth[0, 0] = np.nan
    rgb = np.zeros((H, W, 3), dtype=np.uint8)
    with TaskRecorder(
        path, olivia, robot_geometry="collision", camera_period_s=0.25, compress_images=compress
    ) as recorder:
        kept = [recorder.log_camera("head", t, rgb, depth, K, np.eye(4)) for t in (0, 0.1, 0.3)]
        kept.append(recorder.log_camera("rack", 0.1, rgb, depth, K, np.eye(4)))
    assert kept == [True, False, True, True]
    entities = read_entities(path)
    assert entities["/world/cameras/head/depth"].rows == 2
    image = "EncodedImage:blob" if compress else "Image:buffer"
    assert image in entities["/world/cameras/head/rgb"].components
    buffer = depth_buffers(path, "/world/cameras/head/depth")[0]
    expected = np.nan_to_num(depth, nan=0.0)
    if compress:
        got = buffer.view(np.uint16).reshape(H, W) / 1000.0
        assert np.allclose(got, expected, atol=0.0006)
    else:
        assert np.array_equal(buffer.view(np.float32).reshape(H, W), expected)


def test_bad_input_is_a_clear_error(tmp_path, olivia):
    with pytest.raises(ToolcogError, match=r"is a \.rrd file"):
        TaskRecorder(tmp_path / "task.txt", olivia)
    with pytest.raises(ToolcogError, match="unknown robot geometry 'mesh'"):
        TaskRecorder(tmp_path / "task.rrd", olivia, robot_geometry="mesh")
    with TaskRecorder(tmp_path / "bad.rrd", olivia, robot_geometry="collision") as recorder:
        with pytest.raises(ToolcogError, match=r"no joint 'elbow'.*panda_joint1"):
            recorder.log_joint_states(0.0, ["elbow"], [0.1])
        with pytest.raises(ToolcogError, match="points must be"):
            recorder.log_cloud("c", np.zeros((4, 2)))
        with pytest.raises(ToolcogError, match="differ in size"):
            recorder.log_camera("c", 0.0, np.zeros((4, 4, 3)), np.zeros((5, 4)), K, np.eye(4))
    with pytest.raises(ToolcogError, match="closed"):
        recorder.log_text("late", t=1.0)


def test_a_report_folder_becomes_a_recording(tmp_path, olivia, png):
    folder = tmp_path / "report"
    folder.mkdir()
    q = [float(v) for v in olivia.planning_from_full(olivia.home)]
    q2 = [*q[:3], q[3] + 0.4, *q[4:]]
    outcome = {
        "scene": "s1",
        "success": False,
        "failure_stage": "execution",
        "reason": "the object ended 0.100 m away",
        "perceived": {"object": [0.9, 0.0], "target": [1.2, 0.1], "obstacles": [[1.0, 0.0]]},
        "stages": {"perception": 1.2, "augmentation": 3.4},
    }
    push = {"q_start": q, "q_end": q2, "object_from": [0.9, 0.0], "object_to": [1.2, 0.1]}
    plan = {"tool": "rack0", "q_grasp": q, "pushes": [push]}
    (folder / "outcome.json").write_text(json.dumps(outcome))
    (folder / "plan.json").write_text(json.dumps(plan))
    (folder / "heatmap_rack0.png").write_bytes(png.read_bytes())
    (folder / "snapshot_start_head.png").write_bytes(png.read_bytes())
    times, names, qs = trajectory(olivia)

    def executed(recorder: TaskRecorder) -> None:
        recorder.log_trajectory(times, names, qs)

    out = record_report(folder, tmp_path / "report.rrd", executed, robot_geometry="collision")
    entities = read_entities(out)
    # grasp, push start, push end on plan_step; the executed trajectory on sim_time
    assert entities["/world/robot/panda_link7"].rows == 3 + STEPS
    assert entities["/world/robot/panda_link7"].timelines == {"plan_step", "sim_time"}
    assert len(tcp_positions(out, "plan_step")) == 3
    assert np.allclose(tcp_path(out), tcp_positions(out, "sim_time"))  # the executed path only
    assert entities["/report/heatmaps/rack0"].static == 1
    assert entities["/report/snapshots/start_head"].static == 1
    assert entities["/world/perception/table"].static == 1
    assert entities["/world/plan/tcp_key_poses"].static == 1
    assert entities["/world/plan/object_path"].static == 1
    assert entities["/log"].rows == 3
    with pytest.raises(ToolcogError, match=r"no outcome\.json"):
        record_report(tmp_path, tmp_path / "x.rrd")
    (folder / "plan.json").write_text(json.dumps({"pushes": [{**push, "q_start": [0.0]}]}))
    with pytest.raises(ToolcogError, match="has 1 joints"):
        record_report(folder, tmp_path / "y.rrd", robot_geometry="collision")


def test_another_robot_with_an_added_tcp_frame(tmp_path):
    panda = load_robot_config("panda")  # its tcp is an extra frame of the robot file
    path = tmp_path / "panda.rrd"
    with TaskRecorder(path, panda, robot_geometry="collision") as recorder:
        recorder.log_joint_states(0.0, ["panda_joint1", "panda_joint4"], [0.5, -2.0])
    q = panda.home.copy()
    q[panda.robot.joint_names.index("panda_joint1")] = 0.5
    q[panda.robot.joint_names.index("panda_joint4")] = -2.0
    expected = forward_kinematics(panda.robot, q, panda.tcp).translation
    assert np.allclose(tcp_positions(path)[0], expected, atol=1e-6)
    assert read_entities(path)["/world/robot/tcp"].rows == 1
