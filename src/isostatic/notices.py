"""One-line notices of the library to its user (for now: numba compiling a kernel).

A notice always goes to stderr. A caller that keeps its own log (the workflow's jobs) adds a
listener for the time of a job, so the line also reaches the rule's log file with a timestamp;
the library itself never logs or writes files.
"""

from __future__ import annotations

import sys
from collections.abc import Callable

__all__ = ["LISTENERS", "notify"]

#: Callables given every notice, in order (the workflow's job logger while a job runs).
LISTENERS: list[Callable[[str], None]] = []


def notify(message: str) -> None:
    """Print ``message`` on stderr and give it to every listener.

    Parameters
    ----------
    message : str
        One line, without a trailing newline.
    """
    print(message, file=sys.stderr, flush=True)
    for listener in list(LISTENERS):
        listener(message)
