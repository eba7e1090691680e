"""Script of the Snakemake rule build_ensemble: a thin call into isostatic.workflow.jobs.build.

Everything (seeding, Dask, failure bookkeeping, atomic store writing) lives in
:func:`isostatic.workflow.jobs.build.run_build_job`; this file only unpacks the ``snakemake`` object.
"""

from isostatic.workflow.jobs.build import run_build_job


def main(sm) -> None:
    run_build_job(
        sm.params.point_id,
        sm.config,
        sm.output[0],
        threads=sm.threads,
        log_path=sm.log[0],
    )


# The guard matters: Dask's worker processes are spawned and re-import this (main) module.
if __name__ == "__main__":
    main(snakemake)  # noqa: F821 - injected by Snakemake's script directive
