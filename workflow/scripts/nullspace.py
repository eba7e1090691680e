"""Script of the Snakemake rule null_space_statistics: a thin call into
isostatic.workflow.jobs.null_space.

Everything (reading the isotropic ensemble stores, straight floors every ``spacing`` diameters,
null vectors, fits, JSON and figures) lives in
:func:`isostatic.workflow.jobs.null_space.run_nullspace_job`.
BLAS runs with one thread (the Snakefile sets it for every job): many small dense SVDs only
contend with threads.
"""

from isostatic.workflow.jobs.null_space import run_nullspace_job
from isostatic.workflow.logs import logged_job


def main(sm) -> None:
    with logged_job(sm.log[0], "null_space_statistics"):
        run_nullspace_job(
            list(sm.input),
            sm.output.json,
            list(sm.output.figures),
            spacing=float(sm.params.spacing),
            max_packs=int(sm.params.max_packs),
            log_path=sm.log[0],
        )


if __name__ == "__main__":
    main(snakemake)  # noqa: F821 - injected by Snakemake's script directive
