"""Script of the Snakemake rule null_space_statistics: a thin call into
isostatic.workflow.jobs.null_space.

Everything (reading the isotropic ensemble stores, straight floors every ``spacing`` diameters,
null vectors, fits, JSON and figures) lives in
:func:`isostatic.workflow.jobs.null_space.run_nullspace_job`.
BLAS is limited to one thread before numpy is imported: the rule runs with ``threads: 1`` and
many small dense SVDs only contend with threads.
"""

import os

for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

from isostatic.workflow.jobs.null_space import run_nullspace_job  # noqa: E402
from isostatic.workflow.logs import logged_job  # noqa: E402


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
