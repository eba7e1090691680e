"""Snakemake rule null_stress: a thin call into isostatic.workflow.jobs.null_stress."""

from isostatic.experiments.null_stress import NullStressSettings
from isostatic.forcing import ResponseSettings
from isostatic.workflow.config import SweepPoint
from isostatic.workflow.jobs.null_stress import run_null_stress_job
from isostatic.workflow.logs import logged_job


def main(sm) -> None:
    settings = dict(sm.params.settings)
    settings["angles"] = tuple(settings["angles"])
    with logged_job(sm.log[0], "null_stress"):
        run_null_stress_job(
            SweepPoint(**sm.params.sequential_point),
            SweepPoint(**sm.params.isotropic_point),
            sm.input.sequential,
            sm.input.isotropic,
            sm.input.moduli,
            sm.input.light_cone,
            {k: sm.output[k] for k in ("json", "store", "figure", "maps_figure")},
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
