"""Script of the Snakemake rule contact_swaps_isotropic (isostatic.workflow.jobs.contact_swaps)."""

from isostatic.workflow.jobs.contact_swaps import ISOTROPIC_EXPERIMENTS, run_isotropic_swaps
from isostatic.workflow.logs import logged_job


def main(sm) -> None:
    outputs = {name: sm.output[name] for name in ISOTROPIC_EXPERIMENTS}
    with logged_job(sm.log[0], f"contact_swaps_isotropic {sm.params.point_id}"):
        run_isotropic_swaps(sm.config, sm.input.ensemble, sm.input.target, outputs,
                            sm.output.swaps, threads=sm.threads, log_path=sm.log[0])  # fmt: skip


# The guard matters: Dask's worker processes are spawned and re-import this (main) module.
if __name__ == "__main__":
    main(snakemake)  # noqa: F821 - injected by Snakemake's script directive
