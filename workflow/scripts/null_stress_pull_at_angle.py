"""Snakemake rule pull_at_angle: a thin call into isostatic.workflow.jobs.pull_at_angle."""

from isostatic.experiments.null_stress import NullStressSettings
from isostatic.forcing import ResponseSettings
from isostatic.workflow.config import SweepPoint
from isostatic.workflow.jobs.pull_at_angle import run_pull_at_angle_job
from isostatic.workflow.logs import logged_job


def main(sm) -> None:
    settings = dict(sm.params.settings)
    settings["angles"] = tuple(settings["angles"])
    point = SweepPoint(**sm.params.point)
    with logged_job(sm.log[0], f"pull_at_angle {point.id}"):
        run_pull_at_angle_job(
            point,
            sm.input[0],
            {k: sm.output[k] for k in ("json", "figure")},
            settings=NullStressSettings(**settings),
            response=ResponseSettings(**sm.params.response),
            seed=int(sm.params.seed),
            threads=sm.threads,
            log_path=sm.log[0],
            scheduler=sm.config["dask"]["scheduler"],
        )


# The guard matters: Dask's worker processes are spawned and re-import this (main) module.
if __name__ == "__main__":
    main(snakemake)  # noqa: F821 - injected by Snakemake's script directive
