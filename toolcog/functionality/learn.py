"""Functionality acquisition by trials of the bare hand (paper Sec. 4.1).

For each trial: draw an object (a cube or an upright cylinder, 2-8 cm) and its start position
(uniform within the perturbation around the nominal one), run the task controller with the
task's touching frame, judge success, and, if it succeeded, accumulate the limb voxels the
object touched at every 100 Hz contact sample (eq. 1). The contact feature F_c (eqs. 2-4)
and the task feature F_t are then formed and stored as a template.

The hand is aimed at the *nominal* object position across the task direction and at the
sensed one along it: the 2 cm perturbation thus explores where on the hand the object is
met, while the push length stays exact.

The trials run wherever the caller says (:mod:`toolcog.functionality.trial`): ``toolcog
learn`` runs them in SAPIEN.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from toolcog.errors import ToolcogError
from toolcog.functionality.acquisition import ContactAccumulator, contact_voxels, task_feature
from toolcog.functionality.config import AcquisitionConfig, config_digest
from toolcog.functionality.limb import (
    Limb,
    VoxelSet,
    frame_in_limb,
    limb_geometry,
    limb_voxels,
    surface_samples,
)
from toolcog.functionality.objects import ObjectSpec, projected_area
from toolcog.functionality.template import FunctionalityTemplate
from toolcog.functionality.trial import TrialScenes
from toolcog.kinematics.poses import SE3, FloatArray
from toolcog.kinematics.robot_model import RobotModel, load_robot
from toolcog.motion.task_controllers import (
    TASK_DIRECTIONS,
    MotionParams,
    TaskMotion,
    check_task,
    plan_lift,
    plan_push,
    touch_rotation,
)

ProgressFn = Callable[[int, bool], None]


def check_seed(seed: object) -> int:
    """``seed`` if it is an integer >= 0 (what ``numpy.random.default_rng`` accepts)."""
    if isinstance(seed, bool) or not isinstance(seed, int | np.integer) or seed < 0:
        raise ToolcogError(f"the random seed must be an integer >= 0, got {seed!r}")
    return int(seed)


def acquisition_request(config: AcquisitionConfig, trials: int, seed: int) -> dict[str, Any]:
    """What an acquisition run was asked for: trials, seed and the parameters' digest."""
    return {"trials": int(trials), "seed": int(seed), "config_sha256": config_digest(config)}


@dataclass(frozen=True)
class TrialSetup:
    """One trial's draw: the object, its start pose (world) and the controller's motion."""

    obj: ObjectSpec
    T_world_object: SE3
    motion: TaskMotion


@dataclass
class TrialOutcome:
    """What a trial gave: success, the object's displacement (world, limb) and contacts."""

    success: bool
    displacement_world: FloatArray
    displacement_limb: FloatArray
    error: float
    tilt: float
    contact_masks: list[np.ndarray] = field(default_factory=list)
    contact_points: list[FloatArray] = field(default_factory=list)


@dataclass
class Acquisition:
    """A whole acquisition run: the template and what the pictures and statistics need."""

    template: FunctionalityTemplate
    limb: Limb
    voxels: VoxelSet
    snapshots: dict[int, np.ndarray]  # successful trials -> F_c mask over the limb voxels
    snapshot_radius: dict[int, float]
    outcomes: list[TrialOutcome]
    direction_limb: FloatArray


class TaskWorld:
    """Everything fixed for one task: robot, limb, its voxels, the touching frame."""

    def __init__(self, task: str, config: AcquisitionConfig, robot: RobotModel | None = None):
        self.task = check_task(task)
        if task not in config.tasks:
            raise ToolcogError(f"no parameters for task {task!r} in the acquisition config")
        self.config = config
        self.task_config = config.tasks[task]
        self.robot = robot if robot is not None else load_robot(config.robot)
        self.limb = limb_geometry(self.robot, self.task_config.finger_opening, config.limb_frame)
        self.voxels = limb_voxels(self.limb, config.voxel_size)
        self.T_limb_touch = frame_in_limb(
            self.robot, self.task_config.touch_frame, config.limb_frame
        )
        self.T_touch_limb = self.T_limb_touch.inverse()
        samples, _ = surface_samples(self.limb, 0.004)
        self.body_points_touch = self.T_touch_limb.apply(samples)
        self.direction = np.array(TASK_DIRECTIONS[task])
        m = config.motion
        hold = m.lift_hold if task == "lift" else 0.0
        self.motion_params = MotionParams(
            speed=m.speed,
            approach_clearance=m.approach_clearance,
            table_clearance=m.table_clearance,
            hold=hold,
            settle=m.settle,
        )
        # Lifting happens in the air, away from the table.
        self.table_z = None if task == "lift" else config.table_z

    def draw(self, rng: np.random.Generator) -> TrialSetup:
        """Draw one trial's object and start position, and plan the controller's motion."""
        c = self.config
        objects = c.object_params(self.task)
        shape = str(rng.choice(list(objects.shapes)))
        width = float(rng.uniform(objects.min_size, objects.max_size))
        height = float(rng.uniform(objects.min_size, objects.max_size))
        if shape == "box":
            height = width  # a cube (the height draw is kept so both shapes use the rng alike)
        obj = ObjectSpec(shape, (width, width, height), objects.density)  # type: ignore[arg-type]
        offset = rng.uniform(-c.perturbation, c.perturbation, size=2)
        params = self.motion_params
        if self.task == "lift":
            support = np.array([*c.nominal_object, c.lift_height])
            motion = plan_lift(support, self.task_config.distance, params)
            # The object rests on the flat surface, which faces straight up.
            center = support + np.array([offset[0], offset[1], 0.5 * height + 1e-4])
        else:
            nominal = np.array([*c.nominal_object, c.table_z + 0.5 * height])
            center = nominal + np.array([offset[0], offset[1], 0.0])
            d = self.direction
            aim = nominal + ((center - nominal) @ d) * d
            band = None
            side = self.task_config.object_side_y
            if side is not None:
                # a hooking posture: the object's near side against the wall beside the face
                across = touch_rotation(d)[:, 1]
                half = obj.half_extent(across)
                aim = center - (side + half) * across
                band = (side, side + 2.0 * half)
            motion = plan_push(
                d,
                aim,
                obj.half_extent(d),
                height,
                c.table_z,
                self.body_points_touch,
                self.task_config.distance,
                params,
                band,
            )
        return TrialSetup(obj, SE3.from_translation(center), motion)

    def run(self, setup: TrialSetup, scenes: TrialScenes) -> TrialOutcome:
        """Run one trial in a fresh scene of ``scenes`` and judge it."""
        scene = scenes(self.limb, self.table_z, self.config.physics)
        scene.add_object(setup.obj, setup.T_world_object)
        result = scene.run(setup.motion, self.T_touch_limb)
        disp = result.object_end.translation - result.object_start.translation
        goal = self.task_config.distance * self.direction
        error = float(np.linalg.norm(disp - goal))
        up = result.object_end.rotation[:, 2]
        tilt = float(np.arccos(np.clip(up[2], -1.0, 1.0)))
        success = error <= self.task_config.tolerance and tilt <= self.task_config.max_tilt
        disp_limb = result.T_world_limb_start.inverse().apply_direction(disp)
        outcome = TrialOutcome(success, disp, disp_limb, error, tilt)
        for sample in result.samples:
            outcome.contact_points.append(sample.points)
            if sample.touching:
                outcome.contact_masks.append(
                    contact_voxels(
                        self.voxels, setup.obj, sample.T_limb_object, self.config.contact_margin
                    )
                )
        return outcome


def acquire(
    task: str,
    config: AcquisitionConfig,
    seed: int,
    trials: int | None = None,
    progress: ProgressFn | None = None,
    robot: RobotModel | None = None,
    *,
    scenes: TrialScenes,
) -> Acquisition:
    """Learn the functionality template of ``task`` from ``trials`` trials.

    Args:
        task: task name.
        config: acquisition parameters.
        seed: seed of the trials' random draws.
        trials: number of trials (default ``config.trials``).
        progress: called after each trial with (trial index, success).
        robot: robot model (loaded from ``config.robot`` when omitted).
        scenes: where the trials run (SAPIEN's is
            :func:`toolcog.sim.contact_trial.sapien_trial_scene`).
    """
    n_trials = config.trials if trials is None else trials
    if n_trials < 1:
        raise ToolcogError(f"the number of trials must be >= 1, got {n_trials}")
    check_seed(seed)
    world = TaskWorld(task, config, robot)
    rng = np.random.default_rng(seed)
    acc = ContactAccumulator(world.voxels)
    sp = config.sphere_params(task)
    snapshots: dict[int, np.ndarray] = {}
    radii: dict[int, float] = {}
    history: dict[int, dict[str, float]] = {}
    outcomes: list[TrialOutcome] = []
    displacements: list[FloatArray] = []
    areas: list[float] = []
    for k in range(n_trials):
        setup = world.draw(rng)
        outcome = world.run(setup, scenes)
        outcomes.append(outcome)
        if outcome.success and outcome.contact_masks:
            for mask in outcome.contact_masks:
                acc.add(mask)
            displacements.append(outcome.displacement_limb)
            areas.append(projected_area(setup.obj, world.direction))
            n_success = len(displacements)
            if n_success in config.snapshots:
                feature, radius = acc.feature(sp.theta, sp.gamma, sp.r_min)
                snapshots[n_success] = feature
                radii[n_success] = radius
                history[n_success] = {
                    "voxels": int(feature.sum()),
                    "radius": radius,
                    "n_contacts": acc.n_contacts,
                }
        if progress is not None:
            progress(k, outcome.success)
    if not displacements:
        raise ToolcogError(f"no successful {task} trial out of {n_trials}: nothing to learn")
    feature, radius = acc.feature(sp.theta, sp.gamma, sp.r_min)
    direction_limb = task_feature(displacements)
    template = build_template(
        world,
        feature,
        acc.counts,
        radius,
        direction_limb,
        areas,
        seed,
        outcomes,
        acc.n_contacts,
        history,
        request=acquisition_request(config, n_trials, seed),
    )
    return Acquisition(
        template, world.limb, world.voxels, snapshots, radii, outcomes, direction_limb
    )


def build_template(
    world: TaskWorld,
    feature: np.ndarray,
    counts: np.ndarray,
    radius: float,
    direction_limb: FloatArray,
    areas: list[float],
    seed: int,
    outcomes: list[TrialOutcome],
    n_contacts: int,
    history: dict[int, dict[str, float]],
    request: dict[str, Any] | None = None,
) -> FunctionalityTemplate:
    """The template of the feature: points and normals in the template frame (origin at
    the feature's centroid F̄c, axes of the touching frame).

    ``request`` is what was asked for (:func:`acquisition_request`), stored for the cache.
    """
    feature = np.asarray(feature, dtype=bool)
    if feature.shape != (len(world.voxels),) or not feature.any():
        raise ToolcogError(
            f"task {world.task!r}: the contact feature is empty (no hand voxel registered a "
            f"contact in the successful trials); check contact_margin and the task's setup"
        )
    centers = world.voxels.surface_points[feature]
    centroid = centers.mean(axis=0)
    T_limb_template = SE3(world.T_limb_touch.rotation, centroid)
    T_template_limb = T_limb_template.inverse()
    successes = sum(o.success for o in outcomes)
    return FunctionalityTemplate(
        task=world.task,
        robot=world.config.robot,
        limb_frame=world.config.limb_frame,
        touch_frame=world.task_config.touch_frame,
        T_limb_template=T_limb_template,
        voxel_size=world.config.voxel_size,
        points=T_template_limb.apply(centers),
        normals=T_template_limb.apply_direction(world.voxels.normals[feature]),
        voxels=world.voxels.indices[feature],
        counts=counts[feature],
        direction=T_template_limb.apply_direction(direction_limb),
        mean_projected_area=float(np.mean(areas)),
        parameters=world.config.model_dump(mode="json"),
        seed=int(seed),
        trials={
            "attempted": len(outcomes),
            "successful": successes,
            "success_rate": successes / len(outcomes),
            "n_contacts": n_contacts,
            "radius": radius,
        },
        history=history,
        request=request,
    )
