"""Cooperative interruption: long loops poll `stop_requested()` and end early with what they have.

`calfarm` sets the flag on the first SIGINT/SIGTERM (`request_stop`); the simulation loop and the
workspace's collision check poll it, stop within a control tick or a block of samples, and return
the partial result, which the command writes marked `"interrupted": true`. Library callers that
never set the flag see no change.
"""

from __future__ import annotations

import threading

__all__ = ["request_stop", "stop_requested", "clear_stop"]

_STOP = threading.Event()


def request_stop() -> None:
    """Ask every polling loop to finish early (thread- and signal-handler-safe)."""
    _STOP.set()


def stop_requested() -> bool:
    """True once `request_stop()` was called and not cleared since."""
    return _STOP.is_set()


def clear_stop() -> None:
    """Forget an earlier request (before the next run in the same process)."""
    _STOP.clear()
