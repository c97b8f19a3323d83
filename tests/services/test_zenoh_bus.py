"""The bus over real Zenoh: a router and two client sessions in this process."""

from __future__ import annotations

import threading
import time
from collections.abc import Iterator

import pytest
from service_helpers import free_port

from toolcog.errors import ConfigError, ToolcogError
from toolcog.messages import Keys
from toolcog.messages.augmentation import SolveRequest, ToolSpec
from toolcog_services.augmentation.client import request_plan
from toolcog_services.bus import Query, Reply
from toolcog_services.zenoh_bus import ZenohBus, open_session, router_config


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


def answered(bus: ZenohBus, key: str, payload: bytes, timeout: float = 10.0) -> list[Reply]:
    """The replies to a query sent until it gets one: a queryable takes a moment to be routed."""
    deadline = time.monotonic() + timeout
    while not (replies := bus.query(key, payload, timeout_s=1.0)):
        assert time.monotonic() < deadline, f"nobody answered on {key} in {timeout} s"
        time.sleep(0.02)
    return replies


def test_publish_reaches_a_subscriber(buses: tuple[ZenohBus, ZenohBus]) -> None:
    a, b = buses
    got: list[tuple[str, bytes]] = []
    b.subscribe("t/x/*", lambda key, payload: got.append((key, payload)))

    def published() -> bool:  # again until the subscription has reached the router
        a.publish("t/x/1", b"hello")
        return bool(got)

    assert wait_until(published)
    assert set(got) == {("t/x/1", b"hello")}


def test_query_answered_later_from_another_thread(buses: tuple[ZenohBus, ZenohBus]) -> None:
    a, b = buses

    def on_query(query: Query) -> None:
        threading.Timer(0.1, query.reply, args=(query.payload[::-1],)).start()

    b.answer("t/echo", on_query, complete=True)
    replies = answered(a, "t/echo", b"abc")
    assert [(r.ok, r.payload, r.transport) for r in replies] == [(True, b"cba", False)]


def test_error_replies_and_no_answerer(buses: tuple[ZenohBus, ZenohBus]) -> None:
    a, b = buses
    b.answer("t/bad", lambda q: q.reply_error(b"no"))
    replies = answered(a, "t/bad", b"")
    assert [(r.ok, r.payload, r.transport) for r in replies] == [(False, b"no", False)]
    assert a.query("t/nobody", b"", timeout_s=0.5) == []


def test_a_timeout_is_a_transport_error_not_an_answer(buses: tuple[ZenohBus, ZenohBus]) -> None:
    a, b = buses
    held: list[Query] = []
    b.answer("t/slow", held.append, complete=True)  # never answers
    assert wait_until(lambda: bool(a.query("t/slow", b"", timeout_s=0.3)), timeout=10)
    replies = a.query("t/slow", b"", timeout_s=0.3)
    assert [(r.ok, r.transport, r.timed_out) for r in replies] == [(False, True, True)]
    keys = Keys("t")
    b.answer(keys.augmentation_solve, held.append, complete=True)
    assert wait_until(lambda: bool(a.query(keys.augmentation_solve, b"", timeout_s=0.3)), 10)
    request = SolveRequest(task={}, tools=[ToolSpec(name="a", data={})])
    with pytest.raises(ToolcogError, match=r"no answer on .* within 0.3 s \(instance busy\?"):
        request_plan(a, keys, request, timeout_s=0.3)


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


def test_a_query_that_ran_out_of_time_is_told_so_once() -> None:
    from toolcog_services.bus import Reply
    from toolcog_services.zenoh_bus import _one_timeout

    late = Reply(False, b"Timeout", "k", transport=True)
    answer = Reply(True, b"x", "k")
    assert _one_timeout([late, answer, late]) == [late, answer]
    assert _one_timeout([answer]) == [answer]
