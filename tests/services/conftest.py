"""Fixtures of the service tests: stacks on free ports, always torn down."""

from __future__ import annotations

import sys
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pytest

# the suite runs with --import-mode=importlib, which puts no test folder on sys.path
sys.path.insert(0, str(Path(__file__).resolve().parent))

from service_helpers import Stack, free_port, pid_alive, write_stack


def _stacks(tmp_path_factory: pytest.TempPathFactory) -> Iterator[Any]:
    made: list[Stack] = []

    def make(instances: int = 1, **options: Any) -> Stack:
        base = tmp_path_factory.mktemp("stack")
        config = write_stack(base / "stack.yaml", instances, **options)
        stack = Stack(base / "run", config, free_port())
        made.append(stack)
        return stack

    yield make
    for stack in made:
        stack.kill_everything()
    left = [pid for stack in made for pid in stack.seen_pids if pid_alive(pid)]
    assert not left, f"processes left behind: {left}"


@pytest.fixture
def stack_factory(tmp_path_factory: pytest.TempPathFactory) -> Iterator[Any]:
    """Makes stacks on free ports; every one is torn down, even when the test fails."""
    yield from _stacks(tmp_path_factory)


@pytest.fixture(scope="module")
def module_stack_factory(tmp_path_factory: pytest.TempPathFactory) -> Iterator[Any]:
    """Like stack_factory, for stacks shared by the tests of a module."""
    yield from _stacks(tmp_path_factory)
