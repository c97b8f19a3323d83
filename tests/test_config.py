"""Strict YAML loading and the one "did you mean" helper every unknown name goes through."""

from __future__ import annotations

from pathlib import Path

import pytest
from pydantic import BaseModel, ConfigDict

from toolcog.config import did_you_mean, load_model
from toolcog.errors import ConfigError


class _Inner(BaseModel):
    model_config = ConfigDict(extra="forbid")
    radius: float


class _File(BaseModel):
    model_config = ConfigDict(extra="forbid")
    name: str
    inner: _Inner


def test_did_you_mean_names_the_closest_or_lists_the_valid() -> None:
    assert did_you_mean("radus", ["radius", "height"]) == "; did you mean 'radius'?"
    assert did_you_mean("zzz", ["radius", "height"], "fields") == "; valid fields: radius, height"
    assert did_you_mean("zzz", []) == "; valid keys: none"


def test_load_model_names_the_file_and_the_field(tmp_path: Path) -> None:
    path = tmp_path / "f.yaml"
    path.write_text("name: a\ninner:\n  radus: 1.0\n")
    with pytest.raises(
        ConfigError, match=r"f\.yaml: unknown field 'inner\.radus'; did you mean 'radius'"
    ):
        load_model(_File, path)
    path.write_text("name: a\n")
    with pytest.raises(ConfigError, match="missing field 'inner'"):
        load_model(_File, path)
    path.write_text("name: [a\n")
    with pytest.raises(ConfigError, match="malformed YAML"):
        load_model(_File, path)
    with pytest.raises(ConfigError, match="cannot read"):
        load_model(_File, tmp_path / "none.yaml")
    path.write_text("name: a\ninner:\n  radius: 2\n")
    assert load_model(_File, path).inner.radius == 2.0
