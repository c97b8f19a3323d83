"""Asking a running stack for a plan."""

from __future__ import annotations

import time
from pathlib import Path

import pydantic

from toolcog.config import read_mapping
from toolcog.errors import ConfigError, ToolcogError
from toolcog.messages import Keys, MessageError, decode, encode
from toolcog.messages.augmentation import Plan, SolveRequest, ToolSpec
from toolcog.messages.codec import M, describe_errors
from toolcog.messages.common import ErrorReport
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
    start = time.monotonic()
    replies = bus.query(key, payload, timeout_s=timeout_s)
    if not replies:
        raise ToolcogError(
            f"no augmentation instance serves {key} (no answer after "
            f"{time.monotonic() - start:.1f} s; is the stack up? see 'toolcog status')"
        )
    reply = replies[0]
    if reply.timed_out:
        raise ToolcogError(
            f"no answer on {key} within {timeout_s} s (instance busy? "
            "see 'toolcog status'; a larger --timeout waits longer)"
        )
    if reply.transport:
        text = reply.payload.decode(errors="replace")[:200]
        raise ToolcogError(f"the query on {key} failed in transport: {text}")
    try:
        if not reply.ok:
            report = decode(reply.payload, ErrorReport)
            raise ToolcogError(f"augmentation rejected the request: {report.reason}")
        return decode(reply.payload, reply_type)
    except MessageError as error:
        raise ToolcogError(f"unreadable answer from augmentation: {error}") from error
