"""User-facing errors: bad input that the CLI reports in one line and exits with code 2."""
from __future__ import annotations

import difflib
import numbers
from pathlib import Path

import numpy as np

try:
    import tomllib
except ModuleNotFoundError:  # Python 3.10
    import tomli as tomllib


def kind_of(v) -> str:
    """What a parsed input value is, for error messages ("an integer", "a table", ...)."""
    if v is None:
        return "nothing (null)"
    if isinstance(v, (bool, np.bool_)):
        return "a boolean"
    if isinstance(v, numbers.Integral):
        return "an integer"
    if isinstance(v, numbers.Real):
        return "a number"
    if isinstance(v, str):
        return f'a string ("{v[:30]}")' if v else "an empty string"
    if isinstance(v, (list, tuple)):
        return f"an array of {len(v)}"
    if isinstance(v, dict):
        return "a table"
    return f"a {type(v).__name__}"


class UserError(Exception):
    """Bad user input (a scenario file, a command-line value), not a bug.

    Parameters
    ----------
    file : str, optional
        The file at fault (a path, or a label such as ``"<built-in paper task>"``).
    key : str, optional
        Dotted key inside it, e.g. ``"obstacles[2].radius"`` or ``"task.start[3]"``.
    reason : str
        What is wrong, in one line.

    ``str(err)`` is ``"{file}: {key}: {reason}"`` with the missing parts left out.
    """

    def __init__(self, file: str | None = None, key: str | None = None, reason: str = ""):
        super().__init__(file, key, reason)
        self.file = None if file is None else str(file)
        self.key = key
        self.reason = str(reason)

    def __str__(self) -> str:
        parts = [p for p in (self.file, self.key, self.reason) if p not in (None, "")]
        return ": ".join(parts).replace("\n", " ")


def did_you_mean(word: str, choices) -> str:
    """``' (did you mean "x"?)'`` for the closest of ``choices`` to ``word`` (ignoring
    case), else ``''``."""
    by_lower = {}
    for c in map(str, choices):
        by_lower.setdefault(c.lower(), c)
    match = difflib.get_close_matches(str(word).lower(), list(by_lower), n=1)
    return f' (did you mean "{by_lower[match[0]]}"?)' if match else ""


def read_toml(path, what: str) -> dict:
    """Parse the TOML file ``path`` (a ``what``: "scenario file", "campaign spec"), or
    raise :class:`UserError` naming it: missing, a directory, unreadable, not UTF-8, or
    invalid TOML (with the parser's line and column)."""
    source = str(path)
    try:
        blob = Path(path).read_bytes()
    except FileNotFoundError:
        raise UserError(source, None, "no such file") from None
    except IsADirectoryError:
        raise UserError(source, None, f"is a directory, not a {what}") from None
    except PermissionError:
        raise UserError(source, None, "permission denied") from None
    except OSError as exc:
        raise UserError(source, None, f"cannot read the file: {exc.strerror or exc}") from None
    return parse_toml(blob, source)


def parse_toml(blob: bytes, source: str) -> dict:
    try:
        text = blob.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise UserError(source, None, f"not UTF-8 text (byte {exc.start})") from None
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise UserError(source, None, f"invalid TOML: {exc}") from None
