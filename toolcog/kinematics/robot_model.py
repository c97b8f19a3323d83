"""Robot models: a Pinocchio kinematic model with its Coal collision geometry.

A :class:`RobotModel` is immutable, like ``pin.Model``; everything that changes with ``q``
lives in ``pin.Data`` / ``pin.GeometryData`` (see :mod:`toolcog.kinematics.kinematics`).

Collision pairs kept in ``collision_model``: every pair of geometry objects except
- objects on the same rigid body (one joint, links merged through fixed joints),
- objects on adjacent bodies (one body's joint is the other's parent joint),
- pairs of links that an SRDF (``<disable_collisions link1=.. link2=..>``) or a YAML list
  (``[[link_a, link_b], ...]`` or ``{disabled_collisions: [[link_a, link_b], ...]}``) disables.
"""

from __future__ import annotations

import sys
import xml.etree.ElementTree as ET
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pinocchio as pin
from pydantic import BaseModel, ConfigDict, StrictStr

from toolcog.config import parse_model, read_yaml
from toolcog.errors import ConfigError, ToolcogError
from toolcog.kinematics.poses import FloatArray

#: Folder holding one sub-folder per robot: ``robots/<name>/<name>.urdf``.
ROBOTS_DIR = Path(__file__).resolve().parents[2] / "robots"

LinkPair = tuple[str, str]


@dataclass(frozen=True, eq=False)
class RobotModel:
    """A robot: kinematics (``model``) and collision geometry (``collision_model``).

    Fields:
        name: robot name (the URDF's folder name, or the URDF file stem).
        urdf_path: the URDF this model was built from.
        model: Pinocchio kinematic model; do not modify it.
        collision_model: Coal geometry of the links, with the collision pairs to check.
        ignored_pairs: link-name pairs whose collisions are never checked (sorted names).
        data: Pinocchio data cached for this model. Shared by every caller of the
            functions in :mod:`toolcog.kinematics.kinematics`, so NOT thread-safe: give
            each thread its own ``model.createData()`` if you need concurrency.
    """

    name: str
    urdf_path: Path
    model: pin.Model = field(repr=False)
    collision_model: pin.GeometryModel = field(repr=False)
    ignored_pairs: tuple[LinkPair, ...] = ()
    data: pin.Data = field(init=False, repr=False)

    def __post_init__(self) -> None:
        object.__setattr__(self, "data", self.model.createData())

    @property
    def nq(self) -> int:
        return int(self.model.nq)

    @property
    def nv(self) -> int:
        return int(self.model.nv)

    @property
    def lower(self) -> FloatArray:
        """Lower joint position limits (nq,) [rad or m]."""
        return np.array(self.model.lowerPositionLimit, dtype=float)

    @property
    def upper(self) -> FloatArray:
        """Upper joint position limits (nq,) [rad or m]."""
        return np.array(self.model.upperPositionLimit, dtype=float)

    @property
    def joint_names(self) -> list[str]:
        """Names of the moving joints, in configuration order (``universe`` left out)."""
        return [str(n) for n in list(self.model.names)[1:]]

    @property
    def frame_names(self) -> list[str]:
        """Names of every frame of the model (links, joints, fixed frames)."""
        return [str(f.name) for f in self.model.frames]

    def frame_id(self, name: str) -> int:
        """Index of frame ``name``; a :class:`ToolcogError` lists the frames that exist."""
        if not self.model.existFrame(name):
            raise ToolcogError(
                f"robot {self.name!r} has no frame {name!r}; frames: {', '.join(self.frame_names)}"
            )
        return int(self.model.getFrameId(name))

    def link_of_geometry(self, geometry_index: int) -> str:
        """Name of the link (frame) that carries collision object ``geometry_index``."""
        obj = self.collision_model.geometryObjects[geometry_index]
        return str(self.model.frames[obj.parentFrame].name)


def example_robot_data_share() -> Path:
    """The ``share`` folder of the installed example-robot-data wheel.

    ``package://example-robot-data/...`` mesh paths resolve against this folder.
    """
    for entry in sys.path:
        share = Path(entry) / "cmeel.prefix" / "share"
        if (share / "example-robot-data").is_dir():
            return share
    raise ToolcogError(
        "example-robot-data is not installed (no cmeel.prefix/share/example-robot-data on "
        "sys.path); install it with `pip install example-robot-data`"
    )


def _default_package_dirs() -> list[str]:
    try:
        return [str(example_robot_data_share())]
    except ToolcogError:
        return []


def available_robots() -> list[str]:
    """Names of the robots under ``robots/`` (folders holding ``<name>.urdf``)."""
    if not ROBOTS_DIR.is_dir():
        return []
    return sorted(p.name for p in ROBOTS_DIR.iterdir() if (p / f"{p.name}.urdf").is_file())


def load_robot(name: str) -> RobotModel:
    """Load ``robots/<name>/<name>.urdf``, with ``<name>.srdf`` or ``<name>_collisions.yaml``
    beside it (if present) for the disabled collision pairs."""
    folder = ROBOTS_DIR / name
    urdf = folder / f"{name}.urdf"
    if not urdf.is_file():
        raise ToolcogError(
            f"no robot {name!r} (looked for {urdf}); robots: {', '.join(available_robots())}"
        )
    disabled: Path | None = None
    for candidate in (folder / f"{name}.srdf", folder / f"{name}_collisions.yaml"):
        if candidate.is_file():
            disabled = candidate
            break
    return load_robot_from_urdf(urdf, srdf=disabled, name=name)


def load_robot_from_urdf(
    path: str | Path,
    package_dirs: Sequence[str | Path] | None = None,
    srdf: str | Path | None = None,
    *,
    name: str | None = None,
) -> RobotModel:
    """Build a :class:`RobotModel` from a URDF file.

    Args:
        path: URDF file.
        package_dirs: folders against which ``package://`` paths resolve; by default the
            example-robot-data share folder.
        srdf: optional SRDF, or YAML list of link pairs, of collisions to disable.
        name: robot name; by default the URDF's file stem.
    """
    urdf = Path(path)
    if not urdf.is_file():
        raise ToolcogError(f"URDF file not found: {urdf}")
    dirs = [str(d) for d in package_dirs] if package_dirs is not None else _default_package_dirs()
    try:
        model, collision_model = pin.buildModelsFromUrdf(
            str(urdf), package_dirs=dirs, geometry_types=pin.GeometryType.COLLISION
        )
    except (RuntimeError, ValueError) as exc:
        raise ToolcogError(f"cannot load URDF {urdf}: {exc}") from exc
    disabled = read_disabled_pairs(srdf) if srdf is not None else set()
    ignored = add_collision_pairs(model, collision_model, disabled)
    return RobotModel(
        name=name or urdf.stem,
        urdf_path=urdf,
        model=model,
        collision_model=collision_model,
        ignored_pairs=tuple(sorted(ignored)),
    )


def _pair(a: str, b: str) -> LinkPair:
    return (a, b) if a <= b else (b, a)


class DisabledCollisions(BaseModel):
    """A YAML file of link pairs whose collisions are not checked."""

    model_config = ConfigDict(extra="forbid")

    disabled_collisions: list[tuple[StrictStr, StrictStr]] = []


def read_disabled_pairs(path: str | Path) -> set[LinkPair]:
    """Link pairs disabled by an SRDF file or a YAML file (see the module docstring)."""
    p = Path(path)
    if not p.is_file():
        raise ToolcogError(f"collision-pair file not found: {p}")
    if p.suffix.lower() in (".yaml", ".yml"):
        raw = read_yaml(p)
        data = {"disabled_collisions": raw} if isinstance(raw, list) else raw
        try:
            listed = parse_model(DisabledCollisions, data, str(p)).disabled_collisions
        except ConfigError as error:
            raise ConfigError(
                f"{error} (disabled_collisions is a list of [link_a, link_b] pairs of names)"
            ) from None
        return {_pair(a, b) for a, b in listed}
    try:
        root = ET.parse(p).getroot()
    except ET.ParseError as exc:
        raise ToolcogError(f"cannot parse SRDF {p}: {exc}") from exc
    pairs: set[LinkPair] = set()
    for el in root.iter("disable_collisions"):
        a, b = el.get("link1"), el.get("link2")
        if not a or not b:
            raise ToolcogError(f"{p}: <disable_collisions> needs link1 and link2 attributes")
        pairs.add(_pair(a, b))
    return pairs


def bodies_adjacent(model: pin.Model, joint_a: int, joint_b: int) -> bool:
    """Whether two bodies (named by their joints) are one body or joined by one joint."""
    return (
        joint_a == joint_b or model.parents[joint_a] == joint_b or model.parents[joint_b] == joint_a
    )


def add_collision_pairs(
    model: pin.Model, collision_model: pin.GeometryModel, disabled: Iterable[LinkPair] = ()
) -> set[LinkPair]:
    """Fill ``collision_model`` with all pairs except adjacent and ``disabled`` ones.

    Returns the link-name pairs left out.
    """
    disabled_set = {_pair(a, b) for a, b in disabled}
    collision_model.removeAllCollisionPairs()
    objects = list(collision_model.geometryObjects)
    links = [str(model.frames[o.parentFrame].name) for o in objects]
    ignored: set[LinkPair] = set()
    for i in range(len(objects)):
        for j in range(i + 1, len(objects)):
            pair = _pair(links[i], links[j])
            if (
                bodies_adjacent(model, objects[i].parentJoint, objects[j].parentJoint)
                or pair in disabled_set
            ):
                if links[i] != links[j]:
                    ignored.add(pair)
                continue
            collision_model.addCollisionPair(pin.CollisionPair(i, j))
    return ignored
