"""Script of the Snakemake rule reproduction (reads result files only)."""

from isostatic.workflow.jobs.reproduction import reproduction_job
from isostatic.workflow.logs import logged_job


def main(sm) -> None:
    with logged_job(sm.log[0], "reproduction") as logger:
        results = reproduction_job(
            list(sm.params.studies), sm.output.md, sm.output.json, header=sm.params.header
        )
        for r in results:
            logger.info("%s: %s", r.item.name, r.status)


if __name__ == "__main__":
    main(snakemake)  # noqa: F821 - injected by Snakemake's script directive
