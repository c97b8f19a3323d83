"""Parameters of functionality acquisition, loaded strictly from ``config/acquisition.yaml``."""

from __future__ import annotations

import hashlib
import json
from pathlib import Path

from pydantic import BaseModel, ConfigDict, Field, model_validator

from toolcog.config import load_model
from toolcog.errors import ToolcogError
from toolcog.limits import MAX_TRIALS, MAX_VOXEL_M, MIN_VOXEL_M
from toolcog.motion.task_controllers import TASKS

#: The default parameter file.
DEFAULT_CONFIG = Path(__file__).resolve().parents[2] / "config" / "acquisition.yaml"


class _Strict(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)


class SphereParams(_Strict):
    """Contracting spheres (eq. 4): r_N = max(theta - gamma * n_C, r_min)."""

    theta: float = Field(gt=0, description="initial radius [m]")
    gamma: float = Field(gt=0, description="shrink per accumulated contact count [m]")
    r_min: float = Field(gt=0, description="smallest radius [m]")


class ObjectParams(_Strict):
    shapes: tuple[str, ...] = ("box", "cylinder")
    min_size: float = Field(gt=0)
    max_size: float = Field(gt=0)
    density: float = Field(gt=0)

    @model_validator(mode="after")
    def _check(self) -> ObjectParams:
        bad = [s for s in self.shapes if s not in ("box", "cylinder")]
        if bad or not self.shapes:
            raise ValueError(
                f"objects.shapes must be a non-empty list of box/cylinder, got {self.shapes}"
            )
        if self.max_size < self.min_size:
            raise ValueError("objects.max_size must be >= objects.min_size")
        return self


def steps_per_sample(timestep: float, contact_rate: float) -> int:
    """Physics steps between two contact samples: 1 / (contact_rate * timestep), which must
    be a whole number >= 1 (the samples would otherwise drift off the asked rate)."""
    if not (timestep > 0 and contact_rate > 0):
        raise ToolcogError(
            f"timestep and contact rate must be positive, got {timestep} s and {contact_rate} Hz"
        )
    ratio = 1.0 / (contact_rate * timestep)
    steps = round(ratio)
    if steps < 1 or abs(ratio - steps) > 1e-6 * ratio:
        raise ToolcogError(
            f"1 / (contact_rate * timestep) must be a whole number of physics steps, got "
            f"{ratio:.4g} (contact_rate {contact_rate} Hz, timestep {timestep} s)"
        )
    return steps


class PhysicsConfig(_Strict):
    timestep: float = Field(gt=0, le=0.01)
    contact_rate: float = Field(gt=0)
    contact_distance: float = Field(ge=0)
    friction: float = Field(ge=0)
    solver_iterations: int = Field(ge=1)

    @model_validator(mode="after")
    def _check(self) -> PhysicsConfig:
        try:
            steps_per_sample(self.timestep, self.contact_rate)
        except ToolcogError as exc:
            raise ValueError(str(exc)) from exc
        return self


class MotionConfig(_Strict):
    speed: float = Field(gt=0)
    approach_clearance: float = Field(ge=0)
    table_clearance: float = Field(ge=0)
    settle: float = Field(ge=0)
    lift_hold: float = Field(ge=0)


class TaskConfig(_Strict):
    touch_frame: str
    distance: float = Field(gt=0)
    tolerance: float = Field(gt=0)
    max_tilt: float = Field(gt=0)
    finger_opening: float = Field(ge=0, le=0.04)
    spheres: SphereParams | None = None  # overrides the global contracting-sphere parameters
    objects: ObjectParams | None = None  # overrides the global object draw
    # When set, the hand is aimed across the task direction so that the object's near side
    # lies at this y [m] of the touching frame (against the wall of a hooking posture),
    # rather than the object's centre on the frame's origin.
    object_side_y: float | None = None


class AcquisitionConfig(_Strict):
    """Every parameter of functionality acquisition (see config/acquisition.yaml)."""

    version: int
    robot: str
    limb_frame: str
    voxel_size: float = Field(ge=MIN_VOXEL_M, le=MAX_VOXEL_M)
    contact_margin: float = Field(ge=0)
    spheres: SphereParams
    trials: int = Field(ge=1, le=MAX_TRIALS)
    snapshots: tuple[int, ...]
    perturbation: float = Field(ge=0)
    nominal_object: tuple[float, float]
    lift_height: float
    table_z: float
    objects: ObjectParams
    physics: PhysicsConfig
    motion: MotionConfig
    tasks: dict[str, TaskConfig]

    def object_params(self, task: str) -> ObjectParams:
        """The object draw of ``task`` (its own, or the global one)."""
        own = self.tasks[task].objects if task in self.tasks else None
        return own if own is not None else self.objects

    def sphere_params(self, task: str) -> SphereParams:
        """The contracting-sphere parameters of ``task`` (its own, or the global ones)."""
        own = self.tasks[task].spheres if task in self.tasks else None
        return own if own is not None else self.spheres

    @model_validator(mode="after")
    def _check(self) -> AcquisitionConfig:
        if self.version != 1:
            raise ValueError(f"version must be 1, got {self.version}")
        unknown = [t for t in self.tasks if t not in TASKS]
        if unknown:
            raise ValueError(f"unknown task(s) {unknown}; tasks: {', '.join(TASKS)}")
        if any(s < 1 or s > MAX_TRIALS for s in self.snapshots):
            raise ValueError(f"snapshots must be trial counts in [1, {MAX_TRIALS}]")
        return self


def config_digest(config: AcquisitionConfig) -> str:
    """SHA-256 (hex) of the parameters' values: equal for equal parameters, whatever the
    file's layout or comments."""
    text = json.dumps(config.model_dump(mode="json"), sort_keys=True, separators=(",", ":"))
    return hashlib.sha256(text.encode()).hexdigest()


def load_acquisition_config(path: str | Path | None = None) -> AcquisitionConfig:
    """Read and validate an acquisition config; a ConfigError names the file and field."""
    return load_model(AcquisitionConfig, path if path is not None else DEFAULT_CONFIG)
