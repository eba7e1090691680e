"""Script of the Snakemake rules moduli and moduli_fit: thin calls into
isostatic.workflow.jobs.moduli."""

from isostatic.workflow.jobs.moduli import run_moduli_fit_job, run_moduli_job
from isostatic.workflow.logs import logged_job


def main(sm) -> None:
    with logged_job(sm.log[0], sm.rule):
        _run(sm)


def _run(sm) -> None:
    if sm.rule == "moduli":
        run_moduli_job(
            sm.input[0],
            sm.output[0],
            point_id=sm.params.point["id"],
            parameters=sm.params.point["parameters"],
            margin=sm.params.margin,
            log_path=sm.log[0],
        )
    elif sm.rule == "moduli_fit":
        run_moduli_fit_job(
            list(sm.input),
            sm.output.fit,
            sm.output.figure,
            n_bootstrap=sm.params.bootstrap,
            seed=sm.params.seed,
            log_path=sm.log[0],
        )
    else:  # pragma: no cover - only the two rules above use this script
        raise ValueError(f"workflow/scripts/moduli.py does not serve rule {sm.rule!r}")


if __name__ == "__main__":
    main(snakemake)  # noqa: F821 - injected by Snakemake's script directive
