"""Script of the Snakemake rule pack_building: a thin call into
isostatic.workflow.jobs.pack_building."""

from isostatic.workflow.jobs.pack_building import pack_building_job
from isostatic.workflow.logs import logged_job


def main(sm) -> None:
    with logged_job(sm.log[0], "pack_building") as logger:
        pack_building_job(
            sm.params.seed,
            sm.output.png,
            sm.output.json,
            sizes=sm.params.sizes,
            n_packs=sm.params.n_packs,
            alpha=sm.params.alpha,
            force_tols=sm.params.force_tols,
            dphi_mins=sm.params.dphi_mins,
            threads=sm.threads,
            logger=logger,
        )


# The guard matters: with threads > 1 Dask's worker processes re-import this (main) module.
if __name__ == "__main__":
    main(snakemake)  # noqa: F821 - injected by Snakemake's script directive
