"""A tool-use task as a Rerun recording: one ``.rrd`` file a user opens with the viewer.

Written headless (a file sink; no viewer is spawned). Everything logged is plain data:
numpy arrays, poses, the perceived tools, file paths. World frame of the robot file
(z up), metres, radians; times on one timeline (``sim_time``, seconds of the simulation
clock, unless the recorder is made with another).

Entity paths (``ENTITY`` names them):
    world                               z-up world
    world/scene/<box>                   the table's and rack's boxes
    world/cameras/<camera>              pose (T_world_camera, optical frame) + pinhole (K)
    world/cameras/<camera>/rgb, /depth  the images [depth in m]
    world/robot/<link>                  each link's pose from the joint states
    world/robot/<link>/<shape>          its collision shapes (static, in the link frame)
    world/tcp, world/tcp_path           the TCP now, and the path it went (LineStrips3D)
    world/perception/table              the object, target and obstacles as seen
    world/perception/<label>/...        a rack object's cloud, outline, push points
                                        (functional ones coloured) and grasp candidates
    world/plan/<name>                   a planned path (LineStrips3D)
    world/plan/<tool>/...               a tool plan: object path, TCP at the grasp, tool poses
    plots/joints                        every joint position over time
    report/<group>/<name>               the report's figures (heat maps, snapshots)
    log                                 progress lines; outcome: the result (markdown)
"""

from __future__ import annotations

import json
import threading
import uuid
from collections.abc import Iterator, Mapping, Sequence
from contextlib import contextmanager
from pathlib import Path
from types import TracebackType
from typing import Any

import numpy as np
import rerun as rr
from numpy.typing import ArrayLike

from toolcog.errors import ToolcogError
from toolcog.kinematics.poses import SE3, FloatArray
from toolcog.kinematics.robot_config import RobotConfig, load_robot_config
from toolcog.layout import StaticBox
from toolcog.messages.sensors import RgbdFrame
from toolcog.recording.robot_links import LinkShape, RobotLinks
from toolcog.tooluse.perceive_tools import TablePerception
from toolcog.tooluse.perceived_tool import PerceivedTool
from toolcog.tooluse.robot_solve import ToolPlan

APPLICATION_ID = "toolcog"
#: Joint states kept before they are sent (as columns) to the file.
JOINT_BATCH = 256
TIMELINE = "sim_time"

ENTITY = {
    "world": "world",
    "scene": "world/scene",
    "cameras": "world/cameras",
    "robot": "world/robot",
    "tcp": "world/tcp",
    "tcp_path": "world/tcp_path",
    "perception": "world/perception",
    "plan": "world/plan",
    "joints": "plots/joints",
    "report": "report",
    "log": "log",
    "outcome": "outcome",
}

_GREY = (160, 160, 160)
_ROBOT = (200, 200, 210)
_FUNCTIONAL = (40, 200, 60)
_GRASP = (250, 140, 20)
_CHOSEN = (230, 30, 30)
_PATH = (30, 120, 250)
_SOLID = rr.components.FillMode.Solid
#: The media type Rerun's own URDF importer gives COLLADA meshes (its viewer reads them).
_COLLADA = "model/vnd.collada+xml"


def entity_part(name: str) -> str:
    """``name`` as one entity-path part (slashes and spaces escaped)."""
    return str(rr.escape_entity_path_part(str(name)))


class TaskRecorder:
    """Writes one task's recording to ``path`` (a ``.rrd`` file, created or replaced).

    Args:
        path: the file to write.
        robot: a robot file name under ``config/robots/`` or its :class:`RobotConfig`;
            its links are drawn once, at the start.
        robot_geometry: "visual" (the URDF's meshes, about 7 MB for olivia) or
            "collision" (what the planner checks, about 0.3 MB).
        timeline: the timeline every timed entry goes on; ``sequence`` makes it a step
            counter (integers) instead of seconds.
        joint_period_s: joint states closer than this to the last one recorded are
            skipped (0 records every one), to bound a long task's file.
        camera_period_s: the same for each camera's frames.
        compress_images: colour images as JPEG (quality 90) and depth as uint16
            millimetres, about a third of the raw size; False keeps them raw (float32 m).
        recording_name: what the viewer calls the recording.

    Safe to call from several threads (one lock around every write). Use as a context
    manager, or call :meth:`close` to finish the file (it writes the TCP path first).
    """

    def __init__(
        self,
        path: str | Path,
        robot: str | RobotConfig = "olivia",
        *,
        robot_geometry: str = "visual",
        timeline: str = TIMELINE,
        sequence: bool = False,
        joint_period_s: float = 0.0,
        camera_period_s: float = 0.0,
        compress_images: bool = True,
        recording_name: str = "toolcog task",
    ) -> None:
        self.path = Path(path)
        if self.path.suffix != ".rrd":
            raise ToolcogError(f"a Rerun recording is a .rrd file, got {self.path}")
        if joint_period_s < 0 or camera_period_s < 0:
            raise ToolcogError(
                f"joint_period_s and camera_period_s must be >= 0, got {joint_period_s} "
                f"and {camera_period_s}"
            )
        self.path.parent.mkdir(parents=True, exist_ok=True)
        config = robot if isinstance(robot, RobotConfig) else load_robot_config(robot)
        self.robot = RobotLinks(config, robot_geometry)
        self.timeline, self.sequence = timeline, sequence
        self.joint_period_s, self.camera_period_s = joint_period_s, camera_period_s
        self.compress_images = compress_images
        self._last_camera_t: dict[str, float] = {}
        self._lock = threading.Lock()
        self._q = np.array(config.home, dtype=float)
        self._last_joint_t: float | None = None
        self._tcp_path: list[FloatArray] = []
        self._joint_times: list[float] = []
        self._joint_qs: list[FloatArray] = []
        self._last_t = 0.0
        self._closed = False
        self._rec = rr.RecordingStream(APPLICATION_ID, recording_id=str(uuid.uuid4()))
        self._rec.save(self.path)
        self._rec.send_recording_name(recording_name)
        self._rec.log(ENTITY["world"], rr.ViewCoordinates.RIGHT_HAND_Z_UP, static=True)
        self._log_robot_shapes()
        self._rec.log(
            ENTITY["joints"], rr.SeriesLines(names=list(self.robot.joint_names)), static=True
        )

    # -- the file ---------------------------------------------------------------------
    def __enter__(self) -> TaskRecorder:
        return self

    def __exit__(
        self,
        kind: type[BaseException] | None,
        error: BaseException | None,
        trace: TracebackType | None,
    ) -> None:
        self.close()

    def close(self) -> Path:
        """Write the TCP path and finish the file; returns its path. Idempotent."""
        with self._lock:
            if self._closed:
                return self.path
            self._flush_joints()
            if len(self._tcp_path) >= 2:
                self._at(self._last_t)
                self._rec.log(
                    ENTITY["tcp_path"],
                    rr.LineStrips3D([np.array(self._tcp_path)], colors=[_PATH], radii=[0.004]),
                )
            self._closed = True
            self._rec.flush()
            self._rec.disconnect()
        return self.path

    @contextmanager
    def on_timeline(self, timeline: str, *, sequence: bool = False) -> Iterator[TaskRecorder]:
        """Log on another ``timeline`` inside the block (e.g. a plan's steps beside the
        simulation clock). The robot's joint state, the TCP path (the executed one, drawn
        at :meth:`close`) and the joint period are the main timeline's again after it."""
        with self._lock:
            self._flush_joints()
            kept = (self.timeline, self.sequence, self._q, self._last_joint_t, self._tcp_path)
            self.timeline, self.sequence = timeline, sequence
            self._last_joint_t, self._tcp_path = None, []
        try:
            yield self
        finally:
            with self._lock:
                self._flush_joints()
                self.timeline, self.sequence, self._q, self._last_joint_t, self._tcp_path = kept

    def _at(self, t: float | None) -> bool:
        """Set the time of the next entries (this thread): ``t``, or static when None."""
        if t is None:
            return True
        if self._closed:
            raise ToolcogError(f"the recording {self.path} is closed")
        if not np.isfinite(t):
            raise ToolcogError(f"a recording time must be finite, got {t}")
        self._last_t = max(self._last_t, float(t))
        if self.sequence:
            self._rec.set_time(self.timeline, sequence=int(t))
        else:
            self._rec.set_time(self.timeline, duration=float(t))
        return False

    # -- cameras ----------------------------------------------------------------------
    def log_camera(
        self,
        camera: str,
        t: float,
        rgb: np.ndarray | None,
        depth: np.ndarray | None,
        K: ArrayLike,
        T_world_camera: SE3 | ArrayLike,
    ) -> bool:
        """One camera frame at time ``t``: ``rgb`` (H, W, 3) uint8 and/or ``depth`` (H, W)
        [m] (0 or NaN where unknown), intrinsics ``K`` (3, 3) [px], pose of the optical
        frame (x right, y down, z forward) in the world, an SE3 or (4, 4). Returns False
        when skipped (``camera_period_s``)."""
        images = [a for a in (rgb, depth) if a is not None]
        if not images:
            raise ToolcogError(f"camera {camera!r}: a frame needs rgb or depth")
        height, width = images[0].shape[:2]
        if any(a.shape[:2] != (height, width) for a in images):
            raise ToolcogError(f"camera {camera!r}: rgb and depth differ in size")
        pose = _se3(T_world_camera, f"camera {camera!r} pose")
        base = f"{ENTITY['cameras']}/{entity_part(camera)}"
        with self._lock:
            last = self._last_camera_t.get(camera)
            if last is not None and abs(t - last) < self.camera_period_s:
                return False
            self._at(t)
            self._last_camera_t[camera] = float(t)
            self._rec.log(
                base,
                rr.Transform3D(translation=pose.translation, mat3x3=pose.rotation),
                rr.Pinhole(
                    image_from_camera=np.asarray(K, dtype=float),
                    resolution=[width, height],
                    image_plane_distance=0.2,
                ),
            )
            if rgb is not None:
                self._rec.log(f"{base}/rgb", self._colour(rgb))
            if depth is not None:
                self._rec.log(f"{base}/depth", self._depth(depth))
        return True

    def _colour(self, rgb: np.ndarray) -> Any:
        image = rr.Image(np.asarray(rgb, dtype=np.uint8))
        return image.compress(jpeg_quality=90) if self.compress_images else image

    def _depth(self, depth: np.ndarray) -> rr.DepthImage:
        d = np.nan_to_num(np.asarray(depth, dtype=np.float32), nan=0.0, posinf=0.0)
        if not self.compress_images:
            return rr.DepthImage(d, meter=1.0)
        mm = np.clip(np.round(d * 1000.0), 0, np.iinfo(np.uint16).max).astype(np.uint16)
        return rr.DepthImage(mm, meter=1000.0)

    def log_rgbd(self, frame: RgbdFrame, t: float | None = None) -> bool:
        """An :class:`RgbdFrame` as the sim service publishes it, at ``t`` (default: its
        ``stamp_s``)."""
        return self.log_camera(
            frame.camera,
            frame.stamp_s if t is None else t,
            frame.rgb,
            frame.depth,
            frame.K,
            frame.T_world_camera,
        )

    # -- the robot --------------------------------------------------------------------
    def _log_robot_shapes(self) -> None:
        for shape in self.robot.shapes:
            path = f"{ENTITY['robot']}/{entity_part(shape.link)}/{entity_part(shape.name)}"
            T = shape.T_link_shape
            scale = shape.mesh_scale if shape.mesh_scale is not None else None
            self._rec.log(
                path,
                rr.Transform3D(translation=T.translation, mat3x3=T.rotation, scale=scale),
                _shape_archetype(shape),
                static=True,
            )

    def log_joint_states(self, t: float, names: Sequence[str], positions: ArrayLike) -> bool:
        """The joints ``names`` at ``positions`` (k,) [rad or m] at time ``t``: every link's
        pose, the TCP and the joint plot. Joints not named keep their last value (the
        robot's home at first). Returns False when skipped (``joint_period_s``). Buffered:
        written JOINT_BATCH at a time, and on :meth:`close`."""
        with self._lock:
            if self._last_joint_t is not None and abs(t - self._last_joint_t) < (
                self.joint_period_s
            ):
                return False
            if self._closed:
                raise ToolcogError(f"the recording {self.path} is closed")
            if not np.isfinite(t):
                raise ToolcogError(f"a recording time must be finite, got {t}")
            q = self.robot.configuration(names, positions, self._q)
            self._q, self._last_joint_t = q, float(t)
            self._last_t = max(self._last_t, float(t))
            self._joint_times.append(float(t))
            self._joint_qs.append(q)
            if len(self._joint_times) >= JOINT_BATCH:
                self._flush_joints()
        return True

    def _flush_joints(self) -> None:
        """Send the buffered joint states as columns (one call per link, not per state)."""
        if not self._joint_times:
            return
        times = np.array(self._joint_times)
        if self.sequence:
            index = rr.TimeColumn(self.timeline, sequence=times.astype(np.int64))
        else:
            index = rr.TimeColumn(self.timeline, duration=times)
        poses = [self.robot.link_arrays(q) for q in self._joint_qs]
        translations = np.array([t for t, _ in poses])  # (k, links, 3)
        rotations = np.array([r for _, r in poses])  # (k, links, 3, 3)
        for index_link, link in enumerate(self.robot.links):
            self._rec.send_columns(
                f"{ENTITY['robot']}/{entity_part(link)}",
                indexes=[index],
                columns=rr.Transform3D.columns(
                    translation=translations[:, index_link],
                    mat3x3=rotations[:, index_link],
                ),
            )
        tcp = translations[:, self.robot.links.index(self.robot.config.tcp)]
        self._tcp_path.extend(tcp)
        k = len(times)
        self._rec.send_columns(
            ENTITY["tcp"],
            indexes=[index],
            columns=rr.Points3D.columns(
                positions=tcp, colors=np.tile(_PATH, (k, 1)), radii=np.full(k, 0.01)
            ),
        )
        values = np.array([self.robot.joint_values(q) for q in self._joint_qs])
        self._rec.send_columns(
            ENTITY["joints"],
            indexes=[index],
            columns=rr.Scalars.columns(scalars=values.reshape(-1)).partition(
                np.full(k, values.shape[1])
            ),
        )
        self._joint_times, self._joint_qs = [], []

    def log_trajectory(self, times: ArrayLike, names: Sequence[str], positions: ArrayLike) -> None:
        """A joint trajectory: ``positions`` (k, n) of the joints ``names`` (n,) at
        ``times`` (k,) [s]."""
        ts = np.asarray(times, dtype=float).reshape(-1)
        qs = np.asarray(positions, dtype=float)
        if qs.ndim != 2 or qs.shape != (len(ts), len(names)):
            raise ToolcogError(
                f"a trajectory of {len(ts)} times and {len(names)} joints needs positions "
                f"({len(ts)}, {len(names)}), got {qs.shape}"
            )
        for t, q in zip(ts, qs, strict=True):
            self.log_joint_states(float(t), names, q)

    # -- the scene and what was perceived ---------------------------------------------
    def log_boxes(self, boxes: Sequence[StaticBox]) -> None:
        """Fixed boxes of the world (table, rack), static; boxes of one name (the table's
        legs) share an entity."""
        by_name: dict[str, list[StaticBox]] = {}
        for box in boxes:
            by_name.setdefault(box.name, []).append(box)
        with self._lock:
            for name, group in by_name.items():
                self._rec.log(
                    f"{ENTITY['scene']}/{entity_part(name)}",
                    rr.Boxes3D(
                        half_sizes=[b.half for b in group],
                        centers=[b.centre for b in group],
                        colors=[_GREY],
                        fill_mode=_SOLID,
                    ),
                    static=True,
                )

    def log_cloud(
        self,
        name: str,
        points: ArrayLike,
        colors: ArrayLike | None = None,
        t: float | None = None,
        radius: float = 0.003,
    ) -> None:
        """A point cloud (N, 3) [m, world] with optional colours (N, 3) uint8, at
        ``world/perception/<name>``; static when ``t`` is None."""
        pts = _points(points, f"cloud {name!r}")
        with self._lock:
            static = self._at(t)
            self._rec.log(
                f"{ENTITY['perception']}/{name}",
                rr.Points3D(
                    pts, colors=None if colors is None else np.asarray(colors), radii=radius
                ),
                static=static,
            )

    def log_table(
        self,
        object_xy: ArrayLike,
        target_xy: ArrayLike,
        obstacles_xy: ArrayLike = (),
        z: float = 0.72,
        t: float | None = None,
    ) -> None:
        """What the table camera saw: the object, the target and the obstacles (x, y) [m]
        on the table top at height ``z`` [m]."""
        rows = [np.asarray(object_xy, dtype=float), np.asarray(target_xy, dtype=float)]
        obstacles = np.asarray(obstacles_xy, dtype=float).reshape(-1, 2)
        xy = np.vstack([*rows, obstacles])
        xyz = np.column_stack([xy, np.full(len(xy), z)])
        labels = ["object", "target"] + [f"obstacle {i}" for i in range(len(obstacles))]
        colors = [(250, 200, 20), (40, 200, 60)] + [(200, 40, 40)] * len(obstacles)
        with self._lock:
            static = self._at(t)
            self._rec.log(
                f"{ENTITY['perception']}/table",
                rr.Points3D(xyz, colors=colors, radii=0.02, labels=labels),
                static=static,
            )

    def log_table_view(self, view: TablePerception, t: float | None = None) -> None:
        """A :class:`TablePerception`: the object, target and obstacles on its table top,
        and each obstacle's perceived extent as a circle."""
        self.log_table(view.object_xy, view.target_xy, view.obstacles_xy, view.table_z, t)
        circles = [
            _circle(np.asarray(xy, dtype=float), float(r), view.table_z)
            for xy, r in zip(view.obstacles_xy, view.obstacle_radii, strict=True)
        ]
        if circles:
            with self._lock:
                static = self._at(t)
                self._rec.log(
                    f"{ENTITY['perception']}/table/obstacles",
                    rr.LineStrips3D(circles, colors=[(200, 40, 40)]),
                    static=static,
                )

    def log_rack(
        self,
        tools: Sequence[PerceivedTool],
        t: float | None = None,
        plan: ToolPlan | None = None,
    ) -> None:
        """Every perceived rack tool (:meth:`log_tool`); the ``plan``'s grasp in red."""
        for tool in tools:
            chosen = plan.grasp if plan is not None and plan.tool == tool.label else None
            self.log_tool(tool, t, chosen_grasp=chosen)

    def log_plan(
        self,
        plan: ToolPlan,
        tool: PerceivedTool | None = None,
        table_z: float = 0.72,
        t: float | None = None,
    ) -> None:
        """A tool plan: the object's planned path on the table (at ``table_z`` [m]), the TCP
        at the rack grasp (its axes) and, given the ``tool``, its outline where each push
        starts and ends."""
        base = f"{ENTITY['plan']}/{entity_part(plan.tool)}"
        with self._lock:
            static = self._at(t)
            log = self._rec.log
            if plan.pushes:
                xy = [plan.pushes[0].object_from] + [p.object_to for p in plan.pushes]
                path = np.column_stack([np.asarray(xy, dtype=float), np.full(len(xy), table_z)])
                log(f"{base}/object_path", rr.LineStrips3D([path], colors=[(250, 200, 20)]), static=static)  # fmt: skip
            grasp = plan.T_world_tcp_grasp
            log(
                f"{base}/tcp_grasp",
                rr.Arrows3D(
                    origins=np.tile(grasp.translation, (3, 1)),
                    vectors=0.08 * grasp.rotation.T,
                    colors=[(230, 30, 30), (30, 200, 30), (30, 30, 230)],
                ),
                static=static,
            )
            if tool is not None and plan.pushes:
                flat = np.column_stack([tool.tool2d.outline, np.zeros(len(tool.tool2d.outline))])
                closed = np.vstack([flat, flat[:1]])
                strips = [
                    pose.apply(closed)
                    for push in plan.pushes
                    for pose in (push.T_world_plane_start, push.T_world_plane_end)
                ]
                log(f"{base}/tool_poses", rr.LineStrips3D(strips, colors=[_GRASP]), static=static)

    def log_tool(
        self,
        tool: PerceivedTool,
        t: float | None = None,
        chosen_grasp: int | None = None,
    ) -> None:
        """A perceived rack object: its cloud, its 2D outline in its plane, the push points
        (green where a detected functionality backs them for some motion, grey otherwise)
        and the grasp candidates as arrows along the medial axis (the ``chosen_grasp`` in
        red)."""
        base = f"{ENTITY['perception']}/{entity_part(tool.label)}"
        plane, tool2d = tool.T_world_plane, tool.tool2d

        def on_plane(xy: ArrayLike) -> FloatArray:
            flat = np.asarray(xy, dtype=float).reshape(-1, 2)
            return plane.apply(np.column_stack([flat, np.zeros(len(flat))]))

        functional = np.zeros(tool2d.n_push, dtype=bool)
        for mask in tool.functional.values():
            functional |= np.asarray(mask, dtype=bool)
        grasp_colors = [_CHOSEN if g == chosen_grasp else _GRASP for g in range(tool2d.n_grasp)]
        outline = on_plane(tool2d.outline)
        with self._lock:
            static = self._at(t)
            log = self._rec.log
            log(f"{base}/cloud", rr.Points3D(_points(tool.points, tool.label), colors=[_GREY], radii=0.002), static=static)  # fmt: skip
            log(
                f"{base}/outline",
                rr.LineStrips3D([np.vstack([outline, outline[:1]])], colors=[_GREY]),
                static=static,
            )
            if tool2d.n_push:
                log(
                    f"{base}/push_points",
                    rr.Points3D(
                        on_plane(tool2d.push_points),
                        colors=[_FUNCTIONAL if f else _GREY for f in functional],
                        radii=0.004,
                    ),
                    static=static,
                )
            if tool2d.n_grasp:
                axes = plane.apply_direction(
                    np.column_stack([tool2d.grasp_axes, np.zeros(tool2d.n_grasp)])
                )
                log(
                    f"{base}/grasps",
                    rr.Arrows3D(
                        origins=on_plane(tool2d.grasp_points) - 0.015 * axes,
                        vectors=0.03 * axes,
                        colors=grasp_colors,
                    ),
                    static=static,
                )
            detected = ", ".join(m for m, v in tool.functional.items() if np.any(v)) or "none"
            log(
                f"{base}/about",
                rr.TextDocument(
                    f"{tool.label}: {len(tool.points)} points, {tool2d.n_push} push points "
                    f"({int(functional.sum())} functional: {detected}), {tool2d.n_grasp} grasps"
                ),
                static=static,
            )

    def log_path(
        self,
        name: str,
        positions: ArrayLike,
        t: float | None = None,
        color: tuple[int, int, int] = _PATH,
    ) -> None:
        """A path (k, 3) [m, world], e.g. a planned TCP path, at ``world/plan/<name>``."""
        pts = _points(positions, f"path {name!r}")
        with self._lock:
            static = self._at(t)
            self._rec.log(
                f"{ENTITY['plan']}/{entity_part(name)}",
                rr.LineStrips3D([pts], colors=[color], radii=0.003),
                static=static,
            )

    # -- figures, text, outcome -------------------------------------------------------
    def log_image_file(self, group: str, name: str, path: str | Path) -> None:
        """A PNG or JPEG figure (a heat map, a snapshot) at ``report/<group>/<name>``."""
        file = Path(path)
        if not file.is_file():
            raise ToolcogError(f"no image file {file}")
        with self._lock:
            self._rec.log(
                f"{ENTITY['report']}/{entity_part(group)}/{entity_part(name)}",
                rr.EncodedImage(path=file),
                static=True,
            )

    def log_text(self, text: str, t: float | None = None) -> None:
        """A progress line (a stage started, a re-plan) at time ``t``."""
        with self._lock:
            static = self._at(t)
            self._rec.log(ENTITY["log"], rr.TextLog(text), static=static)

    def log_outcome(self, outcome: Mapping[str, Any]) -> None:
        """The outcome (e.g. ``TaskReport.to_json()``) as a markdown document."""
        with self._lock:
            self._rec.log(
                ENTITY["outcome"],
                rr.TextDocument(outcome_markdown(outcome), media_type=rr.MediaType.MARKDOWN),
                static=True,
            )


def outcome_markdown(outcome: Mapping[str, Any]) -> str:
    """A task's outcome (``TaskReport.to_json()``) as markdown: the verdict, the stages'
    times, then the whole object."""
    verdict = "success" if outcome.get("success") else "failure"
    lines = [f"# {outcome.get('scene', 'task')}: {verdict}", ""]
    if outcome.get("tool"):
        lines.append(f"- tool: {outcome.get('tool')} ({outcome.get('tool_label')})")
    for key in ("motion", "failure_stage", "reason", "final_distance_m", "replans"):
        if outcome.get(key) not in (None, ""):
            lines.append(f"- {key}: {outcome[key]}")
    for stage, seconds in dict(outcome.get("stages") or {}).items():
        lines.append(f"- {stage}: {float(seconds):.2f} s")
    lines += ["", "```json", json.dumps(outcome, indent=2, default=str), "```"]
    return "\n".join(lines)


def _circle(centre: FloatArray, radius: float, z: float, n: int = 32) -> FloatArray:
    """A closed circle (n + 1, 3) of ``radius`` [m] round ``centre`` (2,) at height ``z``."""
    angle = np.linspace(0.0, 2.0 * np.pi, n + 1)
    return np.column_stack(
        [centre[0] + radius * np.cos(angle), centre[1] + radius * np.sin(angle), np.full(n + 1, z)]
    )


def _se3(pose: SE3 | ArrayLike, what: str) -> SE3:
    if isinstance(pose, SE3):
        return pose
    try:
        return SE3.from_matrix(pose)
    except ValueError as error:
        raise ToolcogError(f"{what}: {error}") from None


def _points(points: ArrayLike, what: str) -> FloatArray:
    pts = np.asarray(points, dtype=float)
    if pts.ndim != 2 or pts.shape[1] != 3:
        raise ToolcogError(f"{what}: points must be (N, 3), got {pts.shape}")
    return pts


def _shape_archetype(shape: LinkShape) -> Any:
    color = [shape.color] if shape.color is not None else [_ROBOT]
    if shape.kind == "box":
        return rr.Boxes3D(half_sizes=[shape.half_extents], colors=color, fill_mode=_SOLID)
    if shape.kind == "cylinder":
        return rr.Cylinders3D(
            lengths=[2 * shape.half_length], radii=[shape.radius], colors=color, fill_mode=_SOLID
        )
    if shape.kind == "capsule":
        return rr.Capsules3D(
            lengths=[2 * shape.half_length],
            radii=[shape.radius],
            translations=[[0.0, 0.0, -shape.half_length]],
            colors=color,
            fill_mode=_SOLID,
        )
    if shape.kind == "sphere":
        return rr.Ellipsoids3D(half_sizes=[[shape.radius] * 3], colors=color, fill_mode=_SOLID)
    assert shape.mesh_path is not None
    suffix = shape.mesh_path.suffix.lower()
    if suffix == ".dae":  # its own materials; the Python SDK does not guess this type
        return rr.Asset3D(path=shape.mesh_path, media_type=_COLLADA)
    return rr.Asset3D(path=shape.mesh_path, albedo_factor=_ROBOT)
