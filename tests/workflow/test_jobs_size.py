"""The workflow's jobs stay I/O adapters: their size budget (the three-layer acceptance).

``isostatic.workflow.jobs`` reads inputs, calls one experiment and writes outputs; the
science lives in :mod:`isostatic.experiments`. A job module that grows past the budget is
where numerics creep back in.
"""

from __future__ import annotations

from pathlib import Path

JOBS = Path(__file__).resolve().parents[2] / "src" / "isostatic" / "workflow" / "jobs"
TOTAL_LINES = 1_500
MODULE_LINES = 170  # "about 150 per module"


def _lines(path: Path) -> int:
    return len(path.read_text(encoding="utf-8").splitlines())


def test_the_jobs_package_stays_within_its_line_budget():
    sizes = {p.name: _lines(p) for p in sorted(JOBS.glob("*.py"))}
    assert len(sizes) > 10  # the package was found
    assert sum(sizes.values()) <= TOTAL_LINES, f"jobs/ has {sum(sizes.values())} lines: {sizes}"
    long = {name: n for name, n in sizes.items() if n > MODULE_LINES}
    assert not long, f"job modules over {MODULE_LINES} lines: {long}"
