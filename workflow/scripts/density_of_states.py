"""Script of the Snakemake rule density_of_states: a thin call into
isostatic.workflow.jobs.spectrum."""

from isostatic.workflow.config import SweepPoint
from isostatic.workflow.jobs.spectrum import density_of_states_job
from isostatic.workflow.logs import logged_job


def main(sm) -> None:
    point = SweepPoint(**sm.params.point)
    with logged_job(sm.log[0], f"density_of_states {point.id}"):
        density_of_states_job(
            point,
            sm.input[0],
            sm.output.data,
            sm.output.figure,
            n_packs=int(sm.params.n_packs),
            log_path=sm.log[0],
        )


if __name__ == "__main__":
    main(snakemake)  # noqa: F821 - injected by Snakemake's script directive
