"""Script of the Snakemake rule light_cone_figure (reads one response store)."""

from isostatic.workflow.config import point_by_id, validate_config
from isostatic.workflow.jobs.analyse import light_cone_job


def main(sm) -> None:
    point = point_by_id(validate_config(sm.config), sm.params.point_id)
    light_cone_job(point, sm.input[0], sm.output.figure, sm.output.fit)


if __name__ == "__main__":
    main(snakemake)  # noqa: F821 - injected by Snakemake's script directive
