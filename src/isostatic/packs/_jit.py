"""Numba compilation of the pack builders' kernels: where the cache lives, and a line on compiling.

Every kernel is ``njit(cache=True)`` with its cache in a user cache directory, never in the source
tree (an installed package is often read-only, and a checkout should not fill with ``.nbi`` /
``.nbc`` files): ``$NUMBA_CACHE_DIR`` when the user set it, else
``$XDG_CACHE_HOME/isostatic/numba`` (``~/.cache/isostatic/numba`` without XDG_CACHE_HOME). The
directory is set for this package's kernels only (at decoration time), so other numba code in
the same process keeps numba's own default. A kernel that is neither compiled in this process
nor found in the cache prints one line to stderr before it compiles (numba compiles silently,
for tens of seconds on the first build of a fresh install). Processes that first use a kernel at
the same time compile it once: a lock file per kernel in the cache directory makes the others
wait, then load it from the cache.
"""

from __future__ import annotations

import contextlib
import fcntl
import os
import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

import numba
from numba.core import config

from isostatic.notices import notify

__all__ = ["cache_dir", "first_use", "njit"]

_ANNOUNCED: set[str] = set()


def cache_dir() -> Path:
    """The numba cache directory of this package's kernels.

    Returns
    -------
    pathlib.Path
        ``$NUMBA_CACHE_DIR`` if set, else ``$XDG_CACHE_HOME/isostatic/numba`` or
        ``~/.cache/isostatic/numba``.
    """
    user = os.environ.get("NUMBA_CACHE_DIR")
    if user:
        return Path(user)
    base = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
    return Path(base) / "isostatic" / "numba"


def njit(func: Callable | None = None, **options: Any) -> Any:
    """``numba.njit(cache=True, **options)(func)`` with its cache in :func:`cache_dir`.

    Used bare (``@njit``) or with numba options (``@njit(error_model="numpy")``). numba picks a
    function's cache location when the decorator runs (from ``numba.config.CACHE_DIR``), so the
    directory is set only around this call.
    """
    if func is None:
        return lambda f: njit(f, **options)
    saved = config.CACHE_DIR
    config.CACHE_DIR = str(cache_dir())
    try:
        return numba.njit(cache=True, **options)(func)
    finally:
        config.CACHE_DIR = saved


def _needs_compiling(kernel: Any) -> bool:
    """True when ``kernel`` has no compiled version in memory and none in its on-disk cache."""
    if kernel.signatures:
        return False
    try:
        # numba's FunctionCache: an empty index (missing, another numba version, or a stale
        # source stamp) means the first call compiles.
        return not kernel._cache._cache_file._load_index()
    except (AttributeError, OSError, EOFError, ValueError):
        return False  # no cache to inspect (numba internals changed): say nothing


@contextmanager
def first_use(kernel: Any, what: str, seconds: float) -> Iterator[None]:
    """Around a call of ``kernel``: on stderr, one line before it compiles and one after.

    Parameters
    ----------
    kernel : numba dispatcher
        The top-level kernel about to be called (its callees compile with it).
    what : str
        Its name for a reader, e.g. ``"the FIRE kernel"``.
    seconds : float
        Typical compile time on one core, quoted as ``~N s``.
    """
    if what in _ANNOUNCED or not _needs_compiling(kernel):
        yield
        return
    with _compile_lock(kernel):
        if not _needs_compiling(kernel):  # another process compiled it while this one waited
            yield
            return
        _ANNOUNCED.add(what)
        where = cache_dir()
        notify(f"isostatic: compiling {what} (first use, ~{seconds:.0f} s; cached in {where})")
        start = time.perf_counter()
        yield
        notify(f"isostatic: {what} compiled (first call {time.perf_counter() - start:.1f} s)")


@contextmanager
def _compile_lock(kernel: Any) -> Iterator[None]:
    """Hold an exclusive lock per kernel in :func:`cache_dir` around its first call.

    Processes that start at once (two build jobs of a fresh install, a cluster's workers) would
    each compile the kernel for tens of seconds; with the lock the first compiles and caches it,
    and the others wait, then load it from the cache. Where no lock can be had (a read-only
    cache directory, a file system without ``flock``) each process compiles, as numba alone does.
    """
    func = getattr(kernel, "py_func", kernel)
    name = f".{func.__module__}.{func.__qualname__}.compile.lock"
    try:
        directory = cache_dir()
        directory.mkdir(parents=True, exist_ok=True)
        fd = os.open(directory / name, os.O_RDWR | os.O_CREAT, 0o644)
    except OSError:
        yield
        return
    try:
        with contextlib.suppress(OSError):
            fcntl.flock(fd, fcntl.LOCK_EX)  # released when fd closes, or the process dies
        yield
    finally:
        os.close(fd)
