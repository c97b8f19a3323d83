"""Acquisition needs of its trials only the interface of toolcog.functionality.trial: a
scripted world (no simulator) that moves the object as asked gives a template."""

from __future__ import annotations

import numpy as np
import pytest

from toolcog.functionality.config import PhysicsConfig, load_acquisition_config
from toolcog.functionality.learn import acquire
from toolcog.functionality.limb import Limb, surface_samples
from toolcog.functionality.objects import ObjectSpec
from toolcog.functionality.trial import ContactSample, TrialResult
from toolcog.kinematics.poses import SE3
from toolcog.motion.task_controllers import TASK_DIRECTIONS, TaskMotion


class ScriptedScene:
    """Moves the object by ``goal`` (world) and reports it touching the limb's front."""

    def __init__(self, limb: Limb, goal: np.ndarray, log: list[tuple[str, object]]) -> None:
        self.limb, self.goal, self.log = limb, goal, log
        self.obj: tuple[ObjectSpec, SE3] | None = None

    def add_object(self, spec: ObjectSpec, pose: SE3) -> None:
        self.log.append(("object", spec))
        self.obj = (spec, pose)

    def run(self, motion: TaskMotion, T_touch_limb: SE3) -> TrialResult:
        assert self.obj is not None
        spec, start = self.obj
        self.log.append(("run", (motion, T_touch_limb)))
        points, normals = surface_samples(self.limb, 0.004)
        front = int(np.argmax(T_touch_limb.inverse().apply(points)[:, 2]))
        # the object's centre just behind the front point: that point lies inside it
        T_world_limb = motion.body_pose_at(motion.hold, T_touch_limb)
        centre = points[front] - 0.45 * min(spec.size) * normals[front]
        T_limb_object = SE3(T_world_limb.rotation.T, centre)
        samples = [ContactSample(points[front : front + 1], T_limb_object)] * 3
        end = SE3(start.rotation, start.translation + self.goal)
        return TrialResult(samples, start, end, T_world_limb)


@pytest.mark.parametrize("task", ["push-forward", "lift"])
def test_acquisition_runs_on_any_trial_scene(task: str) -> None:
    config = load_acquisition_config()
    goal = config.tasks[task].distance * np.asarray(TASK_DIRECTIONS[task], dtype=float)
    log: list[tuple[str, object]] = []
    asked: list[tuple[float | None, PhysicsConfig]] = []

    def scenes(limb: Limb, table_z: float | None, physics: PhysicsConfig) -> ScriptedScene:
        asked.append((table_z, physics))
        return ScriptedScene(limb, goal, log)

    acq = acquire(task, config, seed=3, trials=4, scenes=scenes)
    t = acq.template
    assert t.trials["attempted"] == t.trials["successful"] == 4
    assert asked == [(None if task == "lift" else config.table_z, config.physics)] * 4
    assert [kind for kind, _ in log] == ["object", "run"] * 4
    assert len(t.points) > 0 and all(o.error < 1e-9 and o.tilt == 0.0 for o in acq.outcomes)
    # F_t is the scripted displacement, seen from the limb where the move started
    motion, T_touch_limb = log[-1][1]  # type: ignore[misc]
    R_world_limb = motion.body_pose_at(motion.hold, T_touch_limb).rotation
    np.testing.assert_allclose(acq.direction_limb, R_world_limb.T @ goal / np.linalg.norm(goal))
