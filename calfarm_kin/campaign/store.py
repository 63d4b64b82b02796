"""The JSON Lines file a campaign appends one record to per finished job, and reads back to resume.

One line per job, written and flushed as the job finishes, so an interrupted campaign loses at
most the line being written (a torn last line is dropped when the file is reopened).
"""

from __future__ import annotations

import json
import math
import os
from pathlib import Path

import numpy as np

from calfarm_kin.errors import CalfarmError

__all__ = ["to_jsonable", "ResultsFile"]


def to_jsonable(value):
    """`value` as plain JSON types: arrays to lists, numpy scalars to Python, NaN, inf to None."""
    if hasattr(value, "to_dict") and callable(value.to_dict):
        return to_jsonable(value.to_dict())
    if isinstance(value, dict):
        return {str(k): to_jsonable(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [to_jsonable(v) for v in value]
    if isinstance(value, np.ndarray):
        return to_jsonable(value.tolist())
    if isinstance(value, (bool, np.bool_)):
        return bool(value)
    if isinstance(value, (int, np.integer)):
        return int(value)
    if isinstance(value, (float, np.floating)):
        value = float(value)
        return value if math.isfinite(value) else None
    if value is None or isinstance(value, str):
        return value
    if isinstance(value, Path):
        return str(value)
    raise TypeError(f"{type(value).__name__} has no JSON form")


class ResultsFile:
    """Append-only `results.jsonl`: `read()` the records already there, `append()` one more."""

    def __init__(self, path):
        self.path = Path(path)

    def read(self) -> list[dict]:
        """Records in file order; an unterminated last line that does not parse (a write cut
        short) is cut off, one that parses gets its newline."""
        if not self.path.is_file():
            return []
        data = self.path.read_bytes()
        *lines, tail = data.split(b"\n")
        records = [self._parse(line, i) for i, line in enumerate(lines) if line.strip()]
        if tail.strip():
            try:
                records.append(self._parse(tail, len(lines)))
                with open(self.path, "ab") as fh:
                    fh.write(b"\n")
            except CalfarmError:
                with open(self.path, "r+b") as fh:
                    fh.truncate(len(data) - len(tail))
        return records

    def _parse(self, line: bytes, i: int) -> dict:
        try:
            rec = json.loads(line)
        except json.JSONDecodeError:
            rec = None
        if not isinstance(rec, dict) or "key" not in rec:
            raise CalfarmError(
                f"{self.path} line {i + 1} is not a job record; it is not a "
                "campaign results file (choose another --out)"
            )
        return rec

    def reset(self) -> None:
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self.path.write_text("")

    def append(self, record: dict) -> None:
        self.path.parent.mkdir(parents=True, exist_ok=True)
        line = json.dumps(to_jsonable(record), sort_keys=True)
        with open(self.path, "a") as fh:
            fh.write(line + "\n")
            fh.flush()
            os.fsync(fh.fileno())
