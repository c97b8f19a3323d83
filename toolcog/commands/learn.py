"""``toolcog learn TASK``: acquire a functionality template in simulation (Sec. 4.1)."""

from __future__ import annotations

import argparse
import json
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any


def register(subparsers: argparse._SubParsersAction) -> None:
    parser = subparsers.add_parser(
        "learn",
        help="acquire a functionality template with the robot's own hand, in simulation",
        description="Run the task with the bare hand in SAPIEN, accumulate hand-object contacts "
        "and save the functionality template (cached: a second run with the same --trials, "
        "--seed and config is instant; other settings relearn).",
    )
    parser.add_argument("task", help="push-forward, push-sideways, pull-back or lift")
    parser.add_argument("--force", action="store_true", help="relearn even if a template is cached")
    parser.add_argument(
        "--trials", type=int, default=None, help="number of trials (default: config)"
    )
    parser.add_argument("--seed", type=int, default=0, help="random seed of the trials (default 0)")
    parser.add_argument("--out", type=Path, default=None, help="template folder (default: cache)")
    parser.add_argument("--config", type=Path, default=None, help="acquisition YAML")
    parser.add_argument("--json", action="store_true", help="print a JSON summary on stdout")
    parser.set_defaults(handler=run)


def run(args: argparse.Namespace) -> int:
    from toolcog.errors import ToolcogError
    from toolcog.functionality.learn import check_seed
    from toolcog.limits import MAX_TRIALS, check_range
    from toolcog.motion.task_controllers import check_task

    task = check_task(args.task)
    if args.trials is not None:
        check_range("--trials", args.trials, 1, MAX_TRIALS, "simulated trials")
    try:
        check_seed(args.seed)
    except ToolcogError:
        raise ToolcogError(f"--seed must be an integer >= 0, got {args.seed}") from None
    learnt = learn_or_load(
        task,
        args.trials,
        args.seed,
        args.out,
        args.config,
        args.force,
        announce=None if args.json else print,
        show_bar=not args.json,
    )
    _report(learnt.template, learnt.path, learnt.figure, args.json, learnt.cached, learnt.stale)
    return 0


@dataclass(frozen=True)
class Learnt:
    """A template on disk: ``path``, its picture ``figure`` (None when it was cached),
    whether it was ``cached``, and why a cached one was relearnt (``stale``)."""

    template: Any
    path: Path
    figure: Path | None
    cached: bool
    stale: str | None


def learn_or_load(
    task: str,
    trials: int | None = None,
    seed: int = 0,
    out: Path | None = None,
    config_path: Path | None = None,
    force: bool = False,
    announce: Callable[[str], None] | None = None,
    show_bar: bool = True,
) -> Learnt:
    """The template of ``task``: the cached one when it was made with the same trials,
    seed and config (and has its picture), else acquired in SAPIEN now (a progress bar on
    stderr with ``show_bar``; why a cached one is relearnt goes to ``announce``) and
    cached."""
    from toolcog.functionality.config import load_acquisition_config
    from toolcog.functionality.learn import acquisition_request
    from toolcog.functionality.template import load_template, save_template, template_path
    from toolcog.limits import check_output_dir

    path = template_path(task, out)
    config = load_acquisition_config(config_path)
    n_trials = trials if trials is not None else config.trials
    request = acquisition_request(config, n_trials, seed)
    picture = path.with_suffix(".png")
    stale = None
    if path.is_file() and not force:
        template = load_template(path)
        if template.request == request and picture.is_file():
            return Learnt(template, path, None, True, None)
        stale = (
            f"cached template {path} was made with {_describe(template.request)}; "
            f"relearning with {_describe(request)}"
            if template.request != request
            else f"cached template {path} has no picture {picture.name}; relearning"
        )
        if announce is not None:
            announce(f"{task}: {stale}")
    check_output_dir("--out" if out is not None else "template cache", path.parent)

    from tqdm import tqdm

    from toolcog.functionality.figure import save_acquisition_figure
    from toolcog.functionality.learn import acquire
    from toolcog.sim.contact_trial import sapien_trial_scene

    with tqdm(total=n_trials, desc=f"learn {task}", unit="trial", disable=not show_bar) as bar:
        successes = 0

        def progress(_k: int, success: bool) -> None:
            nonlocal successes
            successes += int(success)
            bar.set_postfix(success=successes)
            bar.update(1)

        acq = acquire(task, config, seed, n_trials, progress, scenes=sapien_trial_scene)
    # The template is written last, so a template on disk always has its own picture: an
    # interrupted run leaves no template (the next run relearns) or both files.
    path.unlink(missing_ok=True)
    figure = save_acquisition_figure(acq, picture)
    save_template(acq.template, path)
    return Learnt(acq.template, path, figure, False, stale)


def _describe(request: dict | None) -> str:  # type: ignore[type-arg]
    if request is None:
        return "unrecorded settings"
    digest = str(request.get("config_sha256", "?"))[:12]
    return f"trials={request.get('trials')}, seed={request.get('seed')}, config {digest}"


def _report(template, path, figure, as_json: bool, cached: bool, stale: str | None = None) -> None:  # type: ignore[no-untyped-def]
    summary = {
        "task": template.task,
        "template": str(path),
        "figure": str(figure) if figure else str(path.with_suffix(".png")),
        "cached": cached,
        "voxels": len(template.points),
        "direction": [round(float(v), 4) for v in template.direction],
        "trials": template.trials,
        "history": {str(k): v for k, v in sorted(template.history.items())},
        "request": template.request,
        "stale_cache": stale,
    }
    if as_json:
        print(json.dumps(summary))
        return
    state = "cached" if cached else "learnt"
    t = template.trials
    print(
        f"{template.task}: {state} template {path} ({len(template.points)} voxels; "
        f"{t['successful']}/{t['attempted']} successful trials)"
    )
    for n, h in sorted(template.history.items()):
        print(f"  after {n:>2} successful trials: {h['voxels']} voxels, r = {h['radius']:.4f} m")
