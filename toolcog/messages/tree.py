"""Dataclasses on the wire: a JSON-able tree of a value, and the value rebuilt from its tree.

The library's results (perceived tools, plans, outcomes) are frozen dataclasses of numpy
arrays, poses and nested dataclasses. A message carries one as ``to_tree(value)`` in a
``dict`` field, and the receiver rebuilds it with ``from_tree(TheClass, tree)``, which
follows the class's type hints and says which part of the tree is wrong when one is.

Tree forms: numbers, strings, booleans and None as themselves; lists for lists and tuples;
``{"__nd__": dtype, "shape": [...], "b64": ...}`` for an array (bytes little-endian);
``{"__se3__": [16 numbers]}`` for an :class:`~toolcog.kinematics.poses.SE3` (row-major
4×4); ``{"__items__": [[key, value], ...]}`` for a dict; a dataclass as the dict of its
fields.
"""

from __future__ import annotations

import base64
import dataclasses
import math
import sys
import types
import typing
from collections.abc import Mapping, Sequence
from typing import Any, TypeVar, get_args, get_origin, get_type_hints

import numpy as np

from toolcog.kinematics.poses import SE3
from toolcog.messages.codec import MessageError

T = TypeVar("T")

_ARRAY, _POSE, _ITEMS = "__nd__", "__se3__", "__items__"
#: dtypes an array on the wire may have (the receiver never builds object arrays).
_DTYPES = frozenset({"b1", "u1", "u2", "u4", "u8", "i1", "i2", "i4", "i8", "f4", "f8"})


def to_tree(value: Any) -> Any:
    """The JSON-able tree of ``value`` (see the module docstring)."""
    if value is None or isinstance(value, bool | str):
        return value
    if isinstance(value, int | float):
        return value
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, np.ndarray):
        return _array_tree(value)
    if isinstance(value, SE3):
        return {_POSE: [float(v) for v in value.as_matrix().reshape(-1)]}
    if dataclasses.is_dataclass(value) and not isinstance(value, type):
        return {f.name: to_tree(getattr(value, f.name)) for f in dataclasses.fields(value)}
    if isinstance(value, Mapping):
        return {_ITEMS: [[to_tree(k), to_tree(v)] for k, v in value.items()]}
    if isinstance(value, list | tuple):
        return [to_tree(v) for v in value]
    raise MessageError(f"cannot put a {type(value).__name__} on the wire")


def _array_tree(array: np.ndarray) -> dict[str, Any]:
    kind = array.dtype.newbyteorder("<").str.lstrip("<|=")
    if kind not in _DTYPES:
        raise MessageError(f"cannot put an array of dtype {array.dtype} on the wire")
    data = np.ascontiguousarray(array, dtype=array.dtype.newbyteorder("<")).tobytes()
    return {_ARRAY: kind, "shape": list(array.shape), "b64": base64.b64encode(data).decode()}


def from_tree(cls: type[T] | Any, tree: Any, path: str = "value") -> T:
    """``cls`` rebuilt from ``tree``; MessageError naming the part (``path``) that is wrong."""
    return typing.cast(T, _build(cls, tree, path))


def _build(hint: Any, tree: Any, path: str) -> Any:
    origin, args = get_origin(hint), get_args(hint)
    if hint is Any:
        return tree
    if origin in (typing.Union, types.UnionType):
        return _union(args, tree, path)
    if origin is typing.Literal:
        if tree not in args:
            raise MessageError(f"{path}: {tree!r} is not one of {list(args)}")
        return tree
    if hint is type(None):
        if tree is not None:
            raise MessageError(f"{path}: expected null")
        return None
    if hint is SE3:
        return _pose(tree, path)
    if hint is np.ndarray or origin is np.ndarray:
        return _array(tree, path)
    if dataclasses.is_dataclass(hint) and isinstance(hint, type):
        return _dataclass(hint, tree, path)
    if origin in (tuple, list, Sequence) or hint in (tuple, list):
        return _sequence(hint, origin, args, tree, path)
    if origin in (dict, Mapping) or hint is dict:
        return _mapping(args, tree, path)
    if hint in (bool, int, float, str):
        return _scalar(hint, tree, path)
    raise MessageError(f"{path}: no wire form for {hint!r}")


def _union(args: tuple[Any, ...], tree: Any, path: str) -> Any:
    if tree is None and type(None) in args:
        return None
    errors = []
    for option in (a for a in args if a is not type(None)):
        try:
            return _build(option, tree, path)
        except MessageError as error:
            errors.append(str(error))
    raise MessageError(errors[0] if len(errors) == 1 else f"{path}: matches none of {errors}")


def _scalar(hint: type, tree: Any, path: str) -> Any:
    if hint is float and isinstance(tree, int | float) and not isinstance(tree, bool):
        return float(tree)
    if hint is int and isinstance(tree, int) and not isinstance(tree, bool):
        return tree
    if isinstance(tree, hint) and (hint is bool or not isinstance(tree, bool)):
        return tree
    raise MessageError(f"{path}: expected {hint.__name__}, got {type(tree).__name__}")


def _array(tree: Any, path: str) -> np.ndarray:
    if not isinstance(tree, dict) or set(tree) != {_ARRAY, "shape", "b64"}:
        raise MessageError(f"{path}: expected an array")
    kind, shape = tree[_ARRAY], tree["shape"]
    if kind not in _DTYPES:
        raise MessageError(f"{path}: array dtype {kind!r} is not allowed")
    if not (isinstance(shape, list) and all(isinstance(n, int) and n >= 0 for n in shape)):
        raise MessageError(f"{path}: bad array shape {shape!r}")
    try:
        data = base64.b64decode(tree["b64"], validate=True)
    except (ValueError, TypeError) as error:
        raise MessageError(f"{path}: array data is not base64") from error
    dtype = np.dtype("<" + kind) if kind[0] != "b" else np.dtype(bool)
    if len(data) != math.prod(shape) * dtype.itemsize:
        raise MessageError(f"{path}: {len(data)} bytes do not make a {kind} array of {shape}")
    array = np.frombuffer(data, dtype=dtype).reshape(shape).astype(dtype.newbyteorder("="))
    if array.dtype.kind == "f" and not np.all(np.isfinite(array)):
        raise MessageError(f"{path}: array has NaN or infinite values")
    return array


def _pose(tree: Any, path: str) -> SE3:
    if not isinstance(tree, dict) or set(tree) != {_POSE}:
        raise MessageError(f"{path}: expected a pose")
    values = tree[_POSE]
    if not (isinstance(values, list) and len(values) == 16):
        raise MessageError(f"{path}: a pose has 16 numbers")
    try:
        return SE3.from_matrix(np.asarray(values, dtype=float).reshape(4, 4))
    except (ValueError, TypeError) as error:
        raise MessageError(f"{path}: {error}") from error


def _dataclass(cls: type, tree: Any, path: str) -> Any:
    if not isinstance(tree, dict):
        raise MessageError(f"{path}: expected an object of {cls.__name__}")
    hints = get_type_hints(cls, vars(sys.modules[cls.__module__]))
    fields = {f.name: f for f in dataclasses.fields(cls)}
    unknown = sorted(set(tree) - set(fields))
    if unknown:
        raise MessageError(f"{path}: {cls.__name__} has no field(s) {unknown}")
    values = {}
    for name, f in fields.items():
        if name in tree:
            values[name] = _build(hints[name], tree[name], f"{path}.{name}")
        elif f.default is dataclasses.MISSING and f.default_factory is dataclasses.MISSING:
            raise MessageError(f"{path}: {cls.__name__} needs field {name!r}")
    try:
        return cls(**values)
    except (ValueError, TypeError) as error:
        raise MessageError(f"{path}: {error}") from error


def _sequence(hint: Any, origin: Any, args: tuple[Any, ...], tree: Any, path: str) -> Any:
    if not isinstance(tree, list):
        raise MessageError(f"{path}: expected a list")
    if origin is tuple and args and args[-1] is not Ellipsis:
        if len(args) != len(tree):
            raise MessageError(f"{path}: expected {len(args)} items, got {len(tree)}")
        return tuple(
            _build(a, v, f"{path}[{i}]") for i, (a, v) in enumerate(zip(args, tree, strict=True))
        )
    item = args[0] if args else Any
    built = [_build(item, v, f"{path}[{i}]") for i, v in enumerate(tree)]
    return tuple(built) if origin is tuple or hint is tuple else built


def _mapping(args: tuple[Any, ...], tree: Any, path: str) -> dict[Any, Any]:
    if not isinstance(tree, dict) or set(tree) != {_ITEMS} or not isinstance(tree[_ITEMS], list):
        raise MessageError(f"{path}: expected a mapping")
    key_hint, value_hint = args if args else (Any, Any)
    out = {}
    for i, pair in enumerate(tree[_ITEMS]):
        if not (isinstance(pair, list) and len(pair) == 2):
            raise MessageError(f"{path}[{i}]: a mapping item is a [key, value] pair")
        key = _build(key_hint, pair[0], f"{path}[{i}].key")
        out[key] = _build(value_hint, pair[1], f"{path}[{pair[0]!r}]")
    return out
