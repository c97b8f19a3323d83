"""Messages every service speaks: rejected-input reports and health/metadata answers."""

from __future__ import annotations

from typing import ClassVar

from pydantic import Field

from toolcog.messages.codec import Message, register


@register
class ErrorReport(Message):
    """An input a service rejected, with the reason; published on ``…/error/<service>``."""

    MESSAGE_TYPE: ClassVar[str] = "ErrorReport"
    MESSAGE_VERSION: ClassVar[int] = 1

    service: str = Field(description="Service that rejected the input, e.g. 'augmentation'.")
    instance: str = Field(description="Instance id of that service.")
    key: str = Field(description="Key expression the rejected input arrived on.")
    reason: str = Field(description="Why the input was rejected, one line.")
    request_id: str | None = Field(default=None, description="Request id, when it was readable.")
    stamp_s: float = Field(description="Wall-clock time of the rejection [s since the Unix epoch].")


@register
class HealthRequest(Message):
    """Asks every live instance of a service for its metadata (an empty payload also does)."""

    MESSAGE_TYPE: ClassVar[str] = "HealthRequest"
    MESSAGE_VERSION: ClassVar[int] = 1


@register
class Health(Message):
    """Metadata and counters of one service instance."""

    MESSAGE_TYPE: ClassVar[str] = "Health"
    MESSAGE_VERSION: ClassVar[int] = 1

    service: str = Field(description="Service name.")
    instance: str = Field(description="Instance id, unique among live instances.")
    pid: int = Field(description="Operating-system process id of the instance.")
    host: str = Field(description="Host name the instance runs on.")
    version: str = Field(description="toolcog version of the instance.")
    uptime_s: float = Field(ge=0, description="Time since the instance started [s].")
    handled: int = Field(ge=0, description="Requests answered with a result.")
    rejected: int = Field(ge=0, description="Requests answered with an error.")
    answers: list[str] = Field(description="Key expressions the instance answers.")
    publishes: list[str] = Field(description="Key expressions the instance publishes on.")
    methods: list[str] = Field(default_factory=list, description="Solver methods offered.")
