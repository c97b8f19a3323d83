"""Which part of toolcog may import what, read from the source (lazy imports included).

The rule (README, "Layout"):

- Only the command line (``toolcog/cli.py`` and ``toolcog/commands/``) may reach the
  services: import ``toolcog_services`` (the ``services/`` folder) or ``zenoh``. Every other
  module of ``toolcog/`` is the library (kinematics, planar, augmentation, functionality,
  motion, perception, objects, messages, sim, the top-level helpers such as config.py and
  errors.py, and any package added later) and never does, nor imports the command line.
- ``toolcog.functionality`` never imports ``toolcog.sim``: acquisition runs its trials
  through ``toolcog.functionality.trial``, which the SAPIEN scene implements. Nor do
  ``toolcog.motion`` and ``toolcog.tooluse``: they reach a robot through
  ``toolcog.motion.robot_io.RobotIO``, which the simulated robot implements.
- The arrows between toolcog's subpackages (and ``toolcog_services``) run one way: no cycle.

"Import" means any import statement anywhere in a file (module level, inside a function or
a class, under ``if TYPE_CHECKING``), relative ones resolved, and ``importlib.import_module``
or ``__import__`` with a literal name. The checkers are pure functions of the source text,
so the tests below also show them catching what they must catch.
"""

from __future__ import annotations

import ast
import subprocess
import sys
from collections.abc import Iterable, Mapping
from dataclasses import dataclass
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]

#: The part of toolcog that may reach the services: the command line.
COMMAND_LINE = ("toolcog.cli", "toolcog.commands")
#: The services: the service package (under its installed name, and the old one) and Zenoh.
SERVICES = ("toolcog_services", "services", "zenoh")
#: Never imported by the library: the services and the command line.
LIBRARY_NEVER = SERVICES + COMMAND_LINE
#: Further packages a library package never imports.
NEVER = {
    "toolcog.functionality": ("toolcog.sim",),
    "toolcog.motion": ("toolcog.sim",),
    "toolcog.tooluse": ("toolcog.sim",),
}


@dataclass(frozen=True)
class Import:
    """One import statement (or literal ``import_module`` call) at ``line``: the absolute
    ``module`` it names and, for ``from module import a, b``, the names ``a``, ``b``."""

    line: int
    module: str
    names: tuple[str, ...] = ()

    def targets(self) -> list[str]:
        """The most specific modules it may load: ``module.a`` for each imported name (which
        may be a module or a name in ``module``), else ``module``."""
        return [f"{self.module}.{n}" for n in self.names if n != "*"] or [self.module]

    def candidates(self) -> list[str]:
        """Every module it may load: ``module`` and its :meth:`targets`."""
        return [self.module, *(t for t in self.targets() if t != self.module)]


def _resolve(level: int, name: str | None, module: str, is_package: bool) -> str:
    """The absolute name of a relative import ``from <level dots><name> import ...``."""
    parts = module.split(".") if is_package else module.split(".")[:-1]
    base = parts[: len(parts) - (level - 1)]
    return ".".join([*base, name] if name else base)


def imports_of(source: str, module: str, is_package: bool = False) -> list[Import]:
    """Every import in the source of ``module``, wherever it stands, in line order."""
    found: list[Import] = []
    for node in ast.walk(ast.parse(source)):
        if isinstance(node, ast.Import):
            found += [Import(node.lineno, alias.name) for alias in node.names]
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                base = _resolve(node.level, node.module, module, is_package)
            found.append(Import(node.lineno, base, tuple(a.name for a in node.names)))
        elif isinstance(node, ast.Call) and node.args:
            func = node.func
            name = func.attr if isinstance(func, ast.Attribute) else getattr(func, "id", None)
            arg = node.args[0]
            literal = isinstance(arg, ast.Constant) and isinstance(arg.value, str)
            if name in ("import_module", "__import__") and literal:
                found.append(Import(node.lineno, str(arg.value)))
    return sorted(found, key=lambda imp: imp.line)


def within(name: str, prefixes: Iterable[str]) -> bool:
    """Whether module ``name`` is one of ``prefixes`` or inside one."""
    return any(name == p or name.startswith(p + ".") for p in prefixes)


def forbidden_imports(
    source: str, module: str, forbidden: Iterable[str], is_package: bool = False
) -> list[str]:
    """``"<module>:<line> imports <name>"`` for each import of ``source`` that may load a
    module inside ``forbidden`` (the first such name of the statement)."""
    forbidden = tuple(forbidden)
    bad = []
    for imp in imports_of(source, module, is_package):
        hit = next((c for c in imp.candidates() if within(c, forbidden)), None)
        if hit is not None:
            bad.append(f"{module}:{imp.line} imports {hit}")
    return bad


def layering_violations(modules: Mapping[str, tuple[str, bool]]) -> list[str]:
    """What the library imports that it must not; ``modules``: name -> (source, is package)."""
    bad: list[str] = []
    for name, (source, is_package) in sorted(modules.items()):
        if not within(name, ("toolcog",)) or within(name, COMMAND_LINE):
            continue
        never = LIBRARY_NEVER + tuple(
            p for owner, pkgs in NEVER.items() if within(name, (owner,)) for p in pkgs
        )
        bad += forbidden_imports(source, name, never, is_package)
    return bad


def _node(module: str, subpackages: set[str]) -> str | None:
    """The graph node ``module`` belongs to: its subpackage of toolcog (``toolcog`` for the
    package's own ``__init__``), ``toolcog_services``, or None outside ours."""
    parts = module.split(".")
    if parts[0] == "toolcog_services":
        return "toolcog_services"
    if parts[0] != "toolcog":
        return None
    top = ".".join(parts[:2])
    return top if top in subpackages else "toolcog"


def import_graph(modules: Mapping[str, tuple[str, bool]]) -> dict[str, dict[str, str]]:
    """Node -> {node it imports: the first place it does so, ``module:line``}."""
    subpackages = {".".join(m.split(".")[:2]) for m in modules if m.startswith("toolcog.")}
    graph: dict[str, dict[str, str]] = {}
    for name, (source, is_package) in sorted(modules.items()):
        here = _node(name, subpackages)
        if here is None:
            continue
        arrows = graph.setdefault(here, {})
        for imp in imports_of(source, name, is_package):
            for target in imp.targets():
                there = _node(target, subpackages)
                if there is not None and there != here:
                    arrows.setdefault(there, f"{name}:{imp.line}")
    return graph


def cycles(graph: Mapping[str, Mapping[str, str]]) -> list[list[str]]:
    """The strongly connected groups of more than one node (Tarjan), each sorted."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on_stack: set[str] = set()
    groups: list[list[str]] = []

    def visit(v: str) -> None:
        index[v] = low[v] = len(index)
        stack.append(v)
        on_stack.add(v)
        for w in sorted(graph.get(v, {})):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on_stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            group = []
            while True:
                w = stack.pop()
                on_stack.discard(w)
                group.append(w)
                if w == v:
                    break
            if len(group) > 1:
                groups.append(sorted(group))

    for v in sorted(graph):
        if v not in index:
            visit(v)
    return sorted(groups)


def describe(group: list[str], graph: Mapping[str, Mapping[str, str]]) -> list[str]:
    """The arrows inside a cycle, each with the first import that draws it."""
    return [f"{a} -> {b} ({graph[a][b]})" for a in group for b in group if b in graph[a]]


def tree_modules() -> dict[str, tuple[str, bool]]:
    """Every module of ``toolcog/`` and of ``services/`` (as ``toolcog_services``)."""
    modules: dict[str, tuple[str, bool]] = {}
    for folder, package in ((ROOT / "toolcog", "toolcog"), (ROOT / "services", "toolcog_services")):
        for path in sorted(folder.rglob("*.py")):
            parts = [package, *path.relative_to(folder).with_suffix("").parts]
            is_package = parts[-1] == "__init__"
            name = ".".join(parts[:-1] if is_package else parts)
            modules[name] = (path.read_text(), is_package)
    return modules


# --- the tree obeys the rule ---


def test_the_library_never_reaches_the_services_or_the_command_line() -> None:
    modules = tree_modules()
    assert "toolcog.kinematics.poses" in modules and "toolcog_services.supervisor" in modules
    assert layering_violations(modules) == []


def test_the_arrows_between_subpackages_run_one_way() -> None:
    graph = import_graph(tree_modules())
    assert "toolcog.sim" in graph["toolcog.commands"]  # the graph does see the lazy imports
    found = cycles(graph)
    assert found == [], "\n".join(line for group in found for line in describe(group, graph))


def test_the_command_line_reaches_the_services_only_inside_its_handlers() -> None:
    """It does reach them (so the checker's exemption is real), but building the parser
    imports neither the services nor Zenoh: ``toolcog --help`` needs neither."""
    stack = ROOT / "toolcog" / "commands" / "stack.py"
    seen = forbidden_imports(stack.read_text(), "toolcog.commands.stack", SERVICES)
    assert any("imports toolcog_services" in s for s in seen)
    code = (
        "import sys\n"
        "import toolcog.cli, toolcog.messages, toolcog.messages.augmentation\n"
        "import toolcog.messages.common, toolcog.messages.sensors\n"
        "toolcog.cli.build_parser()\n"
        "print(sorted(m for m in sys.modules if m.split('.')[0] in "
        "('zenoh', 'services', 'toolcog_services')))\n"
    )
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert done.stdout.strip() == "[]"


# --- the checkers catch what they must ---

LAZY = '''"""A library module that reaches the services the sneaky ways."""
import numpy as np
from typing import TYPE_CHECKING

from toolcog.errors import ToolcogError

if TYPE_CHECKING:
    from toolcog_services.bus import Bus


def publish(x):
    import zenoh

    return zenoh, np, ToolcogError


class Runner:
    def run(self):
        from toolcog_services.zenoh_bus import ZenohBus
        from ..commands import stack
        import importlib

        return ZenohBus, stack, importlib.import_module("zenoh")


def learn():
    from toolcog.sim.contact_trial import sapien_trial_scene

    return sapien_trial_scene
'''


def test_the_checker_catches_lazy_imports() -> None:
    violations = layering_violations({"toolcog.functionality.sneaky": (LAZY, False)})
    assert violations == [
        "toolcog.functionality.sneaky:8 imports toolcog_services.bus",
        "toolcog.functionality.sneaky:12 imports zenoh",
        "toolcog.functionality.sneaky:19 imports toolcog_services.zenoh_bus",
        "toolcog.functionality.sneaky:20 imports toolcog.commands",
        "toolcog.functionality.sneaky:23 imports zenoh",
        "toolcog.functionality.sneaky:27 imports toolcog.sim.contact_trial",
    ]
    # The same source is allowed in the command line, but for ...
    assert layering_violations({"toolcog.commands.sneaky": (LAZY, False)}) == []
    # ... and any package added later is library: the rule is by default.
    assert layering_violations({"toolcog.tooluse.plan": ("def f():\n    import zenoh\n", False)})
    assert layering_violations({"toolcog.errors": ("from toolcog import cli\n", False)}) == [
        "toolcog.errors:1 imports toolcog.cli"
    ]


def test_the_cycle_finder_catches_a_lazy_cycle() -> None:
    modules = {
        "toolcog.a.x": ("from toolcog.b.y import f\n", False),
        "toolcog.b.y": ("def f():\n    from ..a import x\n", False),
        "toolcog.b": ("", True),
        "toolcog.c": ("import toolcog.a.x\n", False),
    }
    graph = import_graph(modules)
    assert graph["toolcog.b"] == {"toolcog.a": "toolcog.b.y:2"}
    assert cycles(graph) == [["toolcog.a", "toolcog.b"]]
    assert describe(["toolcog.a", "toolcog.b"], graph) == [
        "toolcog.a -> toolcog.b (toolcog.a.x:1)",
        "toolcog.b -> toolcog.a (toolcog.b.y:2)",
    ]
    modules["toolcog.b.y"] = ("def f():\n    return 1\n", False)
    assert cycles(import_graph(modules)) == []
