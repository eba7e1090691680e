"""The log of one job: a logger that writes to the rule's ``log:`` file for one ``with`` block."""

from __future__ import annotations

import contextlib
import logging
import os
import threading
import uuid
from collections.abc import Iterator
from pathlib import Path

__all__ = ["CPU_LINE", "cpu_seconds", "job_logger", "logged_job"]

# The loggers open in this process, by thread and absolute path of their file: a job body that
# opens the log its script already opened (logged_job) writes through the same handler; another
# thread never borrows a handler that its owner may close.
_OPEN: dict[tuple[int, str], logging.Logger] = {}


@contextlib.contextmanager
def job_logger(log: str | os.PathLike | logging.Logger | None) -> Iterator[logging.Logger]:
    """A fresh INFO logger for one job, writing ``time LEVEL message`` lines to ``log``.

    Parameters
    ----------
    log : path, Logger or None
        A path: the file is appended to (its folder created), the logger does not propagate,
        and the file is closed when the block ends; a path already open in an enclosing block
        yields that block's logger. A Logger: used as it is. None: no file; records propagate
        to the root logger.

    Yields
    ------
    logging.Logger
    """
    if isinstance(log, logging.Logger):
        yield log
        return
    key = (threading.get_ident(), os.path.abspath(log)) if log is not None else None
    if key in _OPEN:
        yield _OPEN[key]
        return
    # A unique name per job: two jobs in one process never share handlers.
    logger = logging.getLogger(f"isostatic.job.{uuid.uuid4().hex}")
    logger.setLevel(logging.INFO)
    logger.propagate = log is None
    handler: logging.Handler | None = None
    if log is not None:
        Path(log).parent.mkdir(parents=True, exist_ok=True)
        handler = logging.FileHandler(log, mode="a", encoding="utf-8")
        handler.setFormatter(logging.Formatter("%(asctime)s %(levelname)s %(message)s"))
        logger.addHandler(handler)
        _OPEN[key] = logger
    try:
        yield logger
    finally:
        _OPEN.pop(key, None)
        if handler is not None:
            logger.removeHandler(handler)
            handler.close()
        logging.Logger.manager.loggerDict.pop(logger.name, None)


#: The job's CPU line (before ``finished``): read back by ``benchmarks/default_run_cost.py``.
CPU_LINE = (
    "{what}: CPU {total:.2f} s since the process started ({own:.2f} s in this process, "
    "{children:.2f} s in its finished child processes)"
)


def cpu_seconds() -> tuple[float, float]:
    """User + system CPU seconds of this process and of its finished (waited-for) child
    processes, their own children included (``getrusage``); NaN where the platform has no
    ``resource`` module."""
    try:
        import resource
    except ImportError:  # pragma: no cover - Windows
        return float("nan"), float("nan")
    own = resource.getrusage(resource.RUSAGE_SELF)
    kids = resource.getrusage(resource.RUSAGE_CHILDREN)
    return own.ru_utime + own.ru_stime, kids.ru_utime + kids.ru_stime


@contextlib.contextmanager
def logged_job(log: str | os.PathLike | None, what: str) -> Iterator[logging.Logger]:
    """The frame of every workflow script: ``what`` started/finished lines in the rule's log,
    the library's notices (:mod:`isostatic.notices`) while the job runs, and the full
    traceback of a failing job written there before the exception propagates (Snakemake then
    shows the log and marks the job failed). A finished job writes its CPU seconds before the
    ``finished`` line (:data:`CPU_LINE`): the process's since it started, imports included,
    and its child processes' (Dask workers, once their cluster is closed); the interpreter's
    exit after the line is not in it."""
    from isostatic.notices import LISTENERS

    with job_logger(log) as logger:
        logger.info("%s: started", what)
        # The library's notices (numba compiling a kernel) reach this log too, timestamped.
        LISTENERS.append(logger.info)
        try:
            yield logger
        except BaseException:
            logger.exception("%s: FAILED", what)
            raise
        finally:
            LISTENERS.remove(logger.info)
        own, children = cpu_seconds()
        logger.info(CPU_LINE.format(what=what, total=own + children, own=own, children=children))
        logger.info("%s: finished", what)
