"""The service's pure core: parse a request's contents and solve it tool by tool.

Each tool is solved on its own with the request's method, nsim and seed, so any split of
the tools across instances gives the same results as one instance solving them all.
"""

from __future__ import annotations

import json
import threading
import time
from collections import OrderedDict
from dataclasses import dataclass
from typing import Any

from toolcog.messages.augmentation import ToolResult, ToolSpec
from toolcog.planar.solve import solve
from toolcog.planar.task import PlanarTask, parse_task
from toolcog.planar.tool2d import Tool2D, parse_tool

METHODS = ("mcts", "exhaustive", "template")


@dataclass(frozen=True)
class Problem:
    """A parsed task and its tools, with their positions in the original request."""

    task: PlanarTask
    tools: list[tuple[int, str, Tool2D]]
    method: str
    nsim: int
    seed: int


def parse_request_task(task: dict[str, Any]) -> PlanarTask:
    """The task of a request; raises ToolcogError naming the bad field."""
    return parse_task(task, source="request task")


def parse_request_tool(spec: ToolSpec) -> Tool2D:
    """One tool of a request; raises ToolcogError naming the tool and the bad field."""
    return parse_tool(spec.data, spec.name, source=f"request tool {spec.name!r}")


class ToolCache:
    """Parsed tools by content (name and file data), so a repeated tool is parsed once.

    Parsing builds the tool's candidates (medial axis, push points): tens of milliseconds.
    """

    def __init__(self, size: int = 64) -> None:
        self._size = size
        self._tools: OrderedDict[str, Tool2D] = OrderedDict()
        self._lock = threading.Lock()

    def parse(self, spec: ToolSpec) -> Tool2D:
        key = json.dumps([spec.name, spec.data], sort_keys=True)
        with self._lock:
            if key in self._tools:
                self._tools.move_to_end(key)
                return self._tools[key]
        tool = parse_request_tool(spec)
        with self._lock:
            self._tools[key] = tool
            while len(self._tools) > self._size:
                self._tools.popitem(last=False)
        return tool


def parse_problem(
    task: dict[str, Any],
    tools: list[ToolSpec],
    indices: list[int],
    *,
    method: str,
    nsim: int,
    seed: int,
) -> Problem:
    """Parse every part of a request before solving any; raises ToolcogError naming the part."""
    parsed = [
        (i, spec.name, parse_request_tool(spec)) for i, spec in zip(indices, tools, strict=True)
    ]
    return Problem(parse_request_task(task), parsed, method, nsim, seed)


def solve_tool(
    task: PlanarTask,
    index: int,
    name: str,
    tool: Tool2D,
    *,
    method: str,
    nsim: int,
    seed: int,
    instance: str,
) -> ToolResult:
    """The solver's result for one tool; ``instance`` labels who solved it."""
    start = time.perf_counter()
    data = solve(task, tool, method=method, nsim=nsim, seed=seed).to_dict()
    best = data.get("best")
    return ToolResult(
        index=index,
        tool=name,
        instance=instance,
        utility=None if best is None else float(best["utility"]),
        result=data,
        solve_s=time.perf_counter() - start,
    )


def solve_problem(problem: Problem, instance: str) -> list[ToolResult]:
    """Solve each tool of ``problem``, in order."""
    return [
        solve_tool(
            problem.task,
            index,
            name,
            tool,
            method=problem.method,
            nsim=problem.nsim,
            seed=problem.seed,
            instance=instance,
        )
        for index, name, tool in problem.tools
    ]
