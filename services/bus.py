"""The bus a service talks through: publish, subscribe, query, answer, liveliness.

Services depend on this interface only. ``toolcog_services.zenoh_bus.ZenohBus`` is the real one;
``toolcog_services.local_bus.LocalBus`` runs in one process and lets a test feed scripted inputs
and read what a service sent.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from collections.abc import Callable
from dataclasses import dataclass


class Closeable(ABC):
    """A declaration (subscription, queryable, token) that ends when closed."""

    @abstractmethod
    def close(self) -> None: ...


@dataclass(frozen=True)
class Reply:
    """One answer to a query.

    ``ok`` False and ``transport`` False: the answerer replied with an error (its payload is
    the answerer's, e.g. an ErrorReport). ``transport`` True: no answerer's error but the
    transport's own (e.g. Zenoh's ``Timeout``); ``payload`` is its text.
    """

    ok: bool
    payload: bytes
    key: str
    transport: bool = False

    @property
    def timed_out(self) -> bool:
        """Whether this is the transport saying the query ran out of time."""
        return self.transport and self.payload.strip().lower() == b"timeout"


class Query(ABC):
    """A query a service received; answer it once with ``reply`` or ``reply_error``.

    It may be answered later, from another thread than the one that received it.
    """

    key: str
    payload: bytes

    @abstractmethod
    def reply(self, payload: bytes) -> None: ...

    @abstractmethod
    def reply_error(self, payload: bytes) -> None: ...


SampleHandler = Callable[[str, bytes], None]
QueryHandler = Callable[[Query], None]
AliveHandler = Callable[[str, bool], None]


class Bus(ABC):
    """Transport between services: keys are Zenoh key expressions, payloads bytes."""

    @abstractmethod
    def publish(self, key: str, payload: bytes) -> None:
        """Send ``payload`` to every subscriber of ``key``."""

    @abstractmethod
    def subscribe(self, key: str, handler: SampleHandler) -> Closeable:
        """Call ``handler(key, payload)`` for every sample on ``key`` (may be a pattern)."""

    @abstractmethod
    def answer(self, key: str, handler: QueryHandler, *, complete: bool = False) -> Closeable:
        """Call ``handler(query)`` for every query on ``key``.

        ``complete``: this answerer alone can serve the whole key, so a query that wants one
        answer is routed to one such answerer only.
        """

    @abstractmethod
    def query(
        self, key: str, payload: bytes, *, timeout_s: float, all_answers: bool = False
    ) -> list[Reply]:
        """Send a query and wait for its replies (at most ``timeout_s`` [s]).

        ``all_answers`` False: one complete answerer is asked; True: every answerer is.
        """

    @abstractmethod
    def declare_alive(self, key: str) -> Closeable:
        """Declare a liveliness token, withdrawn when closed or when the process dies."""

    @abstractmethod
    def alive(self, pattern: str, *, timeout_s: float = 2.0) -> list[str]:
        """Keys of the liveliness tokens that match ``pattern`` now, sorted."""

    @abstractmethod
    def watch_alive(self, pattern: str, handler: AliveHandler) -> Closeable:
        """Call ``handler(key, alive)`` as tokens matching ``pattern`` appear and vanish.

        Tokens alive at the time of the call are reported first.
        """

    @abstractmethod
    def close(self) -> None:
        """Close every declaration and the connection."""
