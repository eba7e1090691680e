"""benchmarks/default_run_cost.py, the per-rule cost table of a run: it reads every job's log
(rule, wall, CPU with child processes) and the benchmark files beside them."""

from __future__ import annotations

import importlib.util
from pathlib import Path

import pytest

from isostatic.workflow.logs import logged_job

SCRIPT = Path(__file__).resolve().parents[2] / "benchmarks" / "default_run_cost.py"


@pytest.fixture(scope="module")
def cost():
    spec = importlib.util.spec_from_file_location("default_run_cost", SCRIPT)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def _log(path: Path, text: str) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(text, encoding="utf-8")


def test_rules_jobs_cpu_and_the_benchmark_column_from_a_run(cost, tmp_path):
    results = tmp_path / "results"
    cpu = ("{r} {p}: CPU {c} s since the process started ({c} s in this process, 0.00 s in its "
           "finished child processes)")  # fmt: skip
    for point, seconds in (("a", "2.50"), ("b", "1.50")):
        _log(results / "logs" / "build" / f"{point}.log",
             f"2026-12-25 10:00:00,000 INFO build_ensemble {point}: started\n"
             f"2026-12-25 10:00:03,500 INFO {cpu.format(r='build_ensemble', p=point, c=seconds)}\n"
             f"2026-12-25 10:00:03,500 INFO build_ensemble {point}: finished\n")  # fmt: skip
    (results / "benchmarks" / "build").mkdir(parents=True)
    (results / "benchmarks" / "build" / "a.tsv").write_text(
        "s\th:m:s\tmax_rss\tmax_vms\tmax_uss\tmax_pss\tio_in\tio_out\tmean_load\tcpu_time\n"
        "3.9\t0:00:03\t120.5\t1\t1\t1\t0\t0\t50\t1.25\n", encoding="utf-8"
    )
    # A rerun appended to a log: the last run counts; a job that failed has no CPU line.
    _log(results / "logs" / "analyse" / "angle_table.log",
         "2026-12-25 09:00:00,000 INFO angle_table: started\n"
         "2026-12-25 09:00:09,000 INFO angle_table: finished\n"
         "2026-12-25 10:00:00,000 INFO angle_table: started\n"
         f"2026-12-25 10:00:02,000 INFO {cpu.format(r='angle_table', p='', c='1.75')}\n"
         "2026-12-25 10:00:02,000 INFO angle_table: finished\n")  # fmt: skip
    _log(results / "logs" / "relation" / "relation.log",
         "2026-12-25 10:00:00,000 INFO relation: started\n"
         "2026-12-25 10:00:05,000 ERROR relation: FAILED\n")  # fmt: skip
    rules = cost.read_jobs(results)
    assert set(rules) == {"build_ensemble", "angle_table"}
    build = rules["build_ensemble"]
    assert (build["jobs"], build["wall_s"], build["cpu_s"]) == (2, 7.0, 4.0)
    assert (build["bench_jobs"], build["bench_cpu_s"], build["max_rss_mb"]) == (1, 1.25, 120.5)
    assert (rules["angle_table"]["wall_s"], rules["angle_table"]["cpu_s"]) == (2.0, 1.75)
    text = cost.table(rules, 10.0)
    assert "| build_ensemble | 2 | 7.0 | 4.0 | 1.2 (1) | 120 |" in text  # 1.25 rounds to even
    assert "| angle_table | 1 | 2.0 | 1.8 | - | - |" in text
    assert "| **all** | 3 | 9.0 | 5.8 | | |" in text and "Wall time of the whole run: 10 s." in text


def test_the_script_reads_the_line_logged_job_writes(cost, tmp_path):
    path = tmp_path / "results" / "logs" / "moduli" / "p.log"
    with logged_job(path, "moduli isotropic/p"):
        pass
    rules = cost.read_jobs(tmp_path / "results")
    assert rules["moduli"]["jobs"] == 1 and rules["moduli"]["cpu_s"] > 0
