"""toolcog.config: numbers must be numbers, files must be UTF-8, values finite and bounded."""

from __future__ import annotations

from pathlib import Path

import pytest
from pydantic import BaseModel, ConfigDict, Field, FiniteFloat

from toolcog.config import load_model, parse_model
from toolcog.errors import ConfigError


class _Circle(BaseModel):
    model_config = ConfigDict(extra="forbid")
    position: tuple[FiniteFloat, FiniteFloat]
    radius: FiniteFloat = Field(gt=0)
    count: int = 1
    names: tuple[str, ...] = ()


def test_arrays_fill_tuples_and_integers_fill_floats() -> None:
    circle = parse_model(_Circle, {"position": [0, 1], "radius": 1, "names": ["a"]}, "c")
    assert circle.position == (0.0, 1.0) and circle.radius == 1.0 and circle.names == ("a",)


@pytest.mark.parametrize(
    ("value", "message"),
    [
        (True, "valid number"),
        ("0.04", "valid number"),
        (None, "valid number"),
        (1e308, "magnitude at most"),
        (float("inf"), "not a finite number"),
        (float("nan"), "not a finite number"),
    ],
)
def test_a_number_that_is_not_a_finite_bounded_number_is_refused(value, message) -> None:
    with pytest.raises(ConfigError, match=message):
        parse_model(_Circle, {"position": [0, 0], "radius": value}, "c")


def test_an_integer_field_refuses_floats_and_booleans() -> None:
    for value in (2.0, True, "2", 10**40):
        with pytest.raises(ConfigError, match="count"):
            parse_model(_Circle, {"position": [0, 0], "radius": 1, "count": value}, "c")


def test_files_that_are_not_utf8_text_or_hold_dates_are_refused(tmp_path: Path) -> None:
    path = tmp_path / "c.yaml"
    for raw, message in (
        ("radius: 1 # caf\xe9\n".encode("latin-1"), "not UTF-8 text .byte 0xe9 at offset 15"),
        (b"position: [0, 0]\nradius: 2026-01-01\n", "a date value is not allowed"),
    ):
        path.write_bytes(raw)
        with pytest.raises(ConfigError, match=message):
            load_model(_Circle, path)


def test_an_alias_bomb_is_refused_by_its_size() -> None:
    data: list[object] = [1.0]
    for _ in range(25):  # 2**25 leaves, shared: small in memory, huge when walked
        data = [data, data]
    with pytest.raises(ConfigError, match="more than 1000000 values"):
        parse_model(_Circle, {"position": [0, 0], "radius": 1, "names": data}, "bomb")
