"""Script of the Snakemake rule angle_table (reads ensemble and response stores)."""

from isostatic.workflow.config import point_by_id, validate_config
from isostatic.workflow.jobs.analyse import angle_table_job


def main(sm) -> None:
    config = validate_config(sm.config)
    points = [point_by_id(config, pid) for pid in sm.params.point_ids]
    angle_table_job(
        points, list(sm.input.ensembles), list(sm.input.responses), sm.output.csv, sm.output.md
    )


if __name__ == "__main__":
    main(snakemake)  # noqa: F821 - injected by Snakemake's script directive
