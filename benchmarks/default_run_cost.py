"""Per-rule cost of a workflow run, from the jobs' logs and the rules' ``benchmark:`` files.

    python benchmarks/default_run_cost.py [RESULTS_DIR] [--wall SECONDS] [--json OUT]

Every job's log (``RESULTS_DIR/logs/**/*.log``, default ``results``) names its rule on its first
line and ends with the CPU line of :func:`isostatic.workflow.logs.logged_job`: user + system
seconds of the job's process since it started (imports included) and of its finished child
processes (Dask workers); the log's first and last timestamps give its wall seconds (imports
and the interpreter's exit not included). Where a rule has a ``benchmark:`` file for the job
(``RESULTS_DIR/benchmarks/<same path>.tsv``), its CPU seconds (Snakemake's, which miss work in
child processes and can undercount a long single call) and largest resident memory are shown
beside. Prints a Markdown table sorted by CPU with the machine (``lscpu`` model, cores) and the
date; ``--wall`` adds the measured wall time of the whole run (e.g. from ``/usr/bin/time
snakemake --cores 2``). ``--json`` also writes the numbers.
"""

from __future__ import annotations

import argparse
import csv
import datetime as dt
import json
import os
import platform
import re
import subprocess
from collections import defaultdict
from pathlib import Path

_CPU = re.compile(r": CPU ([\d.]+) s since the process started")
_STAMP = re.compile(r"^(\d{4}-\d\d-\d\d \d\d:\d\d:\d\d,\d{3}) INFO (\S+)")


def _benchmark(path: Path) -> dict[str, float] | None:
    """CPU seconds and max RSS (MB) of a job's benchmark file (its last run), or None."""
    if not path.is_file():
        return None
    with open(path, encoding="utf-8") as fh:
        rows = list(csv.DictReader(fh, delimiter="\t"))
    if not rows:
        return None

    def number(key: str) -> float:
        value = rows[-1].get(key, "NA")
        return float(value) if value not in ("", "NA", "-") else 0.0

    return {"cpu_s": number("cpu_time"), "max_rss_mb": number("max_rss")}


def read_jobs(results: Path) -> dict[str, dict[str, float]]:
    """rule -> {"jobs", "wall_s", "cpu_s", "bench_jobs", "bench_cpu_s", "max_rss_mb"}."""
    out: dict[str, dict[str, float]] = defaultdict(lambda: dict.fromkeys(
        ("jobs", "wall_s", "cpu_s", "bench_jobs", "bench_cpu_s", "max_rss_mb"), 0.0))
    for log in sorted((results / "logs").rglob("*.log")):
        lines = log.read_text(encoding="utf-8").splitlines()
        starts = [i for i, line in enumerate(lines) if line.endswith(": started")]
        lines = lines[starts[-1]:] if starts else []  # a log appended to by reruns: the last
        stamps = [m for m in map(_STAMP.match, lines) if m]
        cpu = [m for m in map(_CPU.search, lines) if m]
        if not stamps or not cpu:
            continue  # not a job's log, or a job that did not finish
        t0, t1 = (dt.datetime.strptime(m.group(1), "%Y-%m-%d %H:%M:%S,%f")
                  for m in (stamps[0], stamps[-1]))  # fmt: skip
        rec = out[stamps[0].group(2).rstrip(":")]
        rec["jobs"] += 1
        rec["wall_s"] += (t1 - t0).total_seconds()
        rec["cpu_s"] += float(cpu[-1].group(1))
        tsv = log.relative_to(results / "logs").with_suffix(".tsv")
        bench = _benchmark(results / "benchmarks" / tsv)
        if bench is not None:
            rec["bench_jobs"] += 1
            rec["bench_cpu_s"] += bench["cpu_s"]
            rec["max_rss_mb"] = max(rec["max_rss_mb"], bench["max_rss_mb"])
    return dict(out)


def machine() -> str:
    """CPU model and core count of this machine."""
    model = platform.processor() or "unknown CPU"
    try:
        info = subprocess.run(["lscpu"], capture_output=True, text=True, check=False).stdout
        for line in info.splitlines():
            if line.startswith("Model name:"):
                model = line.split(":", 1)[1].strip()
    except OSError:
        pass
    return f"{model}, {os.cpu_count()} cores"


def table(rules: dict[str, dict[str, float]], wall: float | None) -> str:
    """The Markdown table, most CPU first, with a total row."""
    lines = [
        "| rule | jobs | wall s (logs, summed) | CPU s (logs: process and children) | "
        "CPU s (benchmark files: jobs) | max RSS MB |",
        "| --- | ---: | ---: | ---: | ---: | ---: |",
    ]
    for rule, r in sorted(rules.items(), key=lambda kv: -kv[1]["cpu_s"]):
        bench = (f"{r['bench_cpu_s']:.1f} ({r['bench_jobs']:.0f})" if r["bench_jobs"] else "-")
        rss = f"{r['max_rss_mb']:.0f}" if r["bench_jobs"] else "-"
        lines.append(f"| {rule} | {r['jobs']:.0f} | {r['wall_s']:.1f} | {r['cpu_s']:.1f} | "
                     f"{bench} | {rss} |")
    total = {k: sum(r[k] for r in rules.values()) for k in ("jobs", "wall_s", "cpu_s")}
    lines.append(f"| **all** | {total['jobs']:.0f} | {total['wall_s']:.1f} | "
                 f"{total['cpu_s']:.1f} | | |")
    if wall is not None:
        lines.append("")
        lines.append(f"Wall time of the whole run: {wall:.0f} s.")
    return "\n".join(lines)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("results", nargs="?", default="results", type=Path)
    parser.add_argument("--wall", type=float, default=None, help="measured wall seconds")
    parser.add_argument("--json", type=Path, default=None)
    args = parser.parse_args()
    rules = read_jobs(args.results)
    date = dt.datetime.now(dt.UTC).strftime("%Y-%m-%d")
    print(f"Machine: {machine()}; date {date}.\n")
    print(table(rules, args.wall))
    if args.json is not None:
        record = {"machine": machine(), "date": date, "wall_s": args.wall, "rules": rules}
        args.json.write_text(json.dumps(record, indent=1))


if __name__ == "__main__":
    main()
