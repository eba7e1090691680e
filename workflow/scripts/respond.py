"""Script of the Snakemake rule respond: a thin call into isostatic.workflow.jobs.respond."""

from isostatic.forcing import ResponseSettings
from isostatic.workflow.config import SweepPoint
from isostatic.workflow.jobs.respond import run_response_job
from isostatic.workflow.logs import logged_job


def main(sm) -> None:
    point = SweepPoint(**sm.params.point)
    with logged_job(sm.log[0], f"respond {point.id}"):
        run_response_job(
            point,
            sm.input[0],
            sm.output[0],
            settings=ResponseSettings(**sm.params.settings),
            seed=int(sm.params.seed),
            max_failure_rate=float(sm.params.max_failure_rate),
            threads=sm.threads,
            log_path=sm.log[0],
            scheduler=sm.config["dask"]["scheduler"],
        )


# The guard matters: Dask's worker processes are spawned and re-import this (main) module.
if __name__ == "__main__":
    main(snakemake)  # noqa: F821 - injected by Snakemake's script directive
