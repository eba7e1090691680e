"""Script of the Snakemake rule respond_isotropic: a thin call into isostatic.workflow.jobs.respond."""

from isostatic.workflow.jobs.respond import run_isotropic_job


def main(sm) -> None:
    run_isotropic_job(
        sm.params.point_id,
        sm.config,
        sm.input[0],
        sm.output.floor,
        sm.output.ceiling,
        threads=sm.threads,
        log_path=sm.log[0],
        hyperstatic_path=sm.output.hyperstatic,
    )


# The guard matters: Dask's worker processes are spawned and re-import this (main) module.
if __name__ == "__main__":
    main(snakemake)  # noqa: F821 - injected by Snakemake's script directive
