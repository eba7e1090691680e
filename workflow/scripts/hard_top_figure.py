"""Script of the Snakemake rule hard_top_figure (reads the three isotropic response stores)."""

from isostatic.workflow.config import point_by_id, validate_config
from isostatic.workflow.jobs.analyse import hard_top_job


def main(sm) -> None:
    point = point_by_id(validate_config(sm.config), sm.params.point_id)
    hard_top_job(
        point,
        sm.input.ceiling,
        sm.input.floor,
        sm.output.figure,
        sm.output.fit,
        hyperstatic_path=sm.input.hyperstatic,
    )


if __name__ == "__main__":
    main(snakemake)  # noqa: F821 - injected by Snakemake's script directive
