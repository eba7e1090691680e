"""Script of the Snakemake rule noise_function_figure (reads response stores)."""

from isostatic.workflow.jobs.analyse import noise_function_job
from isostatic.workflow.logs import logged_job


def main(sm) -> None:
    pairs = list(zip(sm.params.labels, list(sm.input), strict=True))
    with logged_job(sm.log[0], "noise_function_figure"):
        noise_function_job(
            pairs, sm.params.seed, sm.params.n_splits, sm.output.figure, sm.output.fit
        )


if __name__ == "__main__":
    main(snakemake)  # noqa: F821 - injected by Snakemake's script directive
