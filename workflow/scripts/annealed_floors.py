"""Script of the Snakemake rule annealed_floors: a thin call into isostatic.workflow.jobs.annealing.

Everything (reading the isotropic ensemble stores, annealing floors from a few heights, choosing
among zero-null-space floors against sequential packs, JSON and figure) lives in
:func:`isostatic.workflow.jobs.annealing.run_annealing_job`. BLAS runs with one thread (the
Snakefile sets it for every job): the many small dense SVDs of the null-space count only contend
with threads.
"""

import dataclasses

from isostatic.forcing import ResponseSettings
from isostatic.workflow.jobs.annealing import run_annealing_job
from isostatic.workflow.logs import logged_job


def main(sm) -> None:
    forcings = int(sm.params.forcings_per_floor)
    responses = None
    if forcings > 0:
        settings = ResponseSettings(**dict(sm.params.response))
        responses = dataclasses.replace(settings, forcings=forcings)
    spacing = sm.params.start_spacing
    max_starts = sm.params.max_starts
    with logged_job(sm.log[0], "annealed_floors"):
        _run(sm, responses, spacing, max_starts)


def _run(sm, responses, spacing, max_starts) -> None:
    run_annealing_job(
        list(sm.input),
        sm.output.json,
        sm.output.figure,
        seed=int(sm.params.seed),
        steps=int(sm.params.steps),
        heights=[float(h) for h in sm.params.heights],
        n_reference=int(sm.params.n_reference),
        max_packs=int(sm.params.max_packs),
        log_path=sm.log[0],
        start_spacing=None if spacing is None else float(spacing),
        max_starts=None if max_starts is None else int(max_starts),
        repeats=int(sm.params.repeats),
        anneal_options=dict(sm.params.anneal_options),
        responses=responses,
        response_splits=int(sm.params.n_splits),
        response_figure_path=sm.output.responses,
    )


if __name__ == "__main__":
    main(snakemake)  # noqa: F821 - injected by Snakemake's script directive
