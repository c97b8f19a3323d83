"""Envelope of every toolcog message: a JSON header plus a raw data section for arrays.

Layout (all integers little-endian)::

    b"TCM1" | u32 header length | header (UTF-8 JSON) | data section (array bytes)

The header is ``{"type": name, "version": n, "body": {...}, "arrays": {field: entry}}``.
Decoding checks everything (magic, lengths, JSON, type, version, body schema, every array
against its spec, no stray bytes) before it builds the message, so a bad payload is
rejected whole with a reason and never half-read.
"""

from __future__ import annotations

import json
import math
import struct
from typing import Any, ClassVar, TypeVar

import numpy as np
import pydantic
from pydantic import BaseModel, ConfigDict, model_validator

from toolcog.errors import ToolcogError
from toolcog.messages.arrays import ArrayCodecError, ArraySpec, from_wire, to_wire

MAGIC = b"TCM1"
_PREFIX = struct.Struct("<4sI")
MAX_HEADER_BYTES = 16 * 1024 * 1024


class MessageError(ToolcogError):
    """A payload is not a valid message of the expected kind; the text says why."""


class Message(BaseModel):
    """Base of every message: frozen, strict about unknown fields, versioned.

    Subclasses set ``MESSAGE_TYPE`` and ``MESSAGE_VERSION``, and list their numpy fields
    in ``ARRAY_FIELDS`` with the dtype and shape each must have.
    """

    model_config = ConfigDict(frozen=True, extra="forbid", arbitrary_types_allowed=True)

    MESSAGE_TYPE: ClassVar[str] = ""
    MESSAGE_VERSION: ClassVar[int] = 0
    ARRAY_FIELDS: ClassVar[dict[str, ArraySpec]] = {}
    # Older versions this class still reads: version -> the fields added since, which such
    # a payload must not hold (they take their defaults).
    READS_OLDER: ClassVar[dict[int, frozenset[str]]] = {}

    @model_validator(mode="after")
    def _check_arrays(self) -> Message:
        for name, spec in self.ARRAY_FIELDS.items():
            value = getattr(self, name)
            if not isinstance(value, np.ndarray):
                raise ValueError(f"array {name!r} must be a numpy array")
            try:
                spec.check(name, value)
            except ArrayCodecError as error:
                raise ValueError(str(error)) from error
        return self


_REGISTRY: dict[str, dict[int, type[Message]]] = {}

M = TypeVar("M", bound=Message)


def register(cls: type[M]) -> type[M]:
    """Class decorator: make ``cls`` decodable by its type name and version."""
    if not cls.MESSAGE_TYPE or cls.MESSAGE_VERSION < 1:
        raise TypeError(f"{cls.__name__} needs MESSAGE_TYPE and MESSAGE_VERSION >= 1")
    versions = _REGISTRY.setdefault(cls.MESSAGE_TYPE, {})
    if cls.MESSAGE_VERSION in versions:
        raise TypeError(f"{cls.MESSAGE_TYPE} v{cls.MESSAGE_VERSION} is registered twice")
    versions[cls.MESSAGE_VERSION] = cls
    for older in cls.READS_OLDER:
        if older >= cls.MESSAGE_VERSION or older in versions:
            raise TypeError(f"{cls.MESSAGE_TYPE} v{older} cannot be read by v{cls.MESSAGE_VERSION}")
        versions[older] = cls
    return cls


def encode(message: Message) -> bytes:
    """The wire bytes of ``message``."""
    body = message.model_dump(mode="python", exclude=set(message.ARRAY_FIELDS))
    arrays: dict[str, Any] = {}
    chunks: list[bytes] = []
    offset = 0
    for name in message.ARRAY_FIELDS:
        entry, data = to_wire(getattr(message, name), offset)
        arrays[name] = entry
        chunks.append(data)
        offset += len(data)
    header = {
        "type": message.MESSAGE_TYPE,
        "version": message.MESSAGE_VERSION,
        "body": body,
        "arrays": arrays,
    }
    try:
        text = json.dumps(
            header, allow_nan=False, separators=(",", ":"), default=_json_value
        ).encode()
    except (TypeError, ValueError) as error:
        raise MessageError(
            f"{message.MESSAGE_TYPE} cannot be encoded: {error} (NaN and inf cannot travel)"
        ) from error
    return b"".join([_PREFIX.pack(MAGIC, len(text)), text, *chunks])


def _json_value(value: Any) -> Any:
    """JSON form of the few non-JSON values a body may hold (numpy scalars)."""
    if isinstance(value, np.generic):
        return value.item()
    raise TypeError(f"{type(value).__name__} cannot travel in a message body")


def _reject_constant(name: str) -> Any:
    raise MessageError(f"header holds {name}: non-finite numbers are not allowed")


def _finite_float(text: str) -> float:
    value = float(text)
    if not math.isfinite(value):  # e.g. 1e400, which JSON reads as inf
        raise MessageError(f"header holds {text}, out of range: non-finite numbers are not allowed")
    return value


def _read_header(payload: bytes | bytearray | memoryview) -> tuple[dict[str, Any], memoryview]:
    view = memoryview(payload).cast("B")
    if len(view) < _PREFIX.size:
        raise MessageError(f"payload of {len(view)} bytes is too short to be a message")
    magic, length = _PREFIX.unpack_from(view)
    if magic != MAGIC:
        raise MessageError(f"payload does not start with {MAGIC!r} (got {bytes(magic)!r})")
    if length > MAX_HEADER_BYTES or _PREFIX.size + length > len(view):
        raise MessageError(f"header length {length} does not fit in a payload of {len(view)} bytes")
    raw = bytes(view[_PREFIX.size : _PREFIX.size + length])
    try:
        header = json.loads(
            raw.decode("utf-8"), parse_constant=_reject_constant, parse_float=_finite_float
        )
    except (UnicodeDecodeError, json.JSONDecodeError) as error:
        raise MessageError(f"header is not UTF-8 JSON: {error}") from error
    except RecursionError as error:
        raise MessageError("header JSON is nested too deeply") from error
    except ValueError as error:  # e.g. an integer of more digits than Python converts
        raise MessageError(f"header JSON holds an unreadable value: {error}") from error
    if not isinstance(header, dict) or set(header) != {"type", "version", "body", "arrays"}:
        raise MessageError("header must be an object with exactly type, version, body, arrays")
    if not isinstance(header["body"], dict) or not isinstance(header["arrays"], dict):
        raise MessageError("header body and arrays must be objects")
    return header, view[_PREFIX.size + length :]


def peek_type(payload: bytes | bytearray | memoryview) -> tuple[str, int]:
    """``(type, version)`` of a payload, without validating its body."""
    header, _ = _read_header(payload)
    return str(header["type"]), int(header["version"]) if isinstance(header["version"], int) else -1


def decode(payload: bytes | bytearray | memoryview, *expected: type[M]) -> M:
    """The message in ``payload``; it must be one of ``expected`` (any registered if none).

    Raises MessageError with the reason: wrong magic, bad JSON, unexpected type, unknown
    version, schema violation, array bytes that do not match their dtype and shape, or
    stray bytes after the last array.
    """
    header, data = _read_header(payload)
    kind, version = header["type"], header["version"]
    if not isinstance(kind, str) or not isinstance(version, int) or isinstance(version, bool):
        raise MessageError("header type must be a string and version an integer")
    allowed = {cls.MESSAGE_TYPE for cls in expected}
    if expected and kind not in allowed:
        raise MessageError(f"expected a {' or '.join(sorted(allowed))} message, got {kind!r}")
    versions = _REGISTRY.get(kind)
    if versions is None:
        raise MessageError(f"unknown message type {kind!r}")
    cls = versions.get(version)
    if cls is None or (expected and cls not in expected):
        known = sorted(v for v, c in versions.items() if not expected or c in expected)
        raise MessageError(f"{kind} version {version} is not supported (this build reads {known})")
    if version != cls.MESSAGE_VERSION:
        added = sorted(cls.READS_OLDER[version] & set(header["body"]))
        if added:
            raise MessageError(f"{kind} version {version} has no field {', '.join(added)}")
    arrays_header = header["arrays"]
    if set(arrays_header) != set(cls.ARRAY_FIELDS):
        raise MessageError(
            f"{kind}: arrays {sorted(arrays_header)} do not match the expected "
            f"{sorted(cls.ARRAY_FIELDS)}"
        )
    fields: dict[str, Any] = dict(header["body"])
    offset = 0
    try:
        for name in cls.ARRAY_FIELDS:
            entry = arrays_header[name]
            if isinstance(entry, dict) and entry.get("offset") != offset:
                raise ArrayCodecError(
                    f"array {name!r}: offset {entry.get('offset')} is not {offset}: arrays lie "
                    "back to back in field order"
                )
            fields[name] = from_wire(name, entry, data)
            offset += entry["nbytes"]
    except ArrayCodecError as error:
        raise MessageError(f"{kind}: {error}") from error
    if offset != len(data):
        raise MessageError(
            f"{kind}: data section has {len(data)} bytes but the arrays describe {offset}"
        )
    try:
        return cls.model_validate(fields)  # type: ignore[return-value]
    except pydantic.ValidationError as error:
        raise MessageError(f"{kind} v{version}: {describe_errors(error)}") from error


def describe_errors(error: pydantic.ValidationError) -> str:
    """One line per problem: ``field.path: message``."""
    parts = []
    for item in error.errors():
        where = ".".join(str(p) for p in item["loc"]) or "message"
        parts.append(f"{where}: {item['msg']}")
    return "; ".join(parts)
