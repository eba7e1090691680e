"""Script of the Snakemake rule cluster_pull: a thin call into
isostatic.workflow.jobs.cluster_pull."""

from isostatic.forcing import ResponseSettings
from isostatic.workflow.config import SweepPoint
from isostatic.workflow.jobs.cluster_pull import cluster_pull_job
from isostatic.workflow.logs import logged_job


def main(sm) -> None:
    point = SweepPoint(**sm.params.point)
    with logged_job(sm.log[0], f"cluster_pull {point.id}"):
        cluster_pull_job(
            point,
            sm.input.ensemble,
            dict(zip(sm.params.labels, sm.input.floors, strict=True)),
            sm.output.data,
            sm.output.figure,
            settings=ResponseSettings(**sm.params.settings),
            null_space=int(sm.params.null_space),
            packs=int(sm.params.packs),
            height_step=float(sm.params.height_step),
            require_cluster=bool(sm.params.require_cluster),
            log_path=sm.log[0],
        )


if __name__ == "__main__":
    main(snakemake)  # noqa: F821 - injected by Snakemake's script directive
