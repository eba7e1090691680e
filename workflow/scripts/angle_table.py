"""Script of the Snakemake rule angle_table (reads ensemble and response stores)."""

from isostatic.workflow.config import SweepPoint
from isostatic.workflow.jobs.analyse import angle_table_job
from isostatic.workflow.logs import logged_job


def main(sm) -> None:
    points = [SweepPoint(**record) for record in sm.params.points]
    with logged_job(sm.log[0], "angle_table") as logger:
        angle_table_job(
            points, list(sm.input.ensembles), list(sm.input.responses), list(sm.input.phi),
            sm.output.csv, sm.output.md, progress=logger.info,
        )  # fmt: skip


if __name__ == "__main__":
    main(snakemake)  # noqa: F821 - injected by Snakemake's script directive
