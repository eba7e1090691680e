"""Script of the Snakemake rule ensemble_size: a thin call into
isostatic.workflow.jobs.ensemble_size."""

from isostatic.workflow.jobs.ensemble_size import ensemble_size_job
from isostatic.workflow.logs import logged_job


def main(sm) -> None:
    with logged_job(sm.log[0], "ensemble_size") as logger:
        ensemble_size_job(
            sm.params.points,
            sm.params.seed,
            sm.output.png,
            sm.output.json,
            n_draws=sm.params.n_draws,
            n_bootstrap=sm.params.n_bootstrap,
            targets=sm.params.targets,
            logger=logger,
        )


if __name__ == "__main__":
    main(snakemake)  # noqa: F821 - injected by Snakemake's script directive
