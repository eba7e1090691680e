"""Script of the Snakemake rule response_map (reads one ensemble and one response store)."""

from isostatic.workflow.config import SweepPoint
from isostatic.workflow.jobs.analyse import response_map_job
from isostatic.workflow.logs import logged_job


def main(sm) -> None:
    point = SweepPoint(**sm.params.point)
    with logged_job(sm.log[0], f"response_map {point.id}"):
        response_map_job(point, sm.input.ensemble, sm.input.responses, sm.output[0])


if __name__ == "__main__":
    main(snakemake)  # noqa: F821 - injected by Snakemake's script directive
