"""Design numbers as dataclass fields: each field carries its unit and its source.

The hardware (`ArmDesign`) and every component's config (solver weights, MuJoCo contacts, a
task's layout and timings) declare their numbers with `quantity(...)`; `table_rows` reads them
back, and `parameter_table()` joins every registered class into the one table of the docs and
`calfarm info`. Nothing is read at import time: a class's defaults are its fields.
"""

from __future__ import annotations

import dataclasses
import difflib
import math
from collections.abc import Callable
from typing import Any, TypeVar

from calfarm_kin.errors import CalfarmError

__all__ = [
    "quantity",
    "field_unit",
    "field_source",
    "table_rows",
    "register_table",
    "registered_tables",
    "replace_checked",
    "check_quantities",
    "close_names",
]

T = TypeVar("T")

_TABLES: dict[str, type] = {}


def quantity(
    default: Any, unit: str, source: str, *, lo: float | None = None, hi: float | None = None
) -> Any:
    """A dataclass field holding one design number with its unit, source and allowed range."""
    return dataclasses.field(
        default=default, metadata={"unit": unit, "source": source, "lo": lo, "hi": hi}
    )


def field_unit(cls: type, name: str) -> str:
    """The unit of field `name` of a quantity class ('' when it carries none)."""
    unit: str = _field(cls, name).metadata.get("unit", "")
    return unit


def field_source(cls: type, name: str) -> str:
    """Where the number of field `name` comes from ('' when it carries none)."""
    source: str = _field(cls, name).metadata.get("source", "")
    return source


def _field(cls: type, name: str) -> dataclasses.Field[Any]:
    for f in dataclasses.fields(cls):
        if f.name == name:
            return f
    raise CalfarmError(f"{cls.__name__} has no field {name!r}{close_names(name, _names(cls))}")


def _names(cls_or_obj: Any) -> list[str]:
    return [f.name for f in dataclasses.fields(cls_or_obj)]


def close_names(name: str, known: list[str] | tuple[str, ...]) -> str:
    """'; did you mean ...' for a misspelt name (empty when nothing is close)."""
    near = difflib.get_close_matches(name, list(known), n=3, cutoff=0.6)
    return f"; did you mean {', '.join(repr(n) for n in near)}?" if near else ""


def table_rows(cls_or_obj: Any, group: str) -> list[dict[str, Any]]:
    """Rows (name, value, unit, source, group) of every quantity field of a class or instance."""
    rows = []
    for f in dataclasses.fields(cls_or_obj):
        if "unit" not in f.metadata:
            continue
        value = getattr(cls_or_obj, f.name) if not isinstance(cls_or_obj, type) else f.default
        rows.append(
            dict(
                name=f.name,
                value=value,
                unit=f.metadata["unit"],
                source=f.metadata["source"],
                group=group,
            )
        )
    return rows


def register_table(group: str) -> Callable[[type[T]], type[T]]:
    """Class decorator: the class's quantity fields join `parameter_table()` under `group`."""

    def deco(cls: type[T]) -> type[T]:
        if group in _TABLES and _TABLES[group] is not cls:
            raise CalfarmError(f"design table group {group!r} is registered twice")
        _TABLES[group] = cls
        return cls

    return deco


def registered_tables() -> dict[str, type]:
    """Group name -> quantity class, for every class registered so far."""
    return dict(_TABLES)


def check_quantities(obj: Any) -> None:
    """CalfarmError naming the first quantity field of the dataclass instance `obj` that is not a
    finite number within its allowed range (a config's `__post_init__`: what `replace_checked`
    checks of a change, for a whole instance built directly)."""
    for f in dataclasses.fields(obj):
        if "unit" in f.metadata:
            _check_value(f"{type(obj).__name__}.{f.name}", getattr(obj, f.name), f.metadata)


def _check_value(name: str, value: Any, meta: Any) -> None:
    """CalfarmError unless `value` is a finite number within the quantity's range."""
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise CalfarmError(f"{name} needs a number, got {value!r}")
    if not math.isfinite(value):
        raise CalfarmError(f"{name} needs a finite number, got {value!r}")
    lo, hi = meta.get("lo"), meta.get("hi")
    if (lo is not None and value < lo) or (hi is not None and value > hi):
        raise CalfarmError(
            f"{name} = {value!r} {meta['unit']} is outside its allowed range "
            f"[{lo}, {hi}] {meta['unit']}"
        )


def replace_checked(obj: T, **changes: Any) -> T:
    """`dataclasses.replace` that names an unknown field (with close names) and checks the
    quantity's range and finiteness, so a design variant never carries an impossible number."""
    known = _names(obj)
    for name, value in changes.items():
        if name not in known:
            raise CalfarmError(
                f"{type(obj).__name__} has no field {name!r}{close_names(name, known)}"
            )
        meta = _field(type(obj), name).metadata
        if "unit" in meta:
            _check_value(name, value, meta)
    return dataclasses.replace(obj, **changes)  # type: ignore[type-var]
