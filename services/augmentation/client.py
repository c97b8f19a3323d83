"""Asking a running stack for a plan."""

from __future__ import annotations

from pathlib import Path

import pydantic

from toolcog.config import read_mapping
from toolcog.errors import ConfigError
from toolcog.messages import Keys, encode
from toolcog.messages.augmentation import Plan, SolveRequest, ToolSpec
from toolcog.messages.codec import M, describe_errors
from toolcog_services.ask import ask as ask_service
from toolcog_services.bus import Bus


def request_from_files(
    task: str | Path, tools: list[str | Path], *, method: str, nsim: int, seed: int
) -> SolveRequest:
    """A request carrying the contents of the task and tool files (named by file stem)."""
    names = [Path(t).stem for t in tools]
    if len(set(names)) != len(names):
        raise ConfigError(f"tool file names must differ (tools are named by file): {names}")
    try:
        return SolveRequest(
            task=read_mapping(task),
            tools=[
                ToolSpec(name=n, data=read_mapping(t)) for n, t in zip(names, tools, strict=True)
            ],
            method=method,  # type: ignore[arg-type]
            nsim=nsim,
            seed=seed,
        )
    except pydantic.ValidationError as error:
        raise ConfigError(f"bad request: {describe_errors(error)}") from error


def request_plan(bus: Bus, keys: Keys, request: SolveRequest, *, timeout_s: float) -> Plan:
    """Send ``request`` to ``…/augmentation/solve``; the Plan, or ToolcogError with the reason.

    A request without a ``timeout_s`` gets ``timeout_s``: the service drops it once this
    asker has stopped waiting, instead of solving it for nobody.
    """
    if request.timeout_s is None:
        request = request.model_copy(update={"timeout_s": timeout_s})
    return ask(bus, keys.augmentation_solve, encode(request), Plan, timeout_s=timeout_s)


def ask(bus: Bus, key: str, payload: bytes, reply_type: type[M], *, timeout_s: float) -> M:
    """The ``reply_type`` answer of the augmentation instance serving ``key``, or
    ToolcogError with the one-line reason (no instance, no answer in time, rejected)."""
    return ask_service(
        bus, key, payload, reply_type, timeout_s=timeout_s, who="augmentation instance"
    )
