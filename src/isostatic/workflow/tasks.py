"""Serial or Dask execution of a job's tasks: :func:`map_tasks`, the one map every job uses.

A job with ``threads`` cores starts ``LocalCluster(n_workers=threads, threads_per_worker=1)``
(processes, no dashboard), so ``snakemake --cores 2`` never runs more than two busy workers; with
a scheduler address (config ``dask.scheduler``) the same tasks go to an existing cluster
instead. ``threads == 1`` without a scheduler runs the tasks in this process, one after another.

Progress: one log line per finished task, when it finishes, and a tqdm bar on stderr
(:func:`progress_enabled` says when).

Tasks are submitted with ``pure=False`` (identical arguments are still separate tasks) and every
task carries its own seed in its arguments, so results do not depend on the worker count or the
completion order. A task is a whole pack (build it, or compute all its responses): at ~2 ms of
Dask overhead per task, never a single solve.
"""

from __future__ import annotations

import contextlib
import functools
import logging
import os
import sys
import time
from collections.abc import Callable, Iterator, Sequence
from typing import Any

from isostatic.errors import IsostaticError

__all__ = [
    "NotASchedulerError",
    "WorkerVersionError",
    "check_scheduler",
    "dask_client",
    "map_tasks",
    "progress_enabled",
    "task_mapper",
]

#: Seconds a scheduler address has to answer like a Dask scheduler (issue 28.11).
SCHEDULER_TIMEOUT = 10.0


class WorkerVersionError(IsostaticError):
    """A Dask worker imports another version of isostatic than the client."""


class NotASchedulerError(IsostaticError, ValueError):
    """``dask.scheduler`` does not answer like a Dask scheduler."""


def check_scheduler(address: str, timeout: float = SCHEDULER_TIMEOUT) -> None:
    """Refuse a ``tcp://`` address that does not greet like a Dask scheduler within ``timeout``.

    A Dask scheduler writes its handshake as soon as a connection is accepted: a frame whose
    first 8 bytes are its length (little-endian). Without this probe, an HTTP server's reply
    ("HTTP/1.0...", read as a length) made ``distributed`` allocate 2.82 EiB, and a server that
    accepts and stays silent hung the job. Other schemes (tls://, inproc://) are not probed.

    Raises
    ------
    NotASchedulerError
        Naming the address and what it did, with "not a Dask scheduler".
    """
    import socket
    from urllib.parse import urlsplit

    parts = urlsplit(address)
    if parts.scheme != "tcp":
        return
    prefix = f"dask.scheduler = {address!r}: not a Dask scheduler"
    if parts.hostname is None or parts.port is None:
        raise NotASchedulerError(f"{prefix} (no host:port)")
    head = b""
    try:
        with socket.create_connection((parts.hostname, parts.port), timeout=timeout) as sock:
            deadline = time.monotonic() + timeout
            while len(head) < 8:
                sock.settimeout(max(deadline - time.monotonic(), 0.01))
                chunk = sock.recv(8 - len(head))
                if not chunk:
                    break
                head += chunk
    except TimeoutError:
        raise NotASchedulerError(f"{prefix} (no Dask handshake within {timeout:g} s)") from None
    except OSError as exc:
        raise NotASchedulerError(f"{prefix} (cannot connect: {exc.strerror or exc})") from None
    # A handshake is a few hundred bytes; anything else (text such as "HTTP/1.") is not one.
    if len(head) < 8 or not 0 < int.from_bytes(head, "little") < 2**20:
        raise NotASchedulerError(f"{prefix} (it answered {head!r} instead of a Dask handshake)")


def _worker_version() -> str:
    import isostatic

    return isostatic.__version__


def check_worker_versions(client, attempts: int = 3, pause: float = 1.0) -> None:
    """Raise :class:`WorkerVersionError` unless every worker runs this process's isostatic.

    Workers of an external cluster need the package importable (``pip install`` of the same
    checkout on every worker, or a shared environment); a worker without it, or with another
    version, would compute with other code. A worker that is lost while it is asked (killed or
    pre-empted: the broadcast then fails for it) is asked again, up to ``attempts`` times,
    ``pause`` seconds apart, by which time the scheduler has dropped it; one that never answers
    is refused with the reason.
    """
    import isostatic

    for _ in range(int(attempts)):
        # on_error="return": a failure on one worker (its import, or its connection) comes back
        # as that worker's value instead of aborting the whole check.
        versions = client.run(_worker_version, on_error="return")
        missing = {w: v for w, v in versions.items() if isinstance(v, ImportError)}
        if missing:
            raise WorkerVersionError(
                f"a Dask worker cannot import isostatic ({next(iter(missing.values()))}; "
                f"workers: {sorted(missing)}); install the package on every worker"
            )
        lost = {w: v for w, v in versions.items() if isinstance(v, BaseException)}
        if not lost:
            break
        time.sleep(float(pause))
    else:
        worker, exc = next(iter(lost.items()))
        raise WorkerVersionError(
            f"Dask worker(s) {sorted(lost)} did not answer the version check in {attempts} "
            f"attempts (last error on {worker}: {type(exc).__name__}: {exc})"
        )
    other = {w: v for w, v in versions.items() if v != isostatic.__version__}
    if other:
        raise WorkerVersionError(
            f"Dask workers run isostatic {sorted(set(other.values()))} but this client runs "
            f"{isostatic.__version__} (workers: {sorted(other)}); install the same version on "
            "every worker"
        )


@contextlib.contextmanager
def dask_client(threads: int, scheduler: str | None = None) -> Iterator:
    """A ``distributed.Client`` on a local cluster of ``threads`` single-threaded workers, or on
    ``scheduler`` when given (its workers' isostatic version checked); closed on exit."""
    from distributed import Client, LocalCluster

    with contextlib.ExitStack() as stack:
        if scheduler is not None:
            check_scheduler(scheduler)
            client = stack.enter_context(Client(scheduler, timeout=SCHEDULER_TIMEOUT))
            check_worker_versions(client)
        else:
            cluster = stack.enter_context(
                LocalCluster(
                    n_workers=int(threads),
                    threads_per_worker=1,
                    processes=True,
                    dashboard_address=":0",
                    silence_logs=logging.ERROR,
                )
            )
            client = stack.enter_context(Client(cluster))
        yield client


def progress_enabled(progress: bool | None = None) -> bool:
    """Whether :func:`map_tasks` draws a progress bar.

    ``progress`` when given; else ``ISOSTATIC_PROGRESS`` (``1``/``true``/``yes``: on, ``0``/
    ``false``/``no``: off); else on exactly when stderr is a terminal (not in a log file, a pipe
    or a batch job's output).
    """
    if progress is not None:
        return bool(progress)
    value = os.environ.get("ISOSTATIC_PROGRESS", "").strip().lower()
    if value in {"1", "true", "yes", "on"}:
        return True
    if value in {"0", "false", "no", "off"}:
        return False
    isatty = getattr(sys.stderr, "isatty", None)
    return bool(isatty is not None and isatty())


@contextlib.contextmanager
def _progress_bar(total: int, label: str, progress: bool | None) -> Iterator[Callable[[], None]]:
    """Yield ``step()``: one finished task on a tqdm bar on stderr, or nothing when disabled."""
    if not progress_enabled(progress):
        yield lambda: None
        return
    from tqdm import tqdm

    with tqdm(total=total, desc=label, unit="task", file=sys.stderr, dynamic_ncols=True) as bar:
        yield lambda: bar.update(1)


def map_tasks(
    func: Callable[..., Any],
    arguments: Sequence[tuple],
    *,
    threads: int = 1,
    scheduler: str | None = None,
    logger: logging.Logger | None = None,
    label: str = "task",
    on_result: Callable[[int, Any, int], None] | None = None,
    killed: Callable[[int, BaseException], Any] | None = None,
    progress: bool | None = None,
) -> list[Any]:
    """``[func(*a) for a in arguments]``, one task per item, results in input order.

    Parameters
    ----------
    func : callable
        The task (picklable, module-level).
    arguments : sequence of tuple
        Positional arguments of each task.
    threads : int
        Local worker processes; 1 (and no scheduler) runs serially in this process. More
        workers than tasks are never started.
    scheduler : str, optional
        Address of an existing Dask scheduler (``tcp://host:port``).
    logger : logging.Logger, optional
        Receives one line per finished task, when it finishes (``label i done (k/n) after
        t s``, t counted from the start of the map).
    on_result : callable, optional
        ``on_result(i, result, k)`` after task i finished as the k-th, in completion order
        (progress reporting with task-specific content).
    killed : callable, optional
        ``killed(i, exc)`` gives the value recorded for task i when its worker died
        (``distributed.KilledWorker``); without it the death fails the job. Any exception raised
        by ``func`` itself always propagates, with its traceback: a bug is not an outcome.
    progress : bool, optional
        Draw a tqdm bar of the finished tasks on stderr; default :func:`progress_enabled`
        (a terminal, or ``ISOSTATIC_PROGRESS``).

    Returns
    -------
    list
        The results, in the order of ``arguments``.
    """
    if isinstance(threads, bool) or not isinstance(threads, int) or threads < 1:
        raise ValueError(f"threads must be an integer >= 1; got {threads!r}")
    n = len(arguments)
    threads = max(1, min(threads, max(n, 1)))
    log = logger or logging.getLogger("isostatic.workflow.tasks")
    out: list[Any] = [None] * n
    start = time.perf_counter()
    with _progress_bar(n, label, progress) as step:

        def finished(i: int, value: Any, k: int) -> None:
            out[i] = value
            step()
            if on_result is not None:
                on_result(i, value, k)
            else:
                log.info("%s %d done (%d/%d) after %.1f s", label, i, k, n,
                         time.perf_counter() - start)  # fmt: skip

        if scheduler is None and threads == 1:
            for i, args in enumerate(arguments):
                finished(i, func(*args), i + 1)
        else:
            _map_on_dask(func, arguments, threads, scheduler, killed, finished)
    return out


def _map_on_dask(func, arguments, threads, scheduler, killed, finished) -> None:
    """The Dask branch of :func:`map_tasks`: ``finished(i, value, k)`` as each task completes."""
    from distributed import KilledWorker, as_completed

    with dask_client(threads, scheduler) as client:
        futures = {client.submit(func, *args, pure=False): i for i, args in enumerate(arguments)}
        for k, future in enumerate(as_completed(futures), start=1):
            i = futures[future]
            try:
                value = future.result()
            except KilledWorker as exc:
                if killed is None:
                    raise
                value = killed(i, exc)
            finally:
                future.release()
            finished(i, value, k)


def task_mapper(
    threads: int, scheduler: str | None, logger: logging.Logger | None, label: str
) -> Callable[[Callable[..., Any], Sequence[tuple]], list[Any]]:
    """The ``map_fn(func, arguments)`` an experiment gets: :func:`map_tasks` with the job's
    workers, scheduler, log and label (the experiments' default is
    :func:`isostatic.experiments.serial_map`)."""
    return functools.partial(
        map_tasks, threads=threads, scheduler=scheduler, logger=logger, label=label
    )
