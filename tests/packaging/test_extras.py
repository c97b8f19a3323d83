"""The core install serves a remote augmentation worker: no SAPIEN, Open3D, OpenCV, OMPL, Ruckig,
Rerun.

pyproject.toml keeps simulation, perception, motion planning and recordings in extras (`sim`,
`perception`, `motion`, `record`; `full` is all four). A worker installs the core alone, so everything it runs (the
planar search, MCTS, kinematics, messages and the augmentation service) must import and work
without the extras' modules. The check runs in a subprocess whose import system refuses those
modules, so a top-level import of one (or a lazy one on the solve path) fails it.
"""

from __future__ import annotations

import importlib.metadata
import json
import re
import subprocess
import sys
import textwrap
import tomllib
from pathlib import Path

import toolcog_services.augmentation.service as augmentation_service
import toolcog_services.local_bus as local_bus

ROOT = Path(__file__).resolve().parents[2]
PYPROJECT = tomllib.loads((ROOT / "pyproject.toml").read_text())
HEAVY_EXTRAS = ("sim", "perception", "motion", "record")
# The worker's packages; the augmentation service by whatever name it is installed under.
WORKER_PACKAGES = (
    "toolcog.planar",
    "toolcog.augmentation",
    "toolcog.kinematics",
    "toolcog.messages",
    augmentation_service.__name__.rsplit(".", 1)[0],
)
# cv2 comes with SAPIEN (opencv-python) and with the opencv-ppf extra.
REFUSED = (
    "sapien",
    "open3d",
    "cv2",
    "trimesh",
    "ompl",
    "ruckig",
    "rerun",
    "rerun_bindings",
    "rerun_cli",
)


def requirement_name(requirement: str) -> str:
    match = re.match(r"[A-Za-z0-9][A-Za-z0-9._-]*", requirement)
    assert match, requirement
    return match.group(0).lower().replace("_", "-")


def top_level_modules(distribution: str) -> set[str]:
    """The importable top-level names an installed distribution provides (from its RECORD)."""
    files = importlib.metadata.distribution(distribution).files or []
    names = set()
    for file in files:
        first = file.parts[0]
        if len(file.parts) == 1 and file.suffix in (".py", ".so"):
            names.add(first.split(".")[0])
        elif len(file.parts) == 2 and file.parts[1] == "__init__.py" and first.isidentifier():
            names.add(first)
    return names


def extra_distributions() -> set[str]:
    extras = PYPROJECT["project"]["optional-dependencies"]
    return {requirement_name(r) for extra in HEAVY_EXTRAS for r in extras[extra]}


def test_the_core_names_none_of_the_heavy_extras() -> None:
    core = {requirement_name(r) for r in PYPROJECT["project"]["dependencies"]}
    heavy = extra_distributions()
    assert {"sapien", "open3d", "ompl", "ruckig"} <= heavy
    assert not core & heavy, core & heavy
    assert not {name for name in core if name.startswith("opencv")}
    extras = PYPROJECT["project"]["optional-dependencies"]
    assert extras["full"] == [f"toolcog[{','.join(HEAVY_EXTRAS)}]"]


def test_the_refused_modules_are_every_module_of_the_heavy_extras() -> None:
    # So that a new package of a heavy extra is refused to the worker too.
    provided = set().union(*(top_level_modules(d) for d in extra_distributions()))
    assert provided, "the extras are installed in the test environment"
    assert provided <= set(REFUSED), provided - set(REFUSED)
    assert top_level_modules("opencv-python") == {"cv2"}


WORKER = textwrap.dedent(
    """
    import importlib, importlib.abc, json, pkgutil, sys

    REFUSED = {refused!r}

    class Refuse(importlib.abc.MetaPathFinder):
        def find_spec(self, name, path=None, target=None):
            if name.split(".")[0] in REFUSED:
                raise ModuleNotFoundError(f"refused to the worker: {{name}}", name=name)
            return None

    sys.meta_path.insert(0, Refuse())
    try:
        import sapien
    except ImportError:
        pass
    else:
        raise SystemExit("the finder let sapien through")

    imported = []
    for package in {packages!r}:
        module = importlib.import_module(package)
        imported.append(package)
        for info in pkgutil.walk_packages(module.__path__, package + "."):
            importlib.import_module(info.name)  # __main__ too: its imports are the worker's
            imported.append(info.name)

    # Serve one real request on the in-process bus: the solve path's lazy imports run too.
    import yaml
    from {bus_module} import LocalBus
    from {service_module} import AugmentationService
    from toolcog.messages import Keys, decode, encode
    from toolcog.messages.augmentation import Plan, SolveRequest, ToolSpec

    keys = Keys("worker")
    bus = LocalBus()
    service = AugmentationService(bus, keys, "w", part_timeout_s=60, log=lambda _: None)
    service.start()
    request = SolveRequest(
        task=yaml.safe_load(open({task!r})),
        tools=[ToolSpec(name="tool1", data=yaml.safe_load(open({tool!r})))],
        nsim=400,
        seed=0,
    )
    replies = bus.query(keys.augmentation_solve, encode(request), timeout_s=120)
    service.stop()
    assert len(replies) == 1 and replies[0].ok, replies
    plan = decode(replies[0].payload, Plan)

    # And the command line's planar solve.
    import toolcog.cli
    code = toolcog.cli.main(["planar", "--task", {task!r}, "--tool", {tool!r}, "--nsim", "400"])
    # A command of an extra says which extra, as a user error.
    detect = toolcog.cli.main(["detect", "--cloud", "none.ply", "--template", "example:lift"])

    loaded = sorted(m for m in sys.modules if m.split(".")[0] in REFUSED)
    print(json.dumps({{"imported": imported, "loaded": loaded, "cli": code, "detect": detect,
                       "utility": plan.results[0].utility}}))
    """
)


def test_the_worker_runs_without_the_heavy_extras() -> None:
    planar = ROOT / "config" / "planar"
    code = WORKER.format(
        refused=REFUSED,
        packages=WORKER_PACKAGES,
        bus_module=local_bus.__name__,
        service_module=augmentation_service.__name__,
        task=str(planar / "task1.yaml"),
        tool=str(planar / "tools" / "tool1.yaml"),
    )
    done = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, timeout=300, cwd=ROOT
    )
    assert done.returncode == 0, done.stderr[-3000:]
    report = json.loads(done.stdout.strip().splitlines()[-1])
    assert report["loaded"] == []
    assert report["cli"] == 0
    assert report["detect"] == 2
    assert "toolcog detect: error: needs " in done.stderr and "'perception'" in done.stderr
    assert report["utility"] is not None and report["utility"] > 0
    imported = set(report["imported"])
    assert {"toolcog.planar.solve", "toolcog.augmentation.mcts"} <= imported
    assert augmentation_service.__name__ in imported
    assert any(name.endswith(".__main__") for name in imported)
