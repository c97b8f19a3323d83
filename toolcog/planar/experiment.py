"""The planar tool-use experiment of paper Sec. 4.5: 3 tasks x 3 tools.

Runs every pair with MCTS, exhaustive search and the template baseline [30]; chooses a tool
per task by best utility (Fig. 4); counts solutions (Table S1); studies how MCTS converges
with Nsim over seeds (Fig. S6). ``run_experiment`` returns plain data; ``write_report``
turns it into PNG, JSON and Markdown.
"""

from __future__ import annotations

import json
from collections.abc import Callable, Sequence
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from toolcog.planar.params import PlanarParams
from toolcog.planar.solve import PlanarResult, default_arm, solve
from toolcog.planar.task import PlanarTask
from toolcog.planar.tool2d import Tool2D

WITHIN = 0.99  # "reaches the optimum": best utility >= 99% of the exhaustive optimum


@dataclass(frozen=True)
class ExperimentSettings:
    """nsim: MCTS budget of the main runs; seeds: runs per convergence level; levels: the
    Nsim of Fig. S6; extra_levels: tried on via tasks until 95% of seeds reach the optimum;
    s6_pairs: (task, tool) pairs drawn like Fig. S6 (the paper's, then the hardest), with
    ``s6_run_sets`` runs per level."""

    nsim: int = 3200
    seeds: int = 20
    levels: tuple[int, ...] = (400, 800, 1600, 3200)
    extra_levels: tuple[int, ...] = (6400, 12800, 25600, 51200)
    s6_pairs: tuple[tuple[str, str], ...] = (("task1", "tool3"), ("task2", "tool2"))
    s6_run_sets: int = 3


@dataclass
class LevelStats:
    """Convergence at one Nsim over seeds: fraction within 1% of the optimum, ratio best/optimum,
    fraction whose best action is the exhaustive optimum's, mean time per run [s]."""

    nsim: int
    fraction_within: float
    median_ratio: float
    min_ratio: float
    fraction_same_action: float
    mean_elapsed_s: float


@dataclass
class PairReport:
    task: str
    tool: str
    mcts: PlanarResult
    exhaustive: PlanarResult
    template: PlanarResult
    convergence: list[LevelStats] = field(default_factory=list)

    @property
    def nsim_95(self) -> int | None:
        """Smallest Nsim at which >= 95% of seeds reach 99% of the optimum."""
        for level in self.convergence:
            if level.fraction_within >= 0.95:
                return level.nsim
        return None


@dataclass
class ExperimentReport:
    settings: ExperimentSettings
    pairs: list[PairReport]
    chosen: dict[str, str]
    s6_runs: dict[tuple[str, str], dict[tuple[int, int], PlanarResult]]


def run_experiment(
    tasks: Sequence[PlanarTask],
    tools: Sequence[Tool2D],
    settings: ExperimentSettings | None = None,
    params: PlanarParams | None = None,
    progress: Callable[[str], None] | None = None,
) -> ExperimentReport:
    """Solve all task x tool pairs and the convergence study; ``progress`` gets a label per run."""
    settings = settings or ExperimentSettings()
    tick = progress or (lambda _label: None)
    pairs: list[PairReport] = []
    s6_runs: dict[tuple[str, str], dict[tuple[int, int], PlanarResult]] = {}
    for task in tasks:
        for tool in tools:
            ex = solve(task, tool, "exhaustive", params=params)
            tp = solve(task, tool, "template", params=params)
            main = solve(task, tool, "mcts", settings.nsim, 0, params)
            tick(f"{task.name}/{tool.name}")
            pair = PairReport(task.name, tool.name, main, ex, tp)
            is_s6 = (task.name, tool.name) in settings.s6_pairs
            levels = list(settings.levels) + (list(settings.extra_levels) if ex.has_via else [])
            for nsim in levels:
                if nsim > max(settings.levels) and pair.nsim_95 is not None:
                    break
                runs = []
                for seed in range(settings.seeds):
                    run = solve(task, tool, "mcts", nsim, seed, params)
                    runs.append(run)
                    if is_s6 and seed < settings.s6_run_sets:
                        s6_runs.setdefault((task.name, tool.name), {})[(seed, nsim)] = run
                    tick(f"{task.name}/{tool.name} Nsim={nsim}")
                pair.convergence.append(_level_stats(nsim, runs, ex))
            pairs.append(pair)
    chosen = choose_tools(pairs)
    return ExperimentReport(settings, pairs, chosen, s6_runs)


def count_runs(n_tasks: int, n_tools: int, settings: ExperimentSettings) -> int:
    """Runs reported to ``progress`` without the optional extra levels (for a progress bar)."""
    return n_tasks * n_tools * (1 + settings.seeds * len(settings.levels))


def _level_stats(nsim: int, runs: list[PlanarResult], exhaustive: PlanarResult) -> LevelStats:
    optimum = exhaustive.best_utility
    ratios = np.array([r.best_utility / optimum if optimum > 0 else 1.0 for r in runs])
    best_action = _action_key(exhaustive)
    same = [(_action_key(r) == best_action) for r in runs]
    return LevelStats(
        nsim=nsim,
        fraction_within=float(np.mean(ratios >= WITHIN)),
        median_ratio=float(np.median(ratios)),
        min_ratio=float(np.min(ratios)),
        fraction_same_action=float(np.mean(same)),
        mean_elapsed_s=float(np.mean([r.elapsed_s for r in runs])),
    )


def _action_key(result: PlanarResult) -> tuple[Any, ...] | None:
    b = result.best
    if b is None:
        return None
    return (b["grasp"], b["orientation"], b["point"], b.get("via"), b.get("point2"))


def choose_tools(pairs: Sequence[PairReport]) -> dict[str, str]:
    """Per task, the tool whose MCTS best utility is highest (Fig. 4); none if all infeasible."""
    chosen: dict[str, str] = {}
    for task in dict.fromkeys(p.task for p in pairs):
        candidates = [p for p in pairs if p.task == task and p.mcts.feasible]
        if candidates:
            chosen[task] = max(candidates, key=lambda p: p.mcts.best_utility).tool
    return chosen


# --- report files --------------------------------------------------------------------------


def write_report(
    report: ExperimentReport, tasks: Sequence[PlanarTask], tools: Sequence[Tool2D], out: Path
) -> list[Path]:
    """Write figures (PNG), tables (Markdown) and numbers (JSON) under ``out``; returns the files."""
    from toolcog.planar import figures

    out.mkdir(parents=True, exist_ok=True)
    lengths = default_arm().lengths
    task_by = {t.name: t for t in tasks}
    tool_by = {t.name: t for t in tools}
    written: list[Path] = []
    for pair in report.pairs:
        path = out / f"pair_{pair.task}_{pair.tool}.png"
        figures.pair_figure(path, task_by[pair.task], tool_by[pair.tool], pair.mcts, lengths)
        written.append(path)
    results = {(p.task, p.tool): p.mcts for p in report.pairs}
    figures.fig4(out / "fig4.png", tasks, tools, results, report.chosen)
    written.append(out / "fig4.png")
    for (task_name, tool_name), runs in report.s6_runs.items():
        path = out / f"fig_s6_{task_name}_{tool_name}.png"
        figures.fig_s6(
            path,
            runs,
            tool_by[tool_name],
            report.settings.levels,
            min(report.settings.s6_run_sets, report.settings.seeds),
        )
        written.append(path)
    data = report_data(report)
    (out / "results.json").write_text(json.dumps(data, indent=2))
    (out / "summary.md").write_text(report_markdown(report))
    written += [out / "results.json", out / "summary.md"]
    return written


def report_data(report: ExperimentReport) -> dict[str, Any]:
    """All numbers of the experiment as JSON-ready data."""
    return {
        "settings": asdict(report.settings),
        "chosen_tools": report.chosen,
        "pairs": [
            {
                "task": p.task,
                "tool": p.tool,
                "mcts": p.mcts.to_dict(),
                "exhaustive": p.exhaustive.to_dict(),
                "template": p.template.to_dict(),
                "convergence": [asdict(level) for level in p.convergence],
                "nsim_95": p.nsim_95,
            }
            for p in report.pairs
        ],
    }


def report_markdown(report: ExperimentReport) -> str:
    """Table S1, the tool choice of Fig. 4 and the convergence study, as Markdown."""
    tasks = list(dict.fromkeys(p.task for p in report.pairs))
    tools = list(dict.fromkeys(p.tool for p in report.pairs))
    cell = {(p.task, p.tool): p for p in report.pairs}
    lines = ["# Planar tool-use experiment (paper Sec. 4.5)", ""]
    lines += [
        "## Table S1: number of solutions",
        "",
        "Framework = every feasible combination (exhaustive); [30] = template baseline; "
        f"MCTS = distinct feasible combinations visited in {report.settings.nsim} simulations.",
        "",
    ]
    lines.append(
        "| task | " + " | ".join(f"{t} framework | {t} [30] | {t} MCTS" for t in tools) + " |"
    )
    lines.append("|---" * (1 + 3 * len(tools)) + "|")
    for task in tasks:
        row = [task]
        for tool in tools:
            p = cell[(task, tool)]
            row += [
                str(p.exhaustive.n_solutions),
                str(p.template.n_solutions),
                str(p.mcts.n_solutions),
            ]
        lines.append("| " + " | ".join(row) + " |")
    lines += ["", "## Tool choice (Fig. 4): best utility per tool", ""]
    lines.append("| task | " + " | ".join(tools) + " | chosen |")
    lines.append("|---" * (2 + len(tools)) + "|")
    for task in tasks:
        utils = [
            f"{cell[(task, tool)].mcts.best_utility:.4f} (opt {cell[(task, tool)].exhaustive.best_utility:.4f})"
            for tool in tools
        ]
        lines.append(f"| {task} | " + " | ".join(utils) + f" | {report.chosen.get(task, 'none')} |")
    lines += [
        "",
        "## Convergence (Fig. S6)",
        "",
        f"Fraction of {report.settings.seeds} seeds whose best utility is within 1% of the exhaustive "
        "optimum / median best/optimum / fraction returning the optimum's action / mean time per run.",
        "",
    ]
    lines.append(
        "| task | tool | Nsim | within 1% | median ratio | min ratio | same action | time [s] |"
    )
    lines.append("|---|---|---|---|---|---|---|---|")
    for p in report.pairs:
        for level in p.convergence:
            lines.append(
                f"| {p.task} | {p.tool} | {level.nsim} | {level.fraction_within:.2f} | "
                f"{level.median_ratio:.4f} | {level.min_ratio:.4f} | {level.fraction_same_action:.2f} | "
                f"{level.mean_elapsed_s:.3f} |"
            )
    lines += ["", "Nsim at which 95% of seeds reach 99% of the optimum:", ""]
    for p in report.pairs:
        lines.append(
            f"- {p.task} / {p.tool}: {p.nsim_95 if p.nsim_95 is not None else 'not reached'}"
        )
    return "\n".join(lines) + "\n"
