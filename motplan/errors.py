"""User-facing errors: bad input that the CLI reports in one line and exits with code 2."""
from __future__ import annotations

import difflib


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
