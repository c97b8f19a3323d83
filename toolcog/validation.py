"""Checks of parameter values, each failing with one ToolcogError that names the value.

Used by the ``__post_init__`` of parameter dataclasses: ``owner`` starts the message
("detection parameter", "motion"), the keyword names the field.
"""

from __future__ import annotations

import math

from toolcog.errors import ToolcogError


def require_positive(owner: str, **values: float) -> None:
    """Every value finite and > 0."""
    for name, value in values.items():
        if not (math.isfinite(value) and value > 0):
            raise ToolcogError(f"{owner} {name} must be positive, got {value}")


def require_non_negative(owner: str, **values: float) -> None:
    """Every value >= 0 (infinity allowed)."""
    for name, value in values.items():
        if not value >= 0:
            raise ToolcogError(f"{owner} {name} must be >= 0, got {value}")


def require_at_least(owner: str, minimum: int, **values: int) -> None:
    """Every value >= ``minimum``."""
    for name, value in values.items():
        if value < minimum:
            raise ToolcogError(f"{owner} {name} must be at least {minimum}, got {value}")


def require_fraction(owner: str, name: str, value: float, open_at_zero: bool = False) -> None:
    """``value`` in [0, 1], or in (0, 1] with ``open_at_zero``."""
    low_ok = value > 0 if open_at_zero else value >= 0
    if not (low_ok and value <= 1):
        interval = "(0, 1]" if open_at_zero else "[0, 1]"
        raise ToolcogError(f"{owner} {name} must be in {interval}, got {value}")
