"""Script of the Snakemake rule ensemble_size: a thin call into isostatic.workflow.jobs.ensemble_size."""

import logging

from isostatic.workflow.jobs.ensemble_size import ensemble_size_job


def main(sm) -> None:
    logging.basicConfig(filename=sm.log[0], level=logging.INFO, format="%(asctime)s %(message)s")
    ensemble_size_job(
        sm.params.points,
        sm.params.seed,
        sm.output.png,
        sm.output.json,
        n_draws=sm.params.n_draws,
        n_bootstrap=sm.params.n_bootstrap,
        targets=sm.params.targets,
        logger=logging.getLogger("ensemble_size"),
    )


if __name__ == "__main__":
    main(snakemake)  # noqa: F821 - injected by Snakemake's script directive
