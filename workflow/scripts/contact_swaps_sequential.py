"""Script of the Snakemake rule contact_swaps_sequential (isostatic.workflow.jobs.contact_swaps)."""

from isostatic.workflow.jobs.contact_swaps import SEQUENTIAL_EXPERIMENTS, run_sequential_swaps
from isostatic.workflow.logs import logged_job


def main(sm) -> None:
    outputs = {name: sm.output[name] for name in SEQUENTIAL_EXPERIMENTS}
    with logged_job(sm.log[0], f"contact_swaps_sequential {sm.params.point_id}"):
        run_sequential_swaps(sm.config, sm.input[0], outputs, sm.output.swaps,
                             threads=sm.threads, log_path=sm.log[0])  # fmt: skip


# The guard matters: Dask's worker processes are spawned and re-import this (main) module.
if __name__ == "__main__":
    main(snakemake)  # noqa: F821 - injected by Snakemake's script directive
