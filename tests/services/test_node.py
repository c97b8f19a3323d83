"""The service skeleton: answers, rejected input reported on the error key while the node
keeps serving, health, liveliness."""

from __future__ import annotations

from toolcog.messages import Keys, decode, encode
from toolcog.messages.common import ErrorReport, Health, HealthRequest
from toolcog_services.local_bus import LocalBus
from toolcog_services.node import Rejected, ServiceNode


def node_on_bus() -> tuple[LocalBus, Keys, ServiceNode, list[bytes]]:
    bus, keys = LocalBus(), Keys("test")
    node = ServiceNode(bus, keys, "echo", "echo-1", log=lambda _text: None)
    errors: list[bytes] = []
    bus.subscribe(keys.error("echo"), lambda _key, payload: errors.append(payload))

    def echo(payload: bytes) -> bytes:
        if payload == b"bad":
            raise Rejected("bad input", "r1")
        if payload == b"bug":
            raise KeyError("boom")
        return payload[::-1]

    node.answer(f"{keys.root}/echo/do", echo)
    node.start()
    return bus, keys, node, errors


def test_answers_rejects_and_keeps_serving() -> None:
    bus, keys, _node, errors = node_on_bus()
    key = f"{keys.root}/echo/do"
    assert bus.query(key, b"abc", timeout_s=1.0)[0].payload == b"cba"
    bad = bus.query(key, b"bad", timeout_s=1.0)[0]
    assert not bad.ok
    report = decode(bad.payload, ErrorReport)
    assert report.reason == "bad input" and report.request_id == "r1" and report.key == key
    bug = decode(bus.query(key, b"bug", timeout_s=1.0)[0].payload, ErrorReport)
    assert bug.reason.startswith("internal error: KeyError")
    assert len(errors) == 2  # both published on the error key
    assert bus.query(key, b"xy", timeout_s=1.0)[0].payload == b"yx"  # still serving
    health = decode(
        bus.query(keys.health("echo"), encode(HealthRequest()), timeout_s=1.0)[0].payload, Health
    )
    assert (health.handled, health.rejected) == (2, 2)
    assert key in health.answers and keys.error("echo") in health.publishes
    assert bus.alive(keys.alive_pattern("echo")) == [keys.alive("echo", "echo-1")]


def test_a_bad_health_request_is_rejected_and_stop_withdraws_everything() -> None:
    bus, keys, node, errors = node_on_bus()
    reply = bus.query(keys.health("echo"), b"not a message", timeout_s=1.0)[0]
    assert not reply.ok and errors
    node.stop()
    assert bus.alive(keys.alive_pattern("echo")) == []
    assert bus.query(f"{keys.root}/echo/do", b"abc", timeout_s=0.2) == []
