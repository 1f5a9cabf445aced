"""Typed messages between agents, with one binary encoding and an exact byte size.

A message type is a frozen dataclass deriving from `Message`, registered with `@message(id)`.
Its fields after the header (`sender`, `stamp`) are `float`, `int`, `bool` or NumPy arrays of
float64 whose shape is declared in the field's metadata (`array(3)`, `array(None, 3)`: a
leading dimension that varies from message to message).

The encoding is fixed-layout little-endian, the kind a real middleware carries as an opaque
payload (a Zenoh sample, a ROS 2 `uint8[]`):

    header   u8 type id | u8 layout version | u16 sender | u32 stamp        8 bytes
    float    f8                                                             8 bytes
    int      i8                                                             8 bytes
    bool     u8                                                             1 byte
    array    [u16 leading length, if it varies] f8 values, row-major

`nbytes` is the length of `encode()` computed from the shapes alone, so counting the traffic
of a run costs nothing; a test checks that the two agree for every registered type.
"""

from __future__ import annotations

import struct
from dataclasses import dataclass, field, fields
from typing import Any, ClassVar

import numpy as np

__all__ = ["Message", "array", "decode", "message", "MESSAGE_TYPES"]

_HEADER = struct.Struct("<BBHI")
_LAYOUT_VERSION = 1
_SCALARS = {"float": struct.Struct("<d"), "int": struct.Struct("<q"), "bool": struct.Struct("<B")}
_LENGTH = struct.Struct("<H")

MESSAGE_TYPES: dict[int, type[Message]] = {}


def array(*shape: int | None) -> Any:
    """A float64 array field of this shape; `None` first means a varying leading length."""
    if any(s is None for s in shape[1:]):
        raise ValueError("only the leading dimension of a message array may vary")
    return field(metadata={"shape": shape})


@dataclass(frozen=True, eq=False)
class Message:
    """Base of every message: who sent it and at which control step (`stamp`)."""

    TYPE_ID: ClassVar[int]
    _LAYOUT: ClassVar[tuple[tuple[str, str, tuple[int | None, ...]], ...]]
    # The size of a type whose every field has a fixed size (None when an array varies).
    _FIXED_NBYTES: ClassVar[int | None] = None

    sender: int
    stamp: int

    @property
    def nbytes(self) -> int:
        """Size of `encode()`, bytes, from the layout alone (counted per message sent, so a
        fixed-size type's is computed once, at registration)."""
        if self._FIXED_NBYTES is not None:
            return self._FIXED_NBYTES
        n = _HEADER.size
        for name, kind, shape in self._layout():
            if kind == "array":
                a = getattr(self, name)
                n += 8 * a.size + (_LENGTH.size if shape[0] is None else 0)
            else:
                n += _SCALARS[kind].size
        return n

    def encode(self) -> bytes:
        layout = self._layout()
        parts = [_HEADER.pack(self.TYPE_ID, _LAYOUT_VERSION, self.sender, self.stamp)]
        for name, kind, shape in layout:
            value = getattr(self, name)
            if kind != "array":
                parts.append(_SCALARS[kind].pack(value))
                continue
            if shape[0] is None:
                parts.append(_LENGTH.pack(value.shape[0]))
            parts.append(np.ascontiguousarray(value, dtype="<f8").tobytes())
        return b"".join(parts)

    @classmethod
    def _layout(cls):
        layout = cls.__dict__.get("_LAYOUT")
        if layout is None:
            raise TypeError(f"{cls.__name__} is not a registered message type (use @message)")
        return layout

    def equals(self, other: Message) -> bool:
        """Same type and the same values, arrays compared exactly (bit for bit, NaN == NaN)."""
        if type(other) is not type(self) or (self.sender, self.stamp) != (
            other.sender,
            other.stamp,
        ):
            return False
        for name, kind, _ in self._LAYOUT:
            a, b = getattr(self, name), getattr(other, name)
            if kind == "array":
                if a.shape != b.shape or a.tobytes() != b.tobytes():
                    return False
            elif _SCALARS[kind].pack(a) != _SCALARS[kind].pack(b):
                return False
        return True


def message(type_id: int):
    """Register a message dataclass under a type id (0-255) and fix its layout."""

    def register(cls: type[Message]) -> type[Message]:
        if not 0 <= type_id <= 255 or type_id in MESSAGE_TYPES:
            raise ValueError(f"message type id {type_id} is out of range or taken")
        cls = dataclass(frozen=True, eq=False)(cls)
        layout = []
        for f in fields(cls)[2:]:
            kind = f.type if isinstance(f.type, str) else f.type.__name__
            if "shape" in f.metadata:
                layout.append((f.name, "array", f.metadata["shape"]))
            elif kind in _SCALARS:
                layout.append((f.name, kind, ()))
            else:
                raise TypeError(f"{cls.__name__}.{f.name}: unsupported field type {kind}")
        cls.TYPE_ID = type_id
        cls._LAYOUT = tuple(layout)
        fixed = all(kind != "array" or None not in shape for _, kind, shape in layout)
        cls._FIXED_NBYTES = (
            _HEADER.size
            + sum(8 * int(np.prod(shape)) if kind == "array" else _SCALARS[kind].size
                  for _, kind, shape in layout)
            if fixed else None
        )  # fmt: skip
        MESSAGE_TYPES[type_id] = cls
        return cls

    return register


def decode(data: bytes) -> Message:
    """The message `encode()` wrote (any registered type); ValueError if malformed."""
    view = memoryview(data)
    type_id, version, sender, stamp = _HEADER.unpack_from(view, 0)
    if type_id not in MESSAGE_TYPES or version != _LAYOUT_VERSION:
        raise ValueError(f"unknown message type {type_id} or layout version {version}")
    cls = MESSAGE_TYPES[type_id]
    offset, values = _HEADER.size, {}
    for name, kind, shape in cls._LAYOUT:
        if kind != "array":
            (values[name],) = _SCALARS[kind].unpack_from(view, offset)
            offset += _SCALARS[kind].size
            if kind == "bool":
                values[name] = bool(values[name])
            continue
        if shape[0] is None:
            (lead,) = _LENGTH.unpack_from(view, offset)
            offset += _LENGTH.size
            shape = (lead, *shape[1:])
        count = int(np.prod(shape))
        values[name] = np.frombuffer(view, "<f8", count, offset).reshape(shape).astype(float)
        offset += 8 * count
    if offset != len(view):
        raise ValueError(f"{cls.__name__}: {len(view) - offset} trailing bytes")
    return cls(sender=sender, stamp=stamp, **values)
