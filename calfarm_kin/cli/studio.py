"""`calfarm studio`: the interactive browser UI of `calfarm_kin.studio` (viser, 127.0.0.1)."""

from __future__ import annotations

__all__ = ["register"]


def register(sub) -> None:
    from calfarm_kin.studio.cli import add_studio

    add_studio(sub)
