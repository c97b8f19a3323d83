"""Functionality templates on disk.

A template is one JSON file, ``<cache>/templates/<task>.json`` (cache: ``$TOOLCOG_CACHE`` or
``~/.cache/toolcog``). Format (``format: "toolcog-functionality-template"``, ``version: 1``):

- ``task``: task name (``push-forward``, ``push-sideways``, ``pull-back``, ``lift``).
- ``frame``: the template frame — origin at F̄c, the centroid of the feature's points;
  axes those of the touching frame ``touch_frame`` (z = outward normal of the surface).
- ``limb_frame``, ``touch_frame``: robot frames; ``T_limb_template`` (4x4, row-major
  nested lists): the template frame in the limb frame.
- ``voxel_size`` [m]; ``points`` (n x 3): one point per contact-feature voxel of F_c — the
  mean of the hand's surface inside that voxel — in the template frame [m];
  ``normals`` (n x 3): the voxels' unit outward surface normals; ``voxels`` (n x 3):
  their integer coordinates (ix, iy, iz) in the limb frame (voxel = [i, i+1) * voxel_size);
  ``counts`` (n): contact samples each voxel registered (0 for voxels kept only by the
  spheres of eq. 3).
- ``direction`` (3): the task feature F_t (unit), in the template frame, at its origin.
- ``mean_projected_area``: Ā⊥ of eq. 6 over the trained objects [m^2].
- ``parameters``: the acquisition parameters used; ``seed``: the random seed.
- ``trials``: ``{"attempted", "successful", "success_rate", "n_contacts", "radius"}``.
- ``history``: ``{"<N successful trials>": {"voxels", "radius", "n_contacts"}}``.
- ``robot``, ``created`` (ISO 8601 UTC).
- ``request`` (optional): what was asked for, ``{"trials", "seed", "config_sha256"}``
  (the digest of the acquisition parameters, :func:`~toolcog.functionality.config.config_digest`);
  ``toolcog learn`` serves a cached template only when its request matches.

The points are those of the trained hand; for a new object, eq. 5 scales lengths by
sqrt(k_s) (:func:`~toolcog.functionality.objects.length_scale`), k_s being the area ratio
of eq. 6 (:func:`~toolcog.functionality.objects.size_scale`).
"""

from __future__ import annotations

import json
import os
from dataclasses import dataclass, field
from datetime import UTC, datetime
from pathlib import Path
from typing import Any

import numpy as np

from toolcog.errors import ConfigError, ToolcogError
from toolcog.kinematics.poses import SE3, FloatArray
from toolcog.motion.task_controllers import TASKS

FORMAT = "toolcog-functionality-template"
VERSION = 1


def cache_root() -> Path:
    """toolcog's cache folder: ``$TOOLCOG_CACHE`` or ``~/.cache/toolcog``."""
    return Path(os.environ.get("TOOLCOG_CACHE", "~/.cache/toolcog")).expanduser()


def template_dir() -> Path:
    """Default folder of the templates."""
    return cache_root() / "templates"


def template_path(task: str, folder: str | Path | None = None) -> Path:
    if task not in TASKS:
        raise ToolcogError(f"unknown task {task!r}; tasks: {', '.join(TASKS)}")
    return Path(folder if folder is not None else template_dir()) / f"{task}.json"


@dataclass(frozen=True)
class FunctionalityTemplate:
    """A learnt functionality feature F = {F_t, F_c} (see the module docstring)."""

    task: str
    robot: str
    limb_frame: str
    touch_frame: str
    T_limb_template: SE3
    voxel_size: float
    points: FloatArray
    normals: FloatArray
    voxels: np.ndarray
    counts: np.ndarray
    direction: FloatArray
    mean_projected_area: float
    parameters: dict[str, Any]
    seed: int
    trials: dict[str, Any]
    history: dict[int, dict[str, float]] = field(default_factory=dict)
    created: str = ""
    request: dict[str, Any] | None = None

    def limb_points(self) -> FloatArray:
        """The feature's points (n, 3) in the limb frame [m]."""
        return self.T_limb_template.apply(self.points)

    def voxel_indices(self) -> np.ndarray:
        """Integer voxel coordinates (n, 3) of the feature in the limb frame."""
        return np.asarray(self.voxels, dtype=np.int64)

    def to_json(self) -> dict[str, Any]:
        return {
            "format": FORMAT,
            "version": VERSION,
            "task": self.task,
            "robot": self.robot,
            "frame": "origin at the contact-feature centroid; axes of touch_frame",
            "limb_frame": self.limb_frame,
            "touch_frame": self.touch_frame,
            "T_limb_template": self.T_limb_template.as_matrix().tolist(),
            "voxel_size": self.voxel_size,
            "points": np.round(self.points, 7).tolist(),
            "normals": np.round(self.normals, 7).tolist(),
            "voxels": np.asarray(self.voxels, dtype=int).tolist(),
            "counts": [int(c) for c in self.counts],
            "direction": self.direction.tolist(),
            "mean_projected_area": self.mean_projected_area,
            "parameters": self.parameters,
            "seed": self.seed,
            "trials": self.trials,
            "history": {str(k): v for k, v in sorted(self.history.items())},
            "created": self.created or datetime.now(UTC).isoformat(timespec="seconds"),
            **({"request": self.request} if self.request is not None else {}),
        }


def save_template(template: FunctionalityTemplate, path: str | Path) -> Path:
    """Write ``template`` as JSON to ``path`` (atomically); returns the path."""
    p = Path(path)
    p.parent.mkdir(parents=True, exist_ok=True)
    tmp = p.with_name(f".{p.name}.tmp{os.getpid()}")
    tmp.write_text(json.dumps(template.to_json(), indent=1))
    tmp.replace(p)
    return p


def _array(raw: dict[str, Any], key: str, shape: tuple[int | None, ...], path: Path) -> FloatArray:
    try:
        arr = np.asarray(raw[key], dtype=float)
    except (KeyError, TypeError, ValueError) as exc:
        raise ConfigError(f"{path}: field {key!r} is missing or not numeric") from exc
    if arr.ndim != len(shape) or any(
        s is not None and s != n for s, n in zip(shape, arr.shape, strict=True)
    ):
        if not (arr.size == 0 and len(shape) == 2):
            raise ConfigError(f"{path}: field {key!r} must have shape {shape}, got {arr.shape}")
        arr = arr.reshape(0, shape[1] or 0)
    if not np.all(np.isfinite(arr)):
        raise ConfigError(f"{path}: field {key!r} has non-finite values")
    return arr


def load_template(path: str | Path) -> FunctionalityTemplate:
    """Read a template; a ConfigError names the file and what is wrong with it."""
    p = Path(path)
    try:
        raw = json.loads(p.read_text())
    except OSError as exc:
        raise ConfigError(f"{p}: cannot read template: {exc.strerror}") from exc
    except (json.JSONDecodeError, UnicodeDecodeError) as exc:
        raise ConfigError(f"{p}: not a valid template file (bad JSON: {exc})") from exc
    if not isinstance(raw, dict) or raw.get("format") != FORMAT:
        raise ConfigError(f"{p}: not a toolcog functionality template (format must be {FORMAT!r})")
    if raw.get("version") != VERSION:
        raise ConfigError(
            f"{p}: template version {raw.get('version')!r} is not supported (want {VERSION})"
        )
    task = raw.get("task")
    if task not in TASKS:
        raise ConfigError(f"{p}: unknown task {task!r}; tasks: {', '.join(TASKS)}")
    points = _array(raw, "points", (None, 3), p)
    normals = _array(raw, "normals", (None, 3), p)
    voxels = _array(raw, "voxels", (None, 3), p)
    counts = _array(raw, "counts", (None,), p).astype(np.int64)
    if not (len(points) == len(normals) == len(voxels) == len(counts)):
        raise ConfigError(f"{p}: points, normals, voxels and counts must have the same length")
    if not len(points):
        raise ConfigError(f"{p}: the template has no points (an empty contact feature)")
    if not np.array_equal(voxels, np.round(voxels)):
        raise ConfigError(f"{p}: voxels must be integer coordinates")
    direction = _array(raw, "direction", (3,), p)
    if abs(np.linalg.norm(direction) - 1.0) > 1e-6:
        raise ConfigError(f"{p}: direction must be a unit vector, got {direction.tolist()}")
    try:
        T = SE3.from_matrix(_array(raw, "T_limb_template", (4, 4), p))
        voxel_size = float(raw["voxel_size"])
        area = float(raw["mean_projected_area"])
        history = {int(k): dict(v) for k, v in dict(raw.get("history", {})).items()}
        trials = dict(raw["trials"])
        if not int(trials["successful"]) > 0:
            raise ConfigError(f"{p}: the template was made from 0 successful trials")
        request = raw.get("request")
        if request is not None and not isinstance(request, dict):
            raise ConfigError(f"{p}: field 'request' must be a mapping, got {request!r}")
        return FunctionalityTemplate(
            task=task,
            robot=str(raw["robot"]),
            limb_frame=str(raw["limb_frame"]),
            touch_frame=str(raw["touch_frame"]),
            T_limb_template=T,
            voxel_size=voxel_size,
            points=points,
            normals=normals,
            voxels=voxels.astype(np.int64),
            counts=counts,
            direction=direction,
            mean_projected_area=area,
            parameters=dict(raw["parameters"]),
            seed=int(raw["seed"]),
            trials=trials,
            history=history,
            created=str(raw.get("created", "")),
            request=request,
        )
    except (KeyError, TypeError, ValueError) as exc:
        raise ConfigError(f"{p}: template field missing or malformed: {exc}") from exc
