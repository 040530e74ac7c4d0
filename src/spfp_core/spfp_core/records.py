"""repr and == of the plain record classes built every control step (curve.Projection, sync.tangential.SyncOutput,
...): slotted classes with a hand-written __init__, since compiled code builds them in a tenth of a
NamedTuple's time; as dataclasses the embedded run takes 8 % more instructions (callgrind, a 2 s run)."""

from __future__ import annotations

from typing import Any


def record_repr(obj: Any, fields: tuple[str, ...]) -> str:
    """Name(field=value, ...)."""
    return f"{type(obj).__name__}({', '.join(f'{n}={getattr(obj, n)!r}' for n in fields)})"


def record_eq(a: Any, b: Any, fields: tuple[str, ...]) -> bool:
    """Every field equal."""
    return all(getattr(a, n) == getattr(b, n) for n in fields)
