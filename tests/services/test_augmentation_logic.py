"""The augmentation service over the in-process bus, with the real planar solver."""

from __future__ import annotations

import struct
import threading
import time
from typing import Any

import pytest
from service_helpers import NSIM, TASKS, TOOLS, comparable, load, reference

from toolcog.messages import Keys, decode, encode
from toolcog.messages.augmentation import Plan, SolvePart, SolveRequest, ToolResult, ToolSpec
from toolcog.messages.common import ErrorReport, Health
from toolcog_services.augmentation.merge import choose_best, merge
from toolcog_services.augmentation.service import (
    AugmentationService,
    DuplicateInstance,
    RequestBounds,
)
from toolcog_services.local_bus import LocalBus, key_matches

KEYS = Keys("unit")


def three_tool_request(task: int = 0, **extra: object) -> SolveRequest:
    return SolveRequest(
        task=load(TASKS[task]),
        tools=[ToolSpec(name=p.stem, data=load(p)) for p in TOOLS],
        **{"nsim": NSIM, "seed": 3, **extra},  # type: ignore[arg-type]
    )


def result(index: int, utility: float | None) -> ToolResult:
    return ToolResult(
        index=index, tool=f"t{index}", instance="i", utility=utility, result={}, solve_s=0
    )


def test_best_tool_is_the_highest_utility_ties_to_the_earlier() -> None:
    assert choose_best([result(0, 0.2), result(1, 0.5), result(2, 0.5)]).index == 1  # type: ignore[union-attr]
    assert choose_best([result(1, 0.5), result(0, 0.5)]).index == 0  # type: ignore[union-attr]
    assert choose_best([result(0, None), result(1, None)]) is None


def test_merge_refuses_a_missing_or_repeated_tool() -> None:
    with pytest.raises(ValueError, match="cover tools"):
        merge(
            "r",
            [result(0, 0.1), result(0, 0.1)],
            n_tools=2,
            instances=["i"],
            coordinator="i",
            elapsed_s=0,
        )


def test_key_patterns_of_the_local_bus() -> None:
    assert key_matches("a/*/c", "a/b/c") and not key_matches("a/*", "a/b/c")
    assert key_matches("a/**", "a/b/c") and key_matches("a/**/c", "a/c")


@pytest.fixture
def bus() -> LocalBus:
    return LocalBus()


def start(bus: LocalBus, instance: str) -> AugmentationService:
    service = AugmentationService(bus, KEYS, instance, part_timeout_s=60, log=lambda _: None)
    service.start()
    return service


@pytest.mark.parametrize("method", ["mcts", "template"])
def test_plan_is_answered_published_and_equal_to_the_solver(bus: LocalBus, method: str) -> None:
    service = start(bus, "one")
    try:
        request = three_tool_request(method=method, seed=5)
        replies = bus.query(KEYS.augmentation_solve, encode(request), timeout_s=60)
        assert len(replies) == 1 and replies[0].ok
        plan = decode(replies[0].payload, Plan)
        published = [p for k, p in bus.published if k == KEYS.augmentation_plan]
        assert [decode(p, Plan) for p in published] == [plan]
        expected = reference(request)
        assert [comparable(r.result) for r in plan.results] == expected
        utilities = [None if e["best"] is None else e["best"]["utility"] for e in expected]
        best = choose_best([result(i, u) for i, u in enumerate(utilities)])
        assert plan.best_index == (None if best is None else best.index)
        assert plan.best_tool == (None if best is None else request.tools[best.index].name)
        assert plan.feasible == (best is not None) and (best is not None or method != "mcts")
        assert plan.instances == ["one"] and plan.elapsed_s > 0
    finally:
        service.stop()


def test_two_instances_split_the_tools_and_give_the_same_plan(bus: LocalBus) -> None:
    services = [start(bus, "a"), start(bus, "b")]
    try:
        split = decode(
            bus.query(KEYS.augmentation_solve, encode(three_tool_request()), timeout_s=60)[
                0
            ].payload,
            Plan,
        )
        whole = decode(
            bus.query(
                KEYS.augmentation_solve, encode(three_tool_request(split=False)), timeout_s=60
            )[0].payload,
            Plan,
        )
        assert split.instances == ["a", "b"] and whole.instances == ["a"]
        assert {r.instance for r in split.results} == {"a", "b"}
        assert [comparable(r.result) for r in split.results] == [
            comparable(r.result) for r in whole.results
        ]
        assert (split.best_tool, split.best) == (whole.best_tool, whole.best)
    finally:
        for service in services:
            service.stop()


@pytest.mark.parametrize(
    ("payload", "reason"),
    [
        (b"not a message", "does not start with"),
        (
            encode(
                Health(
                    service="x",
                    instance="y",
                    pid=1,
                    host="h",
                    version="0",
                    uptime_s=0,
                    handled=0,
                    rejected=0,
                    answers=[],
                    publishes=[],
                )
            ),
            "expected a SolveRequest",
        ),
    ],
)
def test_bad_payload_is_answered_and_published_and_the_service_goes_on(
    bus: LocalBus, payload: bytes, reason: str
) -> None:
    service = start(bus, "one")
    try:
        replies = bus.query(KEYS.augmentation_solve, payload, timeout_s=10)
        assert len(replies) == 1 and not replies[0].ok
        report = decode(replies[0].payload, ErrorReport)
        assert reason in report.reason and report.key == KEYS.augmentation_solve
        errors = [
            decode(p, ErrorReport) for k, p in bus.published if k == KEYS.error("augmentation")
        ]
        assert errors == [report]
        health = decode(bus.query(KEYS.augmentation_health, b"", timeout_s=10)[0].payload, Health)
        assert health.rejected == 1 and health.instance == "one"
    finally:
        service.stop()


def test_impossible_geometry_names_the_problem(bus: LocalBus) -> None:
    service = start(bus, "one")
    try:
        task = load(TASKS[1])
        task["object"]["position"] = task["obstacles"][0]["position"]  # object inside the obstacle
        request = SolveRequest(
            task=task, tools=[ToolSpec(name="t", data=load(TOOLS[0]))], nsim=NSIM
        )
        reply = bus.query(KEYS.augmentation_solve, encode(request), timeout_s=10)[0]
        assert not reply.ok
        report = decode(reply.payload, ErrorReport)
        assert report.request_id == request.request_id and "obstacle" in report.reason
    finally:
        service.stop()


def rejection(bus: LocalBus, key: str, payload: bytes) -> ErrorReport:
    replies = bus.query(key, payload, timeout_s=30)
    assert len(replies) == 1 and not replies[0].ok and not replies[0].transport
    return decode(replies[0].payload, ErrorReport)


def test_a_pathological_health_payload_gets_an_error_report(bus: LocalBus) -> None:
    service = start(bus, "one")
    try:
        header = b"[" * 100_000
        payload = b"TCM1" + struct.pack("<I", len(header)) + header
        report = rejection(bus, KEYS.augmentation_health, payload)
        assert "nested too deeply" in report.reason
        health = decode(bus.query(KEYS.augmentation_health, b"", timeout_s=10)[0].payload, Health)
        assert (health.rejected, health.handled) == (1, 0)
    finally:
        service.stop()


def test_a_request_past_its_deadline_is_skipped_not_solved(bus: LocalBus) -> None:
    service = start(bus, "one")
    try:
        # expired by the time it is read: the deadline counts from its arrival
        late = three_tool_request(timeout_s=1e-9)
        report = rejection(bus, KEYS.augmentation_solve, encode(late))
        assert "request expired" in report.reason and report.request_id == late.request_id
        assert not [p for k, p in bus.published if k == KEYS.augmentation_plan]
        part = SolvePart(
            request_id="r", task=late.task, tools=late.tools[:1], indices=[0], timeout_s=1e-9
        )
        assert (
            "request expired" in rejection(bus, KEYS.augmentation_part("one"), encode(part)).reason
        )
        in_time = three_tool_request(timeout_s=60.0)
        reply = bus.query(KEYS.augmentation_solve, encode(in_time), timeout_s=60)[0]
        assert reply.ok and decode(reply.payload, Plan).request_id == in_time.request_id
    finally:
        service.stop()


def test_nsim_over_the_cap_and_fine_spacings_are_rejected(bus: LocalBus) -> None:
    service = start(bus, "one")
    try:
        big = SolveRequest.model_construct(**{**dict(three_tool_request()), "nsim": 400_000})
        assert (
            "less than or equal to 200000"
            in rejection(bus, KEYS.augmentation_solve, encode(big)).reason
        )
        for field in ("push_spacing", "grasp_spacing"):
            tool = ToolSpec(name="fine", data={**load(TOOLS[0]), field: 0.001})
            request = SolveRequest(task=load(TASKS[0]), tools=[tool], nsim=NSIM)
            reason = rejection(bus, KEYS.augmentation_solve, encode(request)).reason
            assert f"{field} 0.001 is below the minimum 0.005" in reason
    finally:
        service.stop()


def test_a_second_instance_of_a_live_name_refuses_to_start(bus: LocalBus) -> None:
    first = start(bus, "one")
    try:
        twin = AugmentationService(bus, KEYS, "one", name_free_wait_s=0.2, log=lambda _: None)
        with pytest.raises(DuplicateInstance, match="'one' is already live"):
            twin.start()
        assert bus.alive(KEYS.alive_pattern("augmentation")) == [KEYS.alive("augmentation", "one")]
    finally:
        first.stop()


def bounded(bus: LocalBus, instance: str, **bounds: Any) -> AugmentationService:
    service = AugmentationService(
        bus, KEYS, instance, bounds=RequestBounds(**bounds), log=lambda _: None
    )
    service.start()
    return service


def test_a_request_with_more_tools_than_allowed_is_refused_before_any_work(bus: LocalBus) -> None:
    service = bounded(bus, "one", max_tools=2)
    try:
        report = rejection(bus, KEYS.augmentation_solve, encode(three_tool_request()))
        assert "3 tools in one request; this instance takes at most 2" in report.reason
        part = SolvePart(
            request_id="r", task=load(TASKS[0]), tools=three_tool_request().tools, indices=[0, 1, 2]
        )
        assert "at most 2" in rejection(bus, KEYS.augmentation_part("one"), encode(part)).reason
    finally:
        service.stop()


def long_request() -> SolveRequest:
    """Several seconds of work on any machine. MCTS stops once it has closed a tool's whole
    tree (well under a second per Task 2 tool even at nsim 200,000), so it is made of many
    such tools: 15 Task 2 searches."""
    one = three_tool_request(task=1, nsim=200_000)
    tools = [ToolSpec(name=f"{t.name}-{k}", data=t.data) for k in range(5) for t in one.tools]
    return SolveRequest(task=one.task, tools=tools, nsim=200_000, seed=3)


def test_a_request_over_its_budget_is_stopped_mid_tool_and_a_small_one_goes_first(
    bus: LocalBus,
) -> None:
    budget_s = 2.0
    service = bounded(bus, "one", budget_s=budget_s)
    try:
        large = long_request()
        small = SolveRequest(task=load(TASKS[1]), tools=large.tools[:1], nsim=NSIM)
        answers: dict[str, tuple[float, Any]] = {}

        def ask(name: str, request: SolveRequest) -> None:
            replies = bus.query(KEYS.augmentation_solve, encode(request), timeout_s=60)
            answers[name] = (time.monotonic(), replies[0])

        start = time.monotonic()
        large_thread = threading.Thread(target=ask, args=("large", large))
        large_thread.start()
        time.sleep(0.5)
        ask("small", small)
        large_thread.join(timeout=60)
        small_at, small_reply = answers["small"]
        large_at, large_reply = answers["large"]
        assert small_reply.ok and small_at < large_at
        report = decode(large_reply.payload, ErrorReport)
        assert "request over budget" in report.reason and report.request_id == large.request_id
        # stopped within a slice or so of its budget (plus the small one's turns), not after
        # its tools' whole work
        assert large_at - start < budget_s + small_at - start + 2.0
        health = decode(bus.query(KEYS.augmentation_health, b"", timeout_s=10)[0].payload, Health)
        assert (health.handled, health.rejected) == (1, 1)
    finally:
        service.stop()


def test_more_requests_than_max_pending_are_refused_as_busy(bus: LocalBus) -> None:
    service = bounded(bus, "one", max_pending=1, budget_s=3.0)
    try:
        first = threading.Thread(
            target=bus.query,
            args=(KEYS.augmentation_solve, encode(long_request())),
            kwargs={"timeout_s": 30},
        )
        first.start()
        time.sleep(0.2)
        report = rejection(bus, KEYS.augmentation_solve, encode(three_tool_request()))
        assert "busy: 1 requests are already in progress" in report.reason
        first.join(timeout=30)
    finally:
        service.stop()


def test_an_instance_its_supervisor_started_does_not_ask_the_bus_for_its_name(
    bus: LocalBus,
) -> None:
    forged = bus.declare_alive(KEYS.alive("augmentation", "one"))  # someone else's token
    service = AugmentationService(bus, KEYS, "one", check_name=False, log=lambda _: None)
    service.start()
    try:
        reply = bus.query(KEYS.augmentation_solve, encode(three_tool_request()), timeout_s=60)[0]
        assert reply.ok and decode(reply.payload, Plan).coordinator == "one"
    finally:
        service.stop()
        forged.close()
