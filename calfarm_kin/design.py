"""The one table of design numbers, each with unit and source: `param(name)`, `parameter_table()`.

The hardware is `ArmDesign` (calfarm_kin/arm_design.py), carried by every `Robot`; each
component's numbers are its config class (whole-body solver, MuJoCo, walker; registered with
`quantities.register_table`): the whole-body solver, MuJoCo, the walker, the skills' phases and
each task. `parameter_table()` joins them all into one table (name, value, unit, source, group)
for `calfarm info` and the docs; `PARAMETERS` is that table as `Param` rows. Nothing here is read
at import time: the component modules are imported when the table is first asked for.
"""

from __future__ import annotations

import importlib
import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

from calfarm_kin.errors import CalfarmError
from calfarm_kin.quantities import close_names, registered_tables, table_rows

__all__ = [
    "Param",
    "PARAMETERS",  # noqa: F822 (module __getattr__: built when first read)
    "param",
    "param_lookup",
    "parameter_table",
    "SIDES",
    "SIDE_PREFIX",
    "side_prefix",
]


@dataclass(frozen=True)
class Param:
    """One design number: its value in SI units, the unit, and where it comes from."""

    name: str
    value: float
    unit: str
    source: str


SIDES: tuple[str, str] = ("left", "right")
SIDE_PREFIX = {"left": "FL", "right": "FR"}

# modules whose config classes join the table (imported when the table is first read)
_COMPONENTS = (
    "calfarm_kin.arm_design",
    "calfarm_kin.wholebody.config",
    "calfarm_kin.sim.config",
    "calfarm_kin.state.realism",
    "calfarm_kin.state.config",
    "calfarm_kin.locomotion.params",
    "calfarm_kin.skills.phase_config",
    "calfarm_kin.skills.tasks.grasp",
    "calfarm_kin.skills.tasks.lift",
    "calfarm_kin.skills.tasks.handover",
    "calfarm_kin.skills.tasks.cabinet_config",
)


def parameter_table() -> list[dict[str, Any]]:
    """Every design number as rows (name, value, unit, source, group): the arm's hardware
    (group "arm"), then each registered component config (groups "wholebody", "sim", ...)."""
    for module in _COMPONENTS:
        importlib.import_module(module)
    rows = []
    for group, cls in registered_tables().items():
        rows.extend(table_rows(cls, group))
    return rows


def __getattr__(name: str) -> tuple[Param, ...]:
    """`PARAMETERS`: the whole table as `Param` rows, built when first read."""
    if name == "PARAMETERS":
        return tuple(
            Param(r["name"], r["value"], r["unit"], r["source"]) for r in parameter_table()
        )
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


_INDEX: dict[str, dict[str, Any]] = {}


def _index() -> dict[str, dict[str, Any]]:
    """name -> row and 'group.name' -> row; a name two groups share is reachable only with
    its group."""
    if not _INDEX:
        rows = parameter_table()
        count: dict[str, int] = {}
        for r in rows:
            count[r["name"]] = count.get(r["name"], 0) + 1
        for r in rows:
            _INDEX[f"{r['group']}.{r['name']}"] = r
            if count[r["name"]] == 1:
                _INDEX[r["name"]] = r
    return _INDEX


def param(name: str) -> float:
    """Value (SI units) of a design number by name (or 'group.name'), read at call time; a
    KeyError names close names."""
    try:
        value: float = _index()[name]["value"]
    except KeyError:
        raise KeyError(
            f"unknown design parameter {name!r}{close_names(name, list(_index()))}"
        ) from None
    return value


def param_lookup(overrides: dict[str, float] | None = None) -> Callable[[str], float]:
    """A `param`-like getter that reads `overrides` first, the table otherwise.

    The table itself never changes; unknown names or non-finite values raise CalfarmError.
    Hardware variants are `ArmDesign.replace(...)` carried by a robot; this serves the rest.
    """
    over = dict(overrides or {})
    known = _index()
    for name, value in over.items():
        if name not in known:
            raise CalfarmError(f"unknown design parameter {name!r}{close_names(name, list(known))}")
        if (
            isinstance(value, bool)
            or not isinstance(value, (int, float))
            or not math.isfinite(value)
        ):
            raise CalfarmError(f"design parameter {name!r} needs a finite number, got {value!r}")
    if not over:
        return param
    return lambda name: float(over[name]) if name in over else param(name)


def side_prefix(side: str) -> str:
    """'left' -> 'FL', 'right' -> 'FR'; anything else raises CalfarmError naming the valid sides."""
    if not isinstance(side, str) or side not in SIDE_PREFIX:
        raise CalfarmError(f"side must be one of {list(SIDES)}, got {side!r}")
    return SIDE_PREFIX[side]
