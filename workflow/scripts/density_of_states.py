"""Script of the Snakemake rule density_of_states: a thin call into isostatic.workflow.jobs.spectrum."""

from isostatic.workflow.config import point_by_id, validate_config
from isostatic.workflow.jobs.spectrum import density_of_states_job


def main(sm) -> None:
    point = point_by_id(validate_config(sm.config), sm.params.point_id)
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
