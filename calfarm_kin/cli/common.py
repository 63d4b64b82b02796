"""What every `calfarm` subcommand shares: parser and help style, counts, `--json [PATH]`,
output paths checked before the work, scenario-specific options, and interruption."""

from __future__ import annotations

import argparse
import json
import math
import signal
import sys
import tempfile
from collections.abc import Sequence
from pathlib import Path
from types import FrameType
from typing import Any, Literal, NoReturn, TextIO, TypeAlias

from calfarm_kin.errors import CalfarmError
from calfarm_kin.interrupt import clear_stop, request_stop

__all__ = [
    "Parser",
    "HelpFormatter",
    "add_count",
    "add_json",
    "add_realism",
    "emit_json",
    "text_stream",
    "check_output_file",
    "check_output_dir",
    "record_given",
    "given",
    "reject_inapplicable",
    "require_with",
    "Interruption",
    "INTERRUPTED_EXIT",
]

# what `ArgumentParser.add_subparsers` returns, which each command module registers on
SubParsers: TypeAlias = "argparse._SubParsersAction[argparse.ArgumentParser]"

INTERRUPTED_EXIT = 130  # 128 + SIGINT, what a shell reports for a Ctrl-C'd command


class HelpFormatter(argparse.ArgumentDefaultsHelpFormatter):
    """argparse's defaults formatter, minus the noise of `(default: None)` and `(default: False)`:
    an option whose default depends on the scenario says so in its own help text."""

    def _get_help_string(self, action: argparse.Action) -> str | None:
        if action.default is None or action.default is False:
            return action.help
        return super()._get_help_string(action)


class Parser(argparse.ArgumentParser):
    """An ArgumentParser whose usage errors are one line: `calfarm X: error: ... (see --help)`."""

    def __init__(self, *args: Any, **kwargs: Any) -> None:
        kwargs.setdefault("formatter_class", HelpFormatter)
        super().__init__(*args, **kwargs)

    def error(self, message: str) -> NoReturn:
        print(f"{self.prog}: error: {message} (see {self.prog} --help)", file=sys.stderr)
        sys.exit(2)


def parse_count(text: str, option: str, minimum: int = 1) -> int:
    """A count in any float notation ('1000', '1e5', '1_000'); non-integers are refused."""
    try:
        value = float(text)
    except (TypeError, ValueError):
        value = math.nan
    if not math.isfinite(value) or value != math.floor(value) or value < minimum:
        what = "a positive integer" if minimum == 1 else f"an integer >= {minimum}"
        raise CalfarmError(
            f"{option} must be {what} (at least {minimum}; 1000, 1e5 and 1_000 "
            f"are all fine), got {text!r}"
        )
    return int(value)


class _Count(argparse.Action):
    def __init__(
        self, option_strings: Sequence[str], dest: str, minimum: int = 1, **kwargs: Any
    ) -> None:
        super().__init__(option_strings, dest, **kwargs)
        self.minimum = minimum

    def __call__(
        self,
        parser: argparse.ArgumentParser,
        namespace: argparse.Namespace,
        values: str | Sequence[Any] | None,
        option_string: str | None = None,
    ) -> None:
        try:
            count = parse_count(str(values), option_string or self.dest, self.minimum)
            setattr(namespace, self.dest, count)
        except CalfarmError as exc:
            parser.error(str(exc))


def add_count(p: argparse.ArgumentParser, *flags: str, minimum: int = 1, **kwargs: Any) -> None:
    """An integer option that also takes float notation (`--samples 1e5`)."""
    p.add_argument(*flags, action=_Count, minimum=minimum, metavar="N", **kwargs)


def add_realism(p: argparse.ArgumentParser | argparse._ArgumentGroup, applies: str) -> None:
    """`--realism ideal|nominal|harsh`: the sensors and actuators the controllers run on."""
    from calfarm_kin.state.realism import REALISM_LEVELS

    p.add_argument(
        "--realism",
        choices=REALISM_LEVELS,
        default="nominal",
        help=f"{applies}: the state the controllers read - ideal: the simulator's truth; "
        "nominal: the base estimator on the Go2's IMU, encoders and foot sensors, 10 ms "
        "command latency, motor limits, 10 mm depth noise; harsh: doubled noise, 20 ms "
        "(docs/robot.md)",
    )


def add_json(p: argparse.ArgumentParser, what: str) -> None:
    """`--json [PATH]`: the result as JSON to PATH, or to stdout when PATH is omitted or '-'."""
    p.add_argument(
        "--json",
        nargs="?",
        const="-",
        default=None,
        metavar="PATH",
        help=f"write {what} as JSON to PATH; no PATH or '-': to stdout (the text "
        "summary then goes to stderr)",
    )


def text_stream(args: argparse.Namespace) -> TextIO:
    """Where the human-readable lines go: stderr when stdout carries the JSON."""
    return sys.stderr if getattr(args, "json", None) == "-" else sys.stdout


def emit_json(data: dict[str, Any], target: str | None) -> None:
    """Write `data` to the `--json` target (checked beforehand by `check_output_file`)."""
    if target is None:
        return
    text = json.dumps(data, indent=2, allow_nan=False)
    if target == "-":
        print(text, flush=True)
    else:
        Path(target).write_text(text + "\n")


def _make_folder(folder: Path, option: str, given: object) -> None:
    """Create `folder` and its missing parents, or say in one line why it cannot be."""
    for parent in (folder, *folder.parents):
        if parent.exists():
            if not parent.is_dir():
                raise CalfarmError(f"{option} {given}: {parent} is a file, not a folder")
            break
    try:
        folder.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise CalfarmError(
            f"{option} {given}: cannot create the folder {folder} ({exc.strerror or exc})"
        ) from None


def check_output_file(
    path: str | Path | None, option: str, suffixes: tuple[str, ...] = ()
) -> Path | None:
    """Before the work starts: `path` can be written (missing folders are created) or a
    CalfarmError says why in one line. '-' (stdout) and None pass through as None."""
    if path is None or path == "-":
        return None
    p = Path(path).expanduser()
    if suffixes and p.suffix.lower() not in suffixes:
        raise CalfarmError(f"{option} must name a {' or '.join(suffixes)} file, got {path!r}")
    if p.is_dir():
        raise CalfarmError(f"{option} {path} is a folder; give the file to write")
    _make_folder(p.parent, option, path)
    existed = p.exists()
    try:
        with open(p, "a"):
            pass
    except OSError as exc:
        raise CalfarmError(f"{option} {path}: cannot write there ({exc.strerror or exc})") from None
    if not existed:
        p.unlink()
    return p


def check_output_dir(path: str | Path, option: str) -> Path:
    """Before the work starts: the folder exists (created if missing) and is writable."""
    p = Path(path).expanduser()
    if p.exists() and not p.is_dir():
        raise CalfarmError(f"{option} {path} is a file, not a folder")
    _make_folder(p, option, path)
    try:
        tempfile.TemporaryFile(dir=p).close()
    except OSError as exc:
        raise CalfarmError(f"{option} {path}: cannot write there ({exc.strerror or exc})") from None
    return p


_RECORDING: dict[type, type] = {}


def _recording(cls: type) -> type:
    """`cls` that also notes its option in the namespace's `_given` set when it is used."""
    if cls not in _RECORDING:

        def __call__(
            self: argparse.Action,
            parser: argparse.ArgumentParser,
            namespace: argparse.Namespace,
            values: str | Sequence[Any] | None,
            option_string: str | None = None,
        ) -> None:
            given = set(getattr(namespace, "_given", None) or ())
            namespace._given = given | {max(self.option_strings, key=len)}
            cls.__call__(self, parser, namespace, values, option_string)

        _RECORDING[cls] = type(f"Recording{cls.__name__}", (cls,), {"__call__": __call__})
    return _RECORDING[cls]


def record_given(parser: argparse.ArgumentParser) -> None:
    """Make every option of `parser` and its subparsers note when the user gives it (see
    `given`), so scenario checks see `--vx 0` even when 0 is the default."""
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            for sub in action.choices.values():
                record_given(sub)
        elif action.option_strings and not isinstance(
            action, (argparse._HelpAction, argparse._VersionAction)
        ):
            action.__class__ = _recording(type(action))


def given(args: argparse.Namespace) -> set[str]:
    """The options (long form) the user gave on the command line."""
    return set(getattr(args, "_given", None) or ())


def reject_inapplicable(
    args: argparse.Namespace,
    choice: str,
    options: tuple[str, ...],
    applicable: tuple[str, ...],
    common: tuple[str, ...] = (),
) -> None:
    """Of `options`, those given on the command line that `choice` does not take (not in
    `applicable`) are an error naming the options `choice` does take."""
    wrong = [opt for opt in options if opt in given(args) and opt not in applicable]
    if wrong:
        takes = ", ".join(applicable + common) or "no further options"
        raise CalfarmError(
            f"{', '.join(wrong)} {'does' if len(wrong) == 1 else 'do'} not apply "
            f"to {choice}; {choice} takes {takes}"
        )


def require_with(args: argparse.Namespace, pairs: dict[str, tuple[str, object]]) -> None:
    """`{"--side": ("--target", args.target)}`: an option that needs another one to be given."""
    for opt, (needs, needed_value) in pairs.items():
        value = getattr(args, opt.lstrip("-").replace("-", "_"))
        if value is not None and not needed_value:
            raise CalfarmError(f"{opt} only applies together with {needs}")


class Interruption:
    """SIGINT and SIGTERM during one long command.

    cooperative=True: the first signal sets `calfarm_kin.interrupt`'s stop flag, which the
    simulation loop and the workspace's collision check poll (they end within a control tick or
    a block of samples and return what they have); a second signal raises KeyboardInterrupt.
    cooperative=False: the first signal raises KeyboardInterrupt, which `cli.main` reports as
    "interrupted" with exit code 130. `interrupted` says whether a signal arrived.
    """

    def __init__(self, cooperative: bool = True) -> None:
        self.cooperative = cooperative
        self.signal_name: str | None = None
        self._previous: dict[signal.Signals, Any] = {}

    @property
    def interrupted(self) -> bool:
        return self.signal_name is not None

    def _handle(self, signum: int, frame: FrameType | None) -> None:
        first = self.signal_name is None
        self.signal_name = signal.Signals(signum).name
        if self.cooperative and first:
            request_stop()
            return
        raise KeyboardInterrupt

    def __enter__(self) -> Interruption:
        clear_stop()
        for sig in (signal.SIGINT, signal.SIGTERM):
            self._previous[sig] = signal.signal(sig, self._handle)
        return self

    def __exit__(self, *exc: object) -> Literal[False]:
        for sig, handler in self._previous.items():
            signal.signal(sig, handler)
        clear_stop()
        return False
