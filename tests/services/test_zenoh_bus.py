"""The bus over real Zenoh: a router and two client sessions in this process."""

from __future__ import annotations

import threading
import time
from collections.abc import Iterator

import pytest
from service_helpers import free_port

from services.bus import Query
from services.zenoh_bus import ZenohBus, open_session, router_config
from toolcog.errors import ConfigError


@pytest.fixture
def buses() -> Iterator[tuple[ZenohBus, ZenohBus]]:
    endpoint = f"tcp/127.0.0.1:{free_port()}"
    router = ZenohBus(open_session(router_config([endpoint]), "router"))
    a, b = ZenohBus.connect([endpoint]), ZenohBus.connect([endpoint])
    yield a, b
    for bus in (a, b, router):
        bus.close()


def wait_until(predicate, timeout: float = 5.0) -> bool:  # type: ignore[no-untyped-def]
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if predicate():
            return True
        time.sleep(0.01)
    return False


def test_publish_reaches_a_subscriber(buses: tuple[ZenohBus, ZenohBus]) -> None:
    a, b = buses
    got: list[tuple[str, bytes]] = []
    b.subscribe("t/x/*", lambda key, payload: got.append((key, payload)))
    time.sleep(0.2)  # the subscription travels to the router
    a.publish("t/x/1", b"hello")
    assert wait_until(lambda: got == [("t/x/1", b"hello")])


def test_query_answered_later_from_another_thread(buses: tuple[ZenohBus, ZenohBus]) -> None:
    a, b = buses

    def on_query(query: Query) -> None:
        threading.Timer(0.1, query.reply, args=(query.payload[::-1],)).start()

    b.answer("t/echo", on_query, complete=True)
    time.sleep(0.2)
    replies = a.query("t/echo", b"abc", timeout_s=5)
    assert [(r.ok, r.payload) for r in replies] == [(True, b"cba")]


def test_error_replies_and_no_answerer(buses: tuple[ZenohBus, ZenohBus]) -> None:
    a, b = buses
    b.answer("t/bad", lambda q: q.reply_error(b"no"))
    time.sleep(0.2)
    assert [(r.ok, r.payload) for r in a.query("t/bad", b"", timeout_s=5)] == [(False, b"no")]
    assert a.query("t/nobody", b"", timeout_s=0.5) == []


def test_liveliness_appears_and_vanishes(buses: tuple[ZenohBus, ZenohBus]) -> None:
    a, b = buses
    events: list[tuple[str, bool]] = []
    a.watch_alive("t/alive/*", lambda key, alive: events.append((key, alive)))
    token = b.declare_alive("t/alive/b")
    assert wait_until(lambda: ("t/alive/b", True) in events)
    # A liveliness query can trail the subscriber's event by a moment across the router.
    assert wait_until(lambda: a.alive("t/alive/*") == ["t/alive/b"])
    token.close()
    assert wait_until(lambda: ("t/alive/b", False) in events)
    assert a.alive("t/alive/*", timeout_s=0.5) == []


def test_bad_endpoint_is_a_config_error() -> None:
    with pytest.raises(ConfigError, match="endpoint"):
        ZenohBus.connect(["localhost"])
