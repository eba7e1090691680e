# Helpers shared by the rule files (the Snakefile defines CONFIG and POINTS before this).


def sweep_point(wildcards):
    """The SweepPoint of a job's {family}/{point} wildcards; an unknown id is an error."""
    point_id = f"{wildcards.family}/{wildcards.point}"
    if point_id not in POINTS:
        raise WorkflowError(
            f"{point_id!r} is not a sweep point of the config; known: {sorted(POINTS)}"
        )
    return POINTS[point_id]


def ensemble_store(point):
    """Path of a sweep point's ensemble store."""
    return f"results/ensembles/{point.id}.zarr"
