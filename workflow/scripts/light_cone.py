"""Script of the Snakemake rule light_cone (reads one ensemble and one response store)."""

from isostatic.workflow.config import SweepPoint
from isostatic.workflow.jobs.analyse import light_cone_job
from isostatic.workflow.logs import logged_job


def main(sm) -> None:
    point = SweepPoint(**sm.params.point)
    with logged_job(sm.log[0], f"light_cone {point.id}"):
        light_cone_job(
            point, sm.input.ensemble, sm.input.responses, sm.output.phi, sm.output.light_cone,
            sm.output.fit, sm.output.response_map,
        )  # fmt: skip


if __name__ == "__main__":
    main(snakemake)  # noqa: F821 - injected by Snakemake's script directive
