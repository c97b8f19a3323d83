"""An honest reader of the vertices of a PLY file (ASCII or binary).

The header is checked against the file before anything is allocated: a vertex count above
``toolcog.limits.MAX_CLOUD_POINTS``, or one the file's size cannot hold, is refused, and so
is a body that holds fewer (or, with nothing declared after it, more) vertices than the
header says. Every failure is a ConfigError of one line; nothing is zero-filled.
"""

from __future__ import annotations

import io
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from toolcog.errors import ConfigError
from toolcog.limits import check_cloud_size

FloatArray = NDArray[np.float64]

MAX_HEADER_BYTES = 65_536
_TYPES = {
    "char": "i1", "int8": "i1", "uchar": "u1", "uint8": "u1",
    "short": "i2", "int16": "i2", "ushort": "u2", "uint16": "u2",
    "int": "i4", "int32": "i4", "uint": "u4", "uint32": "u4",
    "float": "f4", "float32": "f4", "double": "f8", "float64": "f8",
}  # fmt: skip
_FORMATS = {"ascii": "", "binary_little_endian": "<", "binary_big_endian": ">"}


@dataclass(frozen=True)
class _Element:
    name: str
    count: int
    properties: list[tuple[str, str]]  # (name, numpy type); list properties have type "list"

    def has_lists(self) -> bool:
        return any(kind == "list" for _, kind in self.properties)


@dataclass(frozen=True)
class PlyVertices:
    """points (N, 3) [file units, metres for toolcog]; normals (N, 3) or None; colours
    (N, 3) in [0, 1] or None."""

    points: FloatArray
    normals: FloatArray | None
    colours: FloatArray | None


def read_ply(path: str | Path) -> PlyVertices:
    """The vertices of a PLY file; raises ConfigError naming the file and the problem."""
    p = Path(path)
    with p.open("rb") as file:
        head = file.read(MAX_HEADER_BYTES)
    end = head.find(b"end_header")
    if not head.startswith(b"ply") or end < 0:
        raise ConfigError(f"{p}: not a point cloud file (no PLY header 'ply' … 'end_header')")
    newline = head.find(b"\n", end)
    if newline < 0:
        raise ConfigError(f"{p}: the PLY header does not end with a newline")
    fmt, elements = _parse_header(head[:end].decode("ascii", "replace"), p)
    body_start = newline + 1
    body_bytes = p.stat().st_size - body_start
    index = next((i for i, e in enumerate(elements) if e.name == "vertex"), None)
    if index is None:
        raise ConfigError(f"{p}: the PLY header declares no vertex element")
    vertex = elements[index]
    check_cloud_size(str(p), vertex.count)
    names = [name for name, _ in vertex.properties]
    if vertex.has_lists() or not {"x", "y", "z"} <= set(names):
        raise ConfigError(f"{p}: PLY vertices need scalar x, y and z properties, got {names}")
    if fmt == "ascii":
        table = _read_ascii(p, body_start, body_bytes, elements, index)
    else:
        table = _read_binary(p, _FORMATS[fmt], body_start, body_bytes, elements, index)
    return _vertices(table, dict(vertex.properties))


def _parse_header(text: str, p: Path) -> tuple[str, list[_Element]]:
    fmt = ""
    elements: list[_Element] = []
    for number, line in enumerate(text.splitlines()[1:], start=2):
        words = line.split()
        if not words or words[0] in ("comment", "obj_info"):
            continue
        if words[0] == "format" and len(words) == 3 and words[1] in _FORMATS:
            fmt = words[1]
        elif words[0] == "element" and len(words) == 3 and words[2].isdigit():
            elements.append(_Element(words[1], int(words[2]), []))
        elif words[0] == "property" and elements and _property(words) is not None:
            elements[-1].properties.append(_property(words))  # type: ignore[arg-type]
        else:
            raise ConfigError(f"{p}: PLY header line {number} is not understood: {line[:60]!r}")
    if not fmt:
        raise ConfigError(f"{p}: the PLY header has no 'format ascii|binary_… 1.0' line")
    return fmt, elements


def _property(words: list[str]) -> tuple[str, str] | None:
    if len(words) == 3 and words[1] in _TYPES:
        return words[2], _TYPES[words[1]]
    if len(words) == 5 and words[1] == "list" and words[2] in _TYPES and words[3] in _TYPES:
        return words[4], "list"
    return None


def _read_binary(
    p: Path, order: str, start: int, available: int, elements: list[_Element], index: int
) -> NDArray[np.void]:
    if any(e.has_lists() for e in elements[:index]):
        raise ConfigError(f"{p}: PLY elements with lists before the vertices are not supported")
    dtypes = [np.dtype([(n, order + t) for n, t in e.properties]) for e in elements[: index + 1]]
    offset = sum(e.count * d.itemsize for e, d in zip(elements[:index], dtypes, strict=False))
    vertex, dtype = elements[index], dtypes[index]
    needed = offset + vertex.count * dtype.itemsize
    if needed > available:
        held = max(0, available - offset) // dtype.itemsize
        raise ConfigError(
            f"{p}: the PLY header declares {vertex.count} vertices but the file holds only "
            f"{held} (truncated or lying header)"
        )
    if index == len(elements) - 1 and needed < available:
        raise ConfigError(
            f"{p}: the file holds {available - needed} bytes past the {vertex.count} vertices "
            "its PLY header declares"
        )
    return np.fromfile(p, dtype=dtype, count=vertex.count, offset=start + offset)


def _read_ascii(
    p: Path, start: int, available: int, elements: list[_Element], index: int
) -> NDArray[np.void]:
    vertex = elements[index]
    columns = len(vertex.properties)
    if vertex.count * columns * 2 > available:  # a value and its separator are 2 bytes or more
        raise ConfigError(
            f"{p}: the PLY header declares {vertex.count} vertices, more than its "
            f"{available}-byte body can hold"
        )
    skip = sum(e.count for e in elements[:index])
    values = np.zeros((0, columns))
    if vertex.count:
        with p.open("rb") as raw:
            raw.seek(start)
            text = io.TextIOWrapper(raw, encoding="ascii")
            try:
                values = np.loadtxt(
                    text, dtype=float, skiprows=skip, max_rows=vertex.count, ndmin=2, comments=None
                )
            except (ValueError, UnicodeDecodeError) as error:
                reason = " ".join(str(error).split())[:120]
                raise ConfigError(
                    f"{p}: a PLY vertex is not {columns} numbers ({reason})"
                ) from None
    if values.shape[0] != vertex.count or (vertex.count and values.shape[1] != columns):
        raise ConfigError(
            f"{p}: the PLY header declares {vertex.count} vertices of {columns} values but the "
            f"file holds {values.shape[0]} rows"
        )
    dtype = np.dtype([(n, "f8") for n, _ in vertex.properties])
    return np.rec.fromarrays(values.T.reshape(columns, -1), dtype=dtype).view(np.ndarray)


def _vertices(table: NDArray[np.void], declared: dict[str, str]) -> PlyVertices:
    """Points, normals and colours from the vertex table; ``declared`` maps each property
    to its type in the header (an integer colour is scaled by its type's maximum)."""

    def stack(fields: tuple[str, str, str]) -> FloatArray | None:
        if not set(fields) <= set(declared):
            return None
        return np.stack([np.asarray(table[f], dtype=float) for f in fields], axis=1)

    points = stack(("x", "y", "z"))
    assert points is not None  # checked in read_ply
    colours = stack(("red", "green", "blue"))
    if colours is not None and np.dtype(declared["red"]).kind == "u":
        colours = colours / float(np.iinfo(np.dtype(declared["red"])).max)
    return PlyVertices(points, stack(("nx", "ny", "nz")), colours)
