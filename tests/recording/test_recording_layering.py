"""Rerun stays inside toolcog.recording, and the recording never imports the simulator."""

from __future__ import annotations

import ast
import subprocess
import sys
from pathlib import Path

PACKAGE = Path(__file__).resolve().parents[2] / "toolcog"


def imported_modules(source: str) -> set[str]:
    """Every module an import statement of ``source`` names (anywhere in the file)."""
    names: set[str] = set()
    for node in ast.walk(ast.parse(source)):
        if isinstance(node, ast.Import):
            names.update(alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            names.add(node.module)
    return names


def test_the_checker_sees_imports_inside_functions() -> None:
    source = (
        "import numpy\ndef f():\n    from rerun import archetypes\n    import toolcog.sim.world\n"
    )
    assert imported_modules(source) == {"numpy", "rerun", "toolcog.sim.world"}


def test_only_the_recording_package_imports_rerun_and_it_never_imports_sim() -> None:
    offenders = []
    for file in sorted(PACKAGE.rglob("*.py")):
        modules = imported_modules(file.read_text())
        inside = PACKAGE / "recording" in file.parents
        if not inside and any(m == "rerun" or m.startswith("rerun.") for m in modules):
            offenders.append(f"{file.relative_to(PACKAGE)} imports rerun")
        if inside and any(m == "toolcog.sim" or m.startswith("toolcog.sim.") for m in modules):
            offenders.append(f"{file.relative_to(PACKAGE)} imports toolcog.sim")
    assert offenders == []


def test_importing_the_recording_loads_neither_the_simulator_nor_zenoh() -> None:
    code = (
        "import sys, toolcog.recording; "
        "print(sorted(m for m in sys.modules if m.split('.')[0] in ('sapien', 'zenoh') "
        "or m.startswith('toolcog.sim')))"
    )
    out = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, check=True, cwd=PACKAGE.parent
    )
    assert out.stdout.strip() == "[]"
