"""Strict loading of YAML files into typed (pydantic) models.

An unknown key is an error that names the closest valid key; a missing or malformed field
is an error naming the file and the field path. Every failure raises ``ConfigError``.

Files are read honestly: a file must be UTF-8 text of bounded size, and numbers must be
numbers (strict validation: ``radius: true`` or ``radius: "0.04"`` is refused, not turned
into 1.0 or 0.04), finite and no larger than ``toolcog.limits.MAX_MAGNITUDE``.
"""

from __future__ import annotations

import difflib
import json
import math
from collections.abc import Iterable
from pathlib import Path
from typing import Any, TypeVar

import yaml
from pydantic import BaseModel, ValidationError

from toolcog.errors import ConfigError
from toolcog.limits import MAX_MAGNITUDE, MAX_YAML_BYTES

#: values in one file (a YAML alias bomb expands to far more when walked)
MAX_NODES = 1_000_000

ModelT = TypeVar("ModelT", bound=BaseModel)


def did_you_mean(name: str, valid: Iterable[str], what: str = "keys") -> str:
    """The end of an "unknown ``name``" message: "; did you mean 'x'?" with the closest of
    ``valid``, or "; valid <what>: a, b, ..." when none is close."""
    options = list(valid)
    close = difflib.get_close_matches(name, options, n=1)
    if close:
        return f"; did you mean '{close[0]}'?"
    return f"; valid {what}: {', '.join(options) or 'none'}"


def read_mapping(path: str | Path) -> dict[str, Any]:
    """Parse a YAML file that must hold a mapping at the top level."""
    data = read_yaml(path)
    if not isinstance(data, dict):
        raise ConfigError(f"{path}: expected a mapping at the top level, got {type(data).__name__}")
    return data


def read_yaml(path: str | Path) -> Any:
    """Parse a YAML file; raises ConfigError for a missing file or bad syntax."""
    path = Path(path)
    try:
        size = path.stat().st_size
        if size > MAX_YAML_BYTES:
            raise ConfigError(f"{path}: {size} bytes, above the maximum {MAX_YAML_BYTES} of a file")
        raw = path.read_bytes()
    except FileNotFoundError:
        raise ConfigError(f"{path}: cannot read (no such file)") from None
    except OSError as error:
        raise ConfigError(f"{path}: cannot read ({error.strerror})") from None
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError as error:
        raise ConfigError(
            f"{path}: not UTF-8 text (byte 0x{raw[error.start]:02x} at offset {error.start})"
        ) from None
    try:
        return yaml.safe_load(text)
    except yaml.YAMLError as error:
        raise ConfigError(f"{path}: malformed YAML ({_first_line(str(error))})") from None
    except RecursionError:
        raise ConfigError(f"{path}: YAML nested too deeply") from None


def parse_model(model: type[ModelT], data: Any, source: str) -> ModelT:
    """Validate ``data`` (a mapping) into ``model``; ``source`` names it in messages."""
    if not isinstance(data, dict):
        raise ConfigError(
            f"{source}: expected a mapping at the top level, got {type(data).__name__}"
        )
    check_values(data, source)
    try:
        # JSON mode with strict=True: arrays may fill tuples and ints floats, but a string or
        # a boolean is never a number
        return model.model_validate_json(json.dumps(data), strict=True)
    except ValidationError as error:
        raise ConfigError(f"{source}: {_describe(model, error)}") from None


def check_values(data: Any, source: str) -> None:
    """Refuse what no toolcog file holds: non-finite or huge numbers, values that are not
    plain YAML scalars (dates, binary), non-text keys and more than MAX_NODES values."""
    stack: list[tuple[Any, str]] = [(data, "")]
    nodes = 0
    while stack:
        value, where = stack.pop()
        nodes += 1
        if nodes > MAX_NODES:
            raise ConfigError(f"{source}: more than {MAX_NODES} values")
        field = f"field '{where}'" if where else "the top level"
        if isinstance(value, dict):
            for key, item in value.items():
                if isinstance(key, bool) or not isinstance(key, str | int):
                    raise ConfigError(f"{source}: {field} has a key {key!r} that is not text")
                stack.append((item, f"{where}.{key}" if where else str(key)))
        elif isinstance(value, list | tuple):
            stack.extend(
                (item, f"{where}.{i}" if where else str(i)) for i, item in enumerate(value)
            )
        elif isinstance(value, float):
            if not math.isfinite(value) or abs(value) > MAX_MAGNITUDE:
                raise ConfigError(
                    f"{source}: {field}: {value} is not a finite number of magnitude at most "
                    f"{MAX_MAGNITUDE:g}"
                )
        elif isinstance(value, int) and not isinstance(value, bool) and abs(value) > 2**63:
            raise ConfigError(f"{source}: {field}: {value} is above the maximum 2**63")
        elif not (value is None or isinstance(value, str | int)):
            raise ConfigError(
                f"{source}: {field}: a {type(value).__name__} value is not allowed here "
                "(quote it to make it text)"
            )


def load_model(model: type[ModelT], path: str | Path) -> ModelT:
    """Read a YAML file and validate it into ``model``."""
    return parse_model(model, read_yaml(path), str(path))


def _describe(model: type[BaseModel], error: ValidationError) -> str:
    errors = error.errors()
    # An unknown key explains a "missing" one when it is a misspelling, so report it first.
    first = next((e for e in errors if e["type"] == "extra_forbidden"), errors[0])
    location = ".".join(str(part) for part in first["loc"]) or "(top level)"
    if first["type"] == "extra_forbidden":
        valid = _valid_keys(model, first["loc"][:-1])
        return f"unknown field '{location}'{did_you_mean(str(first['loc'][-1]), valid)}"
    if first["type"] == "missing":
        return f"missing field '{location}'"
    return f"field '{location}': {first['msg']}"


def _valid_keys(model: type[BaseModel], loc: tuple[Any, ...]) -> list[str]:
    """Field names of the (nested) model at ``loc``, the parent of an unknown key."""
    current: Any = model
    for part in loc:
        current = _strip_optional(current)
        if _is_model(current):
            field = current.model_fields.get(str(part))
            if field is None:
                return []
            current = field.annotation
        else:  # a list index or a dict key: step into the element type
            args = getattr(current, "__args__", ())
            current = args[-1] if args else None
    current = _strip_optional(current)
    return sorted(current.model_fields) if _is_model(current) else []


def _is_model(annotation: Any) -> bool:
    return isinstance(annotation, type) and issubclass(annotation, BaseModel)


def _strip_optional(annotation: Any) -> Any:
    """``X | None`` -> ``X``; anything else unchanged."""
    args = getattr(annotation, "__args__", ())
    if type(None) in args:
        rest = [a for a in args if a is not type(None)]
        return rest[0] if len(rest) == 1 else annotation
    return annotation


def _first_line(text: str) -> str:
    return " ".join(text.split())[:200]
