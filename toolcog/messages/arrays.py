"""Arrays on the wire: raw little-endian buffers with dtype and shape beside them.

An array travels as ``{"dtype": "<f4", "shape": [480, 640], "offset": 0, "nbytes": 1228800}``
in the message header plus its bytes in the data section. Object, string and void dtypes
are refused: only booleans, integers and floats travel.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from toolcog.errors import ToolcogError

ALLOWED_KINDS = frozenset("biuf")  # bool, signed int, unsigned int, float
MAX_NDIM = 8


class ArrayCodecError(ToolcogError):
    """An array cannot be encoded, or its wire description does not match its bytes."""


@dataclass(frozen=True)
class ArraySpec:
    """What an array field must look like: a dtype and a shape, ``None`` for any length.

    ``shape=None`` accepts any number of dimensions.
    """

    dtype: str
    shape: tuple[int | None, ...] | None = None

    def check(self, name: str, array: np.ndarray) -> None:
        """Raise ArrayCodecError naming ``name`` if ``array`` does not fit this spec."""
        want = np.dtype(self.dtype)
        if array.dtype.newbyteorder("=") != want.newbyteorder("="):
            raise ArrayCodecError(f"array {name!r}: dtype {array.dtype.str} is not {want.str}")
        if self.shape is None:
            return
        if array.ndim != len(self.shape) or any(
            w is not None and w != got for w, got in zip(self.shape, array.shape, strict=True)
        ):
            want_shape = tuple("*" if w is None else w for w in self.shape)
            raise ArrayCodecError(f"array {name!r}: shape {array.shape} is not {want_shape}")


def travels(dtype: np.dtype) -> bool:
    """Whether arrays of ``dtype`` may be on the wire: plain bool, integer or float."""
    return dtype.kind in ALLOWED_KINDS and dtype.fields is None and dtype.subdtype is None


def wire_dtype(array: np.ndarray) -> np.dtype:
    """The little-endian dtype ``array`` travels as; refuses what cannot travel."""
    dtype = array.dtype
    if not travels(dtype):
        raise ArrayCodecError(
            f"dtype {dtype!s} cannot travel: only bool, integer and float arrays are allowed"
        )
    return dtype.newbyteorder("<") if dtype.byteorder not in ("<", "|") else dtype


def to_wire(array: np.ndarray, offset: int) -> tuple[dict[str, Any], bytes]:
    """The header entry and raw little-endian bytes of ``array``, placed at ``offset``."""
    if not isinstance(array, np.ndarray):
        raise ArrayCodecError(f"expected a numpy array, got {type(array).__name__}")
    if array.ndim > MAX_NDIM:
        raise ArrayCodecError(f"array has {array.ndim} dimensions, at most {MAX_NDIM} travel")
    dtype = wire_dtype(array)
    data = np.ascontiguousarray(array, dtype=dtype).tobytes()
    header = {"dtype": dtype.str, "shape": list(array.shape), "offset": offset, "nbytes": len(data)}
    return header, data


def from_wire(name: str, header: Any, data: memoryview) -> np.ndarray:
    """The array ``header`` describes inside ``data`` (read-only, no copy); checks every field."""
    if not isinstance(header, dict) or set(header) != {"dtype", "shape", "offset", "nbytes"}:
        raise ArrayCodecError(
            f"array {name!r}: header must have exactly dtype, shape, offset, nbytes"
        )
    dtype_str, shape, offset, nbytes = (
        header["dtype"],
        header["shape"],
        header["offset"],
        header["nbytes"],
    )
    if not isinstance(dtype_str, str):
        raise ArrayCodecError(f"array {name!r}: dtype must be a string")
    try:
        dtype = np.dtype(dtype_str)
    except TypeError as error:
        raise ArrayCodecError(f"array {name!r}: unknown dtype {dtype_str!r}") from error
    if not travels(dtype):
        raise ArrayCodecError(f"array {name!r}: dtype {dtype_str!r} is not allowed on the wire")
    if dtype.byteorder == ">":
        raise ArrayCodecError(f"array {name!r}: dtype {dtype_str!r} is big-endian, not little")
    if (
        not isinstance(shape, list)
        or len(shape) > MAX_NDIM
        or not all(isinstance(n, int) and not isinstance(n, bool) and n >= 0 for n in shape)
    ):
        raise ArrayCodecError(
            f"array {name!r}: shape must be a list of at most {MAX_NDIM} integers >= 0"
        )
    for value, field in ((offset, "offset"), (nbytes, "nbytes")):
        if not isinstance(value, int) or isinstance(value, bool) or value < 0:
            raise ArrayCodecError(f"array {name!r}: {field} must be an integer >= 0")
    expected = math.prod(shape) * dtype.itemsize
    if nbytes != expected:
        raise ArrayCodecError(
            f"array {name!r}: {nbytes} bytes do not hold shape {tuple(shape)} of {dtype.str} "
            f"({expected} bytes)"
        )
    if offset + nbytes > len(data):
        raise ArrayCodecError(
            f"array {name!r}: bytes {offset}..{offset + nbytes} lie past the end of the data "
            f"({len(data)} bytes)"
        )
    array = np.frombuffer(data, dtype=dtype, count=math.prod(shape), offset=offset)
    return array.reshape(shape)
