"""Script of the Snakemake rule contact_swaps_isotropic (isostatic.workflow.jobs.contact_swaps)."""

from isostatic.experiments.contact_swaps import ISOTROPIC_EXPERIMENTS, SwapSettings
from isostatic.forcing import ResponseSettings
from isostatic.workflow.config import SweepPoint
from isostatic.workflow.jobs.contact_swaps import run_isotropic_swaps
from isostatic.workflow.logs import logged_job


def main(sm) -> None:
    point = SweepPoint(**sm.params.point)
    outputs = {name: sm.output[name] for name in ISOTROPIC_EXPERIMENTS}
    with logged_job(sm.log[0], f"contact_swaps_isotropic {point.id}"):
        run_isotropic_swaps(
            point,
            SweepPoint(**sm.params.target_point),
            # The rule's contact_swaps section (its rerun trigger) is all SwapSettings reads.
            SwapSettings.from_config({"contact_swaps": dict(sm.params.swaps)}),
            ResponseSettings(**sm.params.settings),
            sm.input.ensemble,
            sm.input.target,
            outputs,
            sm.output.swaps,
            seed=int(sm.params.seed),
            max_failure_rate=float(sm.params.max_failure_rate),
            threads=sm.threads,
            log_path=sm.log[0],
            scheduler=sm.config["dask"]["scheduler"],
        )


# The guard matters: Dask's worker processes are spawned and re-import this (main) module.
if __name__ == "__main__":
    main(snakemake)  # noqa: F821 - injected by Snakemake's script directive
