"""Merging per-tool results, wherever each was solved, into one plan."""

from __future__ import annotations

from toolcog.messages.augmentation import Plan, ToolResult


def choose_best(results: list[ToolResult]) -> ToolResult | None:
    """The result of highest utility; ties go to the earlier tool; None when all infeasible."""
    best: ToolResult | None = None
    for result in sorted(results, key=lambda r: r.index):
        if result.utility is not None and (best is None or result.utility > best.utility):  # type: ignore[operator]
            best = result
    return best


def merge(
    request_id: str,
    results: list[ToolResult],
    *,
    n_tools: int,
    instances: list[str],
    coordinator: str,
    elapsed_s: float,
) -> Plan:
    """One plan from the per-tool results of every part; each tool must appear once."""
    ordered = sorted(results, key=lambda r: r.index)
    if [r.index for r in ordered] != list(range(n_tools)):
        raise ValueError(
            f"parts cover tools {[r.index for r in ordered]}, expected 0..{n_tools - 1} once each"
        )
    best = choose_best(ordered)
    return Plan(
        request_id=request_id,
        feasible=best is not None,
        best_index=None if best is None else best.index,
        best_tool=None if best is None else best.tool,
        best=None if best is None else best.result.get("best"),
        results=ordered,
        instances=instances,
        coordinator=coordinator,
        elapsed_s=elapsed_s,
    )
