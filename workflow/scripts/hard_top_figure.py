"""Script of the Snakemake rule hard_top_figure (reads the three isotropic response stores)."""

from isostatic.workflow.config import SweepPoint
from isostatic.workflow.jobs.analyse import hard_top_job
from isostatic.workflow.logs import logged_job


def main(sm) -> None:
    point = SweepPoint(**sm.params.point)
    with logged_job(sm.log[0], f"hard_top_figure {point.id}"):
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
