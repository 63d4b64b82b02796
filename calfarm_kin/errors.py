"""The toolkit's two error types: bad input (a ValueError) and a simulation that failed."""

__all__ = ["CalfarmError", "SimulationError"]


class CalfarmError(ValueError):
    """Bad input: the message names what was wrong and what is allowed."""


class SimulationError(RuntimeError):
    """A simulation diverged or could not be run; the message says which and why."""
