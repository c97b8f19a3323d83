"""The service's pure core: parse a request's contents and solve it tool by tool.

Each tool is solved on its own with the request's method, nsim and seed, so any split of
the tools across instances gives the same results as one instance solving them all.
"""

from __future__ import annotations

import json
import threading
import time
from collections import OrderedDict
from collections.abc import Callable
from typing import Any

from toolcog.messages.augmentation import ToolResult, ToolSpec
from toolcog.planar.solve import solve
from toolcog.planar.task import PlanarTask, parse_task
from toolcog.planar.tool2d import Tool2D, parse_tool


def parse_request_task(task: dict[str, Any]) -> PlanarTask:
    """The task of a request; raises ToolcogError naming the bad field."""
    return parse_task(task, source="request task")


def parse_request_tool(spec: ToolSpec) -> Tool2D:
    """One tool of a request; raises ToolcogError naming the tool and the bad field.

    parse_tool applies the limits of toolcog.limits (the CLI's), before any candidate is built.
    """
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
    progress: Callable[[int], None] | None = None,
) -> ToolResult:
    """The solver's result for one tool; ``instance`` labels who solved it.

    ``progress`` goes to the solver (see ``toolcog.planar.solve.solve``).
    """
    start = time.perf_counter()
    data = solve(task, tool, method=method, nsim=nsim, seed=seed, progress=progress).to_dict()
    best = data.get("best")
    return ToolResult(
        index=index,
        tool=name,
        instance=instance,
        utility=None if best is None else float(best["utility"]),
        result=data,
        solve_s=time.perf_counter() - start,
    )
