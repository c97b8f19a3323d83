"""An in-process bus: the test double of the bus interface.

Keys match exactly or through Zenoh's ``*`` (one chunk) and ``**`` (any chunks) wildcards.
Every publication is recorded in ``published`` so a test can read what a service sent.
Handlers run on the caller's thread; a query waits up to its timeout for replies sent
later from another thread.
"""

from __future__ import annotations

import threading
from collections.abc import Callable

from toolcog_services.bus import (
    AliveHandler,
    Bus,
    Closeable,
    Query,
    QueryHandler,
    Reply,
    SampleHandler,
)


def key_matches(pattern: str, key: str) -> bool:
    """Whether concrete ``key`` matches ``pattern`` (``*``: one chunk, ``**``: any chunks)."""
    return _match(pattern.split("/"), key.split("/"))


def _match(pattern: list[str], key: list[str]) -> bool:
    if not pattern:
        return not key
    head, rest = pattern[0], pattern[1:]
    if head == "**":
        return any(_match(rest, key[i:]) for i in range(len(key) + 1))
    if not key:
        return False
    return (head == "*" or head == key[0]) and _match(rest, key[1:])


class _Entry(Closeable):
    def __init__(self, remove: Callable[[], None]) -> None:
        self._remove: Callable[[], None] | None = remove

    def close(self) -> None:
        remove, self._remove = self._remove, None
        if remove is not None:
            remove()


class _LocalQuery(Query):
    def __init__(self, key: str, payload: bytes, sink: Callable[[Reply | None], None]) -> None:
        self.key = key
        self.payload = payload
        self._sink: Callable[[Reply | None], None] | None = sink

    def _send(self, reply: Reply) -> None:
        sink, self._sink = self._sink, None
        if sink is None:
            raise RuntimeError(f"query on {self.key} was already answered")
        sink(reply)

    def reply(self, payload: bytes) -> None:
        self._send(Reply(True, payload, self.key))

    def reply_error(self, payload: bytes) -> None:
        self._send(Reply(False, payload, self.key))


class LocalBus(Bus):
    """All declarations of one process, delivered synchronously."""

    def __init__(self) -> None:
        self._lock = threading.Lock()
        self._subscribers: list[tuple[str, SampleHandler]] = []
        self._answerers: list[tuple[str, QueryHandler, bool]] = []
        self._tokens: list[str] = []
        self._watchers: list[tuple[str, AliveHandler]] = []
        self.published: list[tuple[str, bytes]] = []

    def _add(self, items: list, item: object) -> Closeable:
        with self._lock:
            items.append(item)

        def remove() -> None:
            with self._lock:
                if item in items:
                    items.remove(item)

        return _Entry(remove)

    def publish(self, key: str, payload: bytes) -> None:
        with self._lock:
            self.published.append((key, payload))
            handlers = [h for p, h in self._subscribers if key_matches(p, key)]
        for handler in handlers:
            handler(key, payload)

    def subscribe(self, key: str, handler: SampleHandler) -> Closeable:
        return self._add(self._subscribers, (key, handler))

    def answer(self, key: str, handler: QueryHandler, *, complete: bool = False) -> Closeable:
        return self._add(self._answerers, (key, handler, complete))

    def query(
        self, key: str, payload: bytes, *, timeout_s: float, all_answers: bool = False
    ) -> list[Reply]:
        with self._lock:
            matching = [(h, c) for p, h, c in self._answerers if key_matches(p, key)]
        if not all_answers:
            complete = [m for m in matching if m[1]]
            matching = (complete or matching)[:1]
        replies: list[Reply] = []
        done = threading.Condition()

        def sink(reply: Reply | None) -> None:
            with done:
                if reply is not None:
                    replies.append(reply)
                done.notify_all()

        for handler, _ in matching:
            handler(_LocalQuery(key, payload, sink))
        with done:
            done.wait_for(lambda: len(replies) >= len(matching), timeout=timeout_s)
            return list(replies)

    def declare_alive(self, key: str) -> Closeable:
        with self._lock:
            self._tokens.append(key)
            watchers = [h for p, h in self._watchers if key_matches(p, key)]
        for handler in watchers:
            handler(key, True)

        def remove() -> None:
            with self._lock:
                self._tokens.remove(key)
                gone = [h for p, h in self._watchers if key_matches(p, key)]
            for handler in gone:
                handler(key, False)

        return _Entry(remove)

    def alive(self, pattern: str, *, timeout_s: float = 2.0) -> list[str]:
        with self._lock:
            return sorted({k for k in self._tokens if key_matches(pattern, k)})

    def watch_alive(self, pattern: str, handler: AliveHandler) -> Closeable:
        with self._lock:
            present = [k for k in self._tokens if key_matches(pattern, k)]
        for key in present:
            handler(key, True)
        return self._add(self._watchers, (pattern, handler))

    def close(self) -> None:
        with self._lock:
            self._subscribers.clear()
            self._answerers.clear()
            self._tokens.clear()
            self._watchers.clear()
