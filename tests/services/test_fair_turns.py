"""Turns at the workers: first asked first served, and a long turn shared after its slice."""

from __future__ import annotations

import threading
import time

import pytest

from toolcog_services.fair_turns import FairTurns


def wait_until(predicate, timeout: float = 5.0) -> None:  # type: ignore[no-untyped-def]
    deadline = time.monotonic() + timeout
    while not predicate():
        assert time.monotonic() < deadline, "condition not reached"
        time.sleep(0.002)


def test_turns_are_given_in_the_order_asked() -> None:
    turns = FairTurns(workers=1)
    order: list[int] = []
    threads = []
    with turns.turn():
        for i in range(5):
            thread = threading.Thread(target=lambda i=i: _take(turns, order, i))
            thread.start()
            threads.append(thread)
            wait_until(lambda i=i: turns.waiting() == i + 1)
    for thread in threads:
        thread.join(timeout=5)
    assert order == [0, 1, 2, 3, 4]


def _take(turns: FairTurns, order: list[int], i: int) -> None:
    with turns.turn():
        order.append(i)


def test_a_long_turn_lets_a_waiter_go_after_its_slice_and_counts_only_its_own_time() -> None:
    turns = FairTurns(workers=1, slice_s=0.05)
    events: list[str] = []
    started = threading.Event()

    def long_work() -> None:
        with turns.turn() as turn:
            started.set()
            end = time.monotonic() + 0.4
            while time.monotonic() < end:
                turn.share()
                time.sleep(0.001)
            events.append("long done")
            held.append(turn.held_s)

    def short_work() -> None:
        with turns.turn():
            time.sleep(0.2)  # the long one may not run meanwhile
            events.append("short done")

    held: list[float] = []
    long_thread = threading.Thread(target=long_work)
    long_thread.start()
    started.wait(5)
    short = threading.Thread(target=short_work)
    short.start()
    short.join(timeout=5)
    long_thread.join(timeout=5)
    assert events == ["short done", "long done"]
    # 0.4 s of its own wall clock, of which about 0.2 s were the short turn's
    assert held[0] == pytest.approx(0.2, abs=0.1)


def test_without_a_waiter_a_turn_is_not_interrupted() -> None:
    turns = FairTurns(workers=1, slice_s=0.0)
    with turns.turn() as turn:
        for _ in range(100):
            turn.share()
        assert turns.waiting() == 0 and turn.held_s > 0


def test_two_workers_serve_two_turns_at_once() -> None:
    turns = FairTurns(workers=2)
    inside = threading.Barrier(2, timeout=5)

    def work() -> None:
        with turns.turn():
            inside.wait()  # both must be inside together, or this times out

    threads = [threading.Thread(target=work) for _ in range(2)]
    for thread in threads:
        thread.start()
    for thread in threads:
        thread.join(timeout=10)
    assert not inside.broken
    with pytest.raises(ValueError, match="workers"):
        FairTurns(workers=0)
