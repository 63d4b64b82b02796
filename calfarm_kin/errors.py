"""The toolkit's exceptions: one base for bad input, one for a simulation that went wrong."""

from __future__ import annotations

__all__ = ["CalfarmError", "CalfarmFileNotFoundError", "SimulationError"]


class CalfarmError(ValueError):
    """Bad input: the message names what was wrong and what is allowed."""


class SimulationError(RuntimeError):
    """A simulation diverged (NaN or inf state, a body flying off, energy growing)."""


class CalfarmFileNotFoundError(CalfarmError, FileNotFoundError):
    """A file or folder the input names does not exist (both a CalfarmError and an OSError)."""
