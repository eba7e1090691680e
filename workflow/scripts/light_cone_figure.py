"""Script of the Snakemake rule light_cone_figure (reads one response store)."""

from isostatic.workflow.config import SweepPoint
from isostatic.workflow.jobs.analyse import light_cone_job
from isostatic.workflow.logs import logged_job


def main(sm) -> None:
    point = SweepPoint(**sm.params.point)
    with logged_job(sm.log[0], f"light_cone_figure {point.id}"):
        light_cone_job(point, sm.input[0], sm.output.figure, sm.output.fit)


if __name__ == "__main__":
    main(snakemake)  # noqa: F821 - injected by Snakemake's script directive
