"""The bounds of every input, from what the input means, in one place.

Each limit follows from the physical meaning of its field (a tool the planar arm can hold is
at most a couple of metres across, a candidate spacing finer than the 1 mm raster of the
medial axis means nothing), not from the host's memory. The CLI commands and the services
call the same checks, before any work; a failed check raises ConfigError with one line that
names the field, its value and the limit.
"""

from __future__ import annotations

import math
import os
import tempfile
from pathlib import Path

import numpy as np
from numpy.typing import ArrayLike

from toolcog.errors import ConfigError

# --- planar tools and tasks -----------------------------------------------------------
#: [m] widest planar tool: the planar arm reaches about 1 m, so twice that is ample.
MAX_TOOL_EXTENT_M = 2.0
#: [m^2] largest bounding box of a tool's outline (in its own frame): the medial axis is
#: found on a 1 mm raster of that box, 0.5 m^2 (a 2 m pole with a 25 cm head) is 0.5 M pixels.
MAX_TOOL_BOX_AREA_M2 = 0.5
#: outline vertices: the paper's tools have 6-12; a traced outline has tens.
MAX_OUTLINE_VERTICES = 200
#: [m] finest push / grasp spacing: five pixels of the 1 mm medial-axis raster.
MIN_SPACING_M = 0.005
#: push candidates of one tool (the paper's tools have about 40).
MAX_PUSH_CANDIDATES = 500
#: medial-axis grasp samples of one tool (the paper's tools have about 6).
MAX_GRASP_SAMPLES = 200
#: [m] farthest task coordinate from the arm's base (its reach is about 1 m).
MAX_WORKSPACE_M = 10.0
#: d_1 of eq. 22 (via points at d_1 (r_obj + r_obs) from an obstacle); 1.3 in the paper.
MAX_VIA_DISTANCE = 10.0
#: [m] finest sweep step of a push (the object is checked every sweep_step along its path).
MIN_SWEEP_STEP_M = 0.001

# --- search budgets ------------------------------------------------------------------
#: MCTS simulations of one solve: a larger budget takes minutes per tool.
MAX_NSIM = 200_000
#: seeds per Nsim in the planar experiment's convergence study (the paper uses 20).
MAX_SEEDS = 100
#: Nsim levels of the convergence study (default 4, plus 4 extra).
MAX_LEVELS = 16
#: largest seed of a numpy generator we accept (a 64-bit unsigned integer).
MAX_SEED = 2**63 - 1
#: [s] longest wait for a reply or a start-up (a day).
MAX_TIMEOUT_S = 86_400.0

# --- clouds and voxels ---------------------------------------------------------------
#: points in a cloud file: a 2 M-point scan is fine, 20 M is not a tool.
MAX_CLOUD_POINTS = 20_000_000
#: [bytes] largest cloud file: 20 M binary points with normals and colours.
MAX_CLOUD_FILE_BYTES = 600_000_000
#: [m] widest tool cloud (a tool is at most a few metres across).
MAX_CLOUD_EXTENT_M = 5.0
#: [m] farthest coordinate of a cloud from its frame's origin (a camera's or the world's).
MAX_CLOUD_COORDINATE_M = 1000.0
#: points the detector works on: its parameters were tuned on clouds of about 20 k points
#: (two rack views of a tool); a denser cloud is thinned to this many first. Measured on the
#: l_tool seen by three cameras: 20 k points give 35 push-forward candidates, the same
#: surface at 863 k points 20, and thinned back to 20 k again 35.
MAX_DETECT_POINTS = 20_000
#: [m] finest voxel of a functionality template (the hand's mesh is ~1 mm accurate).
MIN_VOXEL_M = 0.002
#: [m] coarsest voxel: a larger one is bigger than the hand's fingers.
MAX_VOXEL_M = 0.05
#: trials of one acquisition (each is seconds of simulation; the paper's converge in tens).
MAX_TRIALS = 1000

# --- files ---------------------------------------------------------------------------
#: [bytes] largest YAML file: every toolcog file is a few kilobytes.
MAX_YAML_BYTES = 4_000_000
#: magnitude above which a number in a file is refused: nothing toolcog reads is that
#: large, and squaring it must not overflow a float.
MAX_MAGNITUDE = 1e12


def check_range(
    field: str, value: float, low: float | None = None, high: float | None = None, why: str = ""
) -> None:
    """Raise ConfigError unless ``low <= value <= high`` (a finite number)."""
    reason = f" ({why})" if why else ""
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise ConfigError(f"{field} must be a number, got {value!r}")
    if not math.isfinite(value):
        raise ConfigError(f"{field} must be a finite number, got {value}")
    if low is not None and value < low:
        raise ConfigError(f"{field} {_number(value)} is below the minimum {_number(low)}{reason}")
    if high is not None and value > high:
        raise ConfigError(f"{field} {_number(value)} is above the maximum {_number(high)}{reason}")


def _number(value: float) -> str:
    """An integer as written (200000, not 2e+05); a float in the shortest form."""
    return str(value) if isinstance(value, int) else f"{value:g}"


def check_nsim(nsim: int, field: str = "nsim") -> None:
    check_range(field, nsim, 1, MAX_NSIM, "MCTS simulations")


def check_seed(seed: int, field: str = "seed") -> None:
    check_range(field, seed, 0, MAX_SEED, "a generator seed is a non-negative integer")


def check_timeout(timeout_s: float, field: str = "timeout") -> None:
    """A wait [s]: positive and at most a day."""
    check_range(field, timeout_s, 0, MAX_TIMEOUT_S, "seconds")
    if timeout_s == 0:
        raise ConfigError(f"{field} must be positive, got 0")


def check_tool_outline(
    outline: ArrayLike, push_spacing: float, grasp_spacing: float, source: str
) -> None:
    """Bound a planar tool before its candidates are built: extent, vertices, spacings and
    the candidate counts they imply (perimeter / spacing)."""
    p = np.asarray(outline, dtype=float).reshape(-1, 2)
    if len(p) > MAX_OUTLINE_VERTICES:
        raise ConfigError(
            f"{source}: outline has {len(p)} vertices, above the maximum {MAX_OUTLINE_VERTICES}"
        )
    if not np.all(np.isfinite(p)):
        raise ConfigError(f"{source}: outline has NaN or infinite coordinates")
    size = p.max(axis=0) - p.min(axis=0) if len(p) else np.zeros(2)
    if float(np.max(size)) > MAX_TOOL_EXTENT_M:
        raise ConfigError(
            f"{source}: outline is {np.max(size):.3g} m across, above the maximum "
            f"{MAX_TOOL_EXTENT_M:g} m (a tool the planar arm can hold)"
        )
    if float(np.prod(size)) > MAX_TOOL_BOX_AREA_M2:
        raise ConfigError(
            f"{source}: outline's bounding box is {size[0]:.3g} m x {size[1]:.3g} m, above the "
            f"maximum {MAX_TOOL_BOX_AREA_M2:g} m^2 (lay a long tool along its frame's x axis)"
        )
    for field, value in (("push_spacing", push_spacing), ("grasp_spacing", grasp_spacing)):
        check_range(f"{source}: {field}", value, MIN_SPACING_M, MAX_TOOL_EXTENT_M, "metres")
    perimeter = float(np.sum(np.linalg.norm(np.roll(p, -1, axis=0) - p, axis=1)))
    pushes = perimeter / push_spacing
    if pushes > MAX_PUSH_CANDIDATES:
        raise ConfigError(
            f"{source}: push_spacing {push_spacing:g} m gives ~{pushes:.0f} push candidates "
            f"on a {perimeter:.3g} m outline, above the maximum {MAX_PUSH_CANDIDATES}"
        )
    grasps = perimeter / 2 / grasp_spacing  # the medial axis is shorter than half the outline
    if grasps > MAX_GRASP_SAMPLES:
        raise ConfigError(
            f"{source}: grasp_spacing {grasp_spacing:g} m gives up to ~{grasps:.0f} grasp "
            f"samples on a {perimeter:.3g} m outline, above the maximum {MAX_GRASP_SAMPLES}"
        )


def check_workspace_point(field: str, point: ArrayLike) -> None:
    """A task coordinate (2,) [m] within MAX_WORKSPACE_M of the arm's base."""
    distance = float(np.max(np.abs(np.asarray(point, dtype=float))))
    if not distance <= MAX_WORKSPACE_M:
        raise ConfigError(
            f"{field} is {distance:.3g} m from the arm's base, above the maximum "
            f"{MAX_WORKSPACE_M:g} m"
        )


def check_cloud_size(source: str, n_points: int) -> None:
    if n_points > MAX_CLOUD_POINTS:
        raise ConfigError(
            f"{source}: {n_points} points, above the maximum {MAX_CLOUD_POINTS} of a tool cloud"
        )


def check_cloud_extent(source: str, points: ArrayLike) -> None:
    """A tool's cloud: coordinates within MAX_CLOUD_COORDINATE_M, at most MAX_CLOUD_EXTENT_M
    across."""
    p = np.asarray(points, dtype=float)
    scale = float(np.max(np.abs(p)))
    if not scale <= MAX_CLOUD_COORDINATE_M:
        raise ConfigError(
            f"{source}: coordinates reach {scale:.3g} m, above the maximum "
            f"{MAX_CLOUD_COORDINATE_M:g} m from the frame's origin"
        )
    extent = float(np.max(p.max(axis=0) - p.min(axis=0)))
    if not extent <= MAX_CLOUD_EXTENT_M:
        raise ConfigError(
            f"{source}: the cloud is {extent:.3g} m across, above the maximum "
            f"{MAX_CLOUD_EXTENT_M:g} m of a tool"
        )


def check_output_dir(field: str, folder: str | Path) -> Path:
    """Make ``folder`` (and its parents) and prove a file can be written in it, before the
    work whose results go there."""
    path = Path(folder)
    if path.exists() and not path.is_dir():
        raise ConfigError(f"{field} {path}: exists and is not a folder")
    try:
        path.mkdir(parents=True, exist_ok=True)
        with tempfile.NamedTemporaryFile(dir=path, prefix=".toolcog-write-test"):
            pass
    except OSError as error:
        raise ConfigError(f"{field} {path}: cannot write there ({error.strerror})") from None
    return path


def check_output_file(field: str, file: str | Path) -> Path:
    """A file to be written: its folder writable, and the file itself not a folder."""
    path = Path(file)
    if path.is_dir():
        raise ConfigError(f"{field} {path}: is a folder, not a file")
    check_output_dir(field, path.parent if str(path.parent) else Path(os.curdir))
    if path.exists() and not os.access(path, os.W_OK):
        raise ConfigError(f"{field} {path}: cannot write there (permission denied)")
    return path
