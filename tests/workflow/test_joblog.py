"""The per-job logger shared by the workflow's jobs."""

from __future__ import annotations

import logging

from isostatic.workflow.logs import job_logger


def test_job_logger_writes_appends_and_closes(tmp_path):
    path = tmp_path / "logs" / "job.log"
    with job_logger(path) as logger:
        logger.info("first")
        name = logger.name
        assert not logger.propagate
    with job_logger(path) as logger:
        logger.info("second")
        assert logger.name != name  # a fresh logger per job
    lines = path.read_text().splitlines()
    assert [line.split(" INFO ")[1] for line in lines] == ["first", "second"]
    assert name not in logging.Logger.manager.loggerDict  # nothing left behind


def test_a_job_body_writes_through_its_scripts_handler(tmp_path):
    # The script opens the rule log (logged_job) and the job body opens it again by path: one
    # handler, so every line is written once, in order, and the file is closed at the end.
    path = tmp_path / "rule.log"
    with job_logger(path) as outer:
        outer.info("started")
        with job_logger(str(path)) as inner:
            assert inner is outer and len(outer.handlers) == 1
            inner.info("working")
        outer.info("finished")
    with job_logger(path) as again:
        assert again is not outer
    lines = path.read_text().splitlines()
    assert [line.split(" INFO ")[1] for line in lines] == ["started", "working", "finished"]


def test_job_logger_passes_a_logger_through_and_propagates_without_a_file(caplog):
    given = logging.getLogger("isostatic.test.given")
    with job_logger(given) as logger:
        assert logger is given
    with caplog.at_level(logging.INFO), job_logger(None) as logger:
        logger.info("to the root logger")
    assert "to the root logger" in caplog.text


def test_library_notices_reach_the_rule_log_while_the_job_runs(tmp_path, capsys):
    # A numba compile notice (isostatic.notices) goes to stderr and, inside logged_job, to the
    # rule's log with a timestamp; after the job the listener is gone.
    from isostatic.notices import LISTENERS, notify
    from isostatic.workflow.logs import logged_job

    path = tmp_path / "rule.log"
    with logged_job(path, "job"):
        notify("isostatic: compiling the FIRE kernel (first use, ~9 s)")
    notify("isostatic: after the job")
    log = path.read_text()
    assert " INFO isostatic: compiling the FIRE kernel" in log
    assert "after the job" not in log and not LISTENERS
    assert "compiling the FIRE kernel" in capsys.readouterr().err


def test_a_finished_job_logs_its_cpu_seconds_with_its_child_processes(tmp_path):
    # The per-rule cost table reads this line for every job (benchmark files exist for some
    # rules only, and their CPU column misses work in child processes): a child that burns
    # about 0.3 CPU s inside the job must appear in the children's share.
    import re
    import subprocess
    import sys

    from isostatic.workflow.logs import cpu_seconds, logged_job

    before = cpu_seconds()[1]  # this test process may have had children already
    path = tmp_path / "rule.log"
    burn = "import time\nt = time.process_time()\nwhile time.process_time() - t < 0.3: pass"
    with logged_job(path, "job x"):
        subprocess.run([sys.executable, "-c", burn], check=True)
    lines = path.read_text().splitlines()
    assert lines[-1].endswith("job x: finished")
    m = re.search(r"job x: CPU ([\d.]+) s since the process started \(([\d.]+) s in this "
                  r"process, ([\d.]+) s in its finished child processes\)$", lines[-2])  # fmt: skip
    assert m, lines[-2]
    total, own, children = map(float, m.groups())
    assert children - before >= 0.25 and own > 0 and abs(total - own - children) <= 0.011
