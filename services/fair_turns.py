"""Turns at a service's workers, handed out strictly in the order they were asked for.

A request takes a turn for each unit of work (one tool) and asks again for the next,
behind every request already waiting. Inside a long unit the worker calls
``Turn.share()`` now and then (the planar solver after each simulation): once the turn has
had its slice and another is waiting, it queues again behind that one and resumes where
it was. So a request that asks for a lot delays another by about one slice per turn,
instead of by all of its work.
"""

from __future__ import annotations

import threading
import time
from collections import deque
from collections.abc import Iterator
from contextlib import contextmanager

SLICE_S = 0.25


class FairTurns:
    """``workers`` turns at a time, first asked first served, each shared after ``slice_s``."""

    def __init__(self, workers: int = 1, slice_s: float = SLICE_S) -> None:
        if workers < 1:
            raise ValueError(f"workers must be >= 1, got {workers}")
        self.slice_s = slice_s
        self._free = workers
        self._waiting: deque[object] = deque()
        self._changed = threading.Condition()

    @contextmanager
    def turn(self) -> Iterator[Turn]:
        """Hold a worker for the block."""
        turn = Turn(self)
        self._acquire()
        turn.started()
        try:
            yield turn
        finally:
            turn.stopped()
            self._release()

    def waiting(self) -> int:
        """How many turns are asked for and not yet given."""
        with self._changed:
            return len(self._waiting)

    def _acquire(self) -> None:
        ticket = object()
        with self._changed:
            self._waiting.append(ticket)
            while not (self._free and self._waiting[0] is ticket):
                self._changed.wait()
            self._waiting.popleft()
            self._free -= 1
            self._changed.notify_all()  # the next in line may take another free worker

    def _release(self) -> None:
        with self._changed:
            self._free += 1
            self._changed.notify_all()


class Turn:
    """One holder's time at a worker; ``held_s`` counts only the time it held one [s]."""

    def __init__(self, turns: FairTurns) -> None:
        self._turns = turns
        self._held_before = 0.0
        self._since = 0.0  # when it last got the worker (time.monotonic() [s])
        self._slice_from = 0.0

    @property
    def held_s(self) -> float:
        return self._held_before + (time.monotonic() - self._since if self._since else 0.0)

    def share(self) -> None:
        """After a slice, let whoever waits go first; returns once this turn is back."""
        now = time.monotonic()
        if now - self._slice_from < self._turns.slice_s:
            return
        if not self._turns.waiting():
            self._slice_from = now
            return
        self.stopped()
        self._turns._release()
        self._turns._acquire()
        self.started()

    def started(self) -> None:
        self._since = self._slice_from = time.monotonic()

    def stopped(self) -> None:
        self._held_before = self.held_s
        self._since = 0.0
