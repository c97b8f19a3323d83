"""Key expressions: one root per namespace, valid chunks only."""

from __future__ import annotations

import pytest

from toolcog.errors import ConfigError
from toolcog.messages import Keys


def test_keys_live_under_the_namespace_root() -> None:
    keys = Keys("lab")
    assert keys.augmentation_solve == "toolcog/lab/augmentation/solve"
    assert keys.augmentation_plan == "toolcog/lab/augmentation/plan"
    assert keys.augmentation_part("a-1") == "toolcog/lab/augmentation/part/a-1"
    assert keys.error("augmentation") == "toolcog/lab/error/augmentation"
    assert keys.alive("augmentation", "a-1") == "toolcog/lab/alive/augmentation/a-1"


def test_alive_keys_parse_back() -> None:
    keys = Keys()
    assert keys.parse_alive(keys.alive("sim", "x")) == ("sim", "x")
    assert keys.parse_alive("toolcog/other/alive/sim/x") is None
    assert keys.alive_pattern("sim") == "toolcog/default/alive/sim/*"


@pytest.mark.parametrize("namespace", ["", "a/b", "*", "a**", "$x", "has space"])
def test_namespaces_that_are_not_one_chunk_are_refused(namespace: str) -> None:
    with pytest.raises(ConfigError, match="namespace"):
        Keys(namespace)


def test_instance_with_a_wildcard_is_refused() -> None:
    with pytest.raises(ConfigError, match="instance"):
        Keys().alive("augmentation", "*")
