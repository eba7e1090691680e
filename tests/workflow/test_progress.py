"""Progress of :func:`isostatic.workflow.tasks.map_tasks`: one log line per task at its completion
time (serial and on Dask), a tqdm bar on stderr when asked for, and the terminal rule."""

from __future__ import annotations

import io
import itertools
import re
import time
from datetime import datetime

import pytest

from isostatic.workflow.logs import job_logger
from isostatic.workflow.tasks import map_tasks, progress_enabled

STAMP = re.compile(r"^(\d{4}-\d\d-\d\d \d\d:\d\d:\d\d,\d{3}) INFO (.*)$")


def nap(seconds: float, value: int) -> int:
    """A task that takes ``seconds`` (module-level: picklable for Dask)."""
    time.sleep(seconds)
    return value


def _done_lines(path) -> list[tuple[datetime, str]]:
    lines = []
    for line in path.read_text(encoding="utf-8").splitlines():
        m = STAMP.match(line)
        assert m, f"log line without a timestamp: {line!r}"
        lines.append((datetime.strptime(m.group(1), "%Y-%m-%d %H:%M:%S,%f"), m.group(2)))
    return [(t, msg) for t, msg in lines if " done (" in msg]


def _assert_spread(stamps: list[datetime], min_gap: float) -> None:
    gaps = [(b - a).total_seconds() for a, b in itertools.pairwise(stamps)]
    assert all(g >= min_gap for g in gaps), f"tasks logged together, gaps {gaps}"


def test_serial_tasks_log_each_completion_when_it_happens(tmp_path):
    log = tmp_path / "job.log"
    with job_logger(log) as logger:
        out = map_tasks(nap, [(0.3, k) for k in range(4)], logger=logger, label="pack",
                        progress=False)  # fmt: skip
    assert out == [0, 1, 2, 3]
    lines = _done_lines(log)
    assert [msg.split(" after ")[0] for _, msg in lines] == [
        f"pack {k} done ({k + 1}/4)" for k in range(4)
    ]
    # Each line is written when its task ends (0.3 s apart), not all at the end of the map.
    _assert_spread([t for t, _ in lines], 0.25)
    elapsed = [float(msg.split(" after ")[1].removesuffix(" s")) for _, msg in lines]
    assert elapsed == sorted(elapsed) and elapsed[0] >= 0.25 and elapsed[-1] >= 1.15


def test_dask_tasks_log_each_completion_when_it_happens(tmp_path):
    log = tmp_path / "job.log"
    # Two workers; task k sleeps 0.1 + 1.2 k s, so they finish in input order >= 1 s apart.
    args = [(0.1 + 1.2 * k, k) for k in range(3)]
    with job_logger(log) as logger:
        out = map_tasks(nap, args, threads=2, logger=logger, label="task", progress=False)
    assert out == [0, 1, 2]
    lines = _done_lines(log)
    assert [msg.split(" after ")[0] for _, msg in lines] == [
        "task 0 done (1/3)",
        "task 1 done (2/3)",
        "task 2 done (3/3)",
    ]
    _assert_spread([t for t, _ in lines], 0.9)


def test_progress_bar_counts_tasks_on_stderr(capsys):
    map_tasks(nap, [(0.0, k) for k in range(3)], label="packs", progress=True)
    err = capsys.readouterr().err
    assert "packs" in err and "3/3" in err
    map_tasks(nap, [(0.0, k) for k in range(3)], label="quiet", progress=False)
    assert "quiet" not in capsys.readouterr().err


@pytest.mark.parametrize(
    ("env", "tty", "expected"),
    [("1", False, True), ("yes", False, True), ("0", True, False), (None, True, True),
     (None, False, False)],
)  # fmt: skip
def test_progress_follows_the_environment_then_the_terminal(monkeypatch, env, tty, expected):
    class Stream(io.StringIO):
        def isatty(self) -> bool:
            return tty

    monkeypatch.setattr("sys.stderr", Stream())
    if env is None:
        monkeypatch.delenv("ISOSTATIC_PROGRESS", raising=False)
    else:
        monkeypatch.setenv("ISOSTATIC_PROGRESS", env)
    assert progress_enabled() is expected
    assert progress_enabled(not expected) is (not expected)  # an explicit choice wins
