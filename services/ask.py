"""Asking one service a question over the bus: the answer decoded, or one line saying why not."""

from __future__ import annotations

import time
from typing import TypeVar

from toolcog.errors import ToolcogError
from toolcog.messages import MessageError, decode, encode
from toolcog.messages.codec import Message
from toolcog.messages.common import ErrorReport
from toolcog_services.bus import Bus

M = TypeVar("M", bound=Message)


class ServiceError(ToolcogError):
    """A service answered with an error, or did not answer; ``key`` is where it was asked."""

    def __init__(self, key: str, reason: str) -> None:
        super().__init__(reason)
        self.key = key


def ask(
    bus: Bus,
    key: str,
    question: Message | bytes | None,
    answer: type[M],
    *,
    timeout_s: float,
    who: str = "service",
) -> M:
    """Query ``key`` with ``question`` (a message, its encoded bytes, or None for an empty
    payload) and decode the answer as ``answer``; ServiceError when no one answers, the
    query times out, or the service rejected it (its reason). ``who`` names the service in
    the messages (e.g. "augmentation instance")."""
    payload = (
        question if isinstance(question, bytes) else b"" if question is None else encode(question)
    )
    started = time.monotonic()
    replies = bus.query(key, payload, timeout_s=timeout_s)
    if not replies:
        raise ServiceError(
            key,
            f"no {who} serves {key} (no answer after {time.monotonic() - started:.1f} s; "
            "is the stack up? see 'toolcog status')",
        )
    reply = replies[0]
    if reply.timed_out:
        raise ServiceError(
            key, f"no answer on {key} within {timeout_s:g} s (instance busy? see 'toolcog status')"
        )
    if reply.transport:
        text = reply.payload.decode(errors="replace")[:200]
        raise ServiceError(key, f"the query on {key} failed in transport: {text}")
    try:
        if not reply.ok:
            report = decode(reply.payload, ErrorReport)
            raise ServiceError(key, f"{report.service} rejected it: {report.reason}")
        return decode(reply.payload, answer)
    except MessageError as error:
        raise ServiceError(key, f"unreadable answer on {key}: {error}") from error
