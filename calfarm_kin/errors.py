"""The toolkit's two error types: bad input (a ValueError) and a simulation that went wrong."""

from __future__ import annotations

__all__ = ["CalfarmError", "SimulationError"]


class CalfarmError(ValueError):
    """Bad input: the message names what was wrong and what is allowed."""


class SimulationError(RuntimeError):
    """The simulation diverged or reached a state it cannot continue from."""
