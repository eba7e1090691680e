"""Script of the Snakemake rule respond: a thin call into isostatic.workflow.jobs.respond."""

from isostatic.workflow.jobs.respond import run_response_job


def main(sm) -> None:
    run_response_job(
        sm.params.point_id,
        sm.config,
        sm.input[0],
        sm.output[0],
        threads=sm.threads,
        log_path=sm.log[0],
    )


# The guard matters: Dask's worker processes are spawned and re-import this (main) module.
if __name__ == "__main__":
    main(snakemake)  # noqa: F821 - injected by Snakemake's script directive
