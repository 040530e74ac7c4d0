"""repr and == of the plain record classes built every control step (curve.Projection, sync_control.SyncOutput,
...): slotted classes instead of NamedTuples, since compiled code builds them in a tenth of the time."""

from __future__ import annotations

from typing import Any


def record_repr(obj: Any, fields: tuple[str, ...]) -> str:
    """Name(field=value, ...)."""
    return f"{type(obj).__name__}({', '.join(f'{n}={getattr(obj, n)!r}' for n in fields)})"


def record_eq(a: Any, b: Any, fields: tuple[str, ...]) -> bool:
    """Every field equal."""
    return all(getattr(a, n) == getattr(b, n) for n in fields)
