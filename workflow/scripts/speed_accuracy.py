"""Script of the Snakemake rule speed_accuracy: a thin call into
isostatic.workflow.jobs.solver_study (solver and null-space-count studies)."""

from isostatic.workflow.jobs.solver_study import speed_accuracy_job
from isostatic.workflow.logs import logged_job


def main(sm) -> None:
    keys = ("solvers_json", "solvers_png", "rank_json", "rank_png")
    with logged_job(sm.log[0], "speed_accuracy") as log:
        speed_accuracy_job(
            sm.params.seed, sm.params.sizes, sm.params.n_loads, {k: sm.output[k] for k in keys}, log
        )


if __name__ == "__main__":
    main(snakemake)  # noqa: F821 - injected by Snakemake
