"""Script of the Snakemake rule build_ensemble: a thin call into isostatic.workflow.jobs.build.

Everything (seeding, Dask, failure bookkeeping, atomic store writing) lives in
:func:`isostatic.workflow.jobs.build.run_build_job`; every value that shapes the store comes from
the rule's ``params``. ``dask.scheduler`` (where tasks run, not what they compute) is read from
the validated config.
"""

from isostatic.workflow.config import SweepPoint
from isostatic.workflow.jobs.build import run_build_job
from isostatic.workflow.logs import logged_job


def main(sm) -> None:
    point = SweepPoint(**sm.params.point)
    with logged_job(sm.log[0], f"build_ensemble {point.id}"):
        run_build_job(
            point,
            sm.output[0],
            n_packs=int(sm.params.n_packs),
            seed=int(sm.params.seed),
            max_failure_rate=float(sm.params.max_failure_rate),
            threads=sm.threads,
            log_path=sm.log[0],
            scheduler=sm.config["dask"]["scheduler"],
        )


# The guard matters: Dask's worker processes are spawned and re-import this (main) module.
if __name__ == "__main__":
    main(snakemake)  # noqa: F821 - injected by Snakemake's script directive
