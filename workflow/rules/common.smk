# Named helpers shared by the rule files (paths, point subsets, input and params functions).
# The Snakefile defines CONFIG (validated once) and POINTS before including this file. Every
# config value a job uses reaches it through the params built here, so an edit re-runs
# exactly the jobs whose params change (Snakemake's params rerun trigger).

import dataclasses

from isostatic.forcing import ResponseSettings


# ------------------------------------------------------------------------------ point subsets
def points_of(*families):
    """Sweep points of the given families, in config order."""
    return [p for p in POINTS.values() if p.family in families]


RESPONSE_POINTS = points_of("sequential", "lattice")
ISOTROPIC_POINTS = points_of("isotropic")


def sweep_point(wildcards):
    """The SweepPoint of a job's {family}/{point} wildcards; an unknown id is an error."""
    point_id = f"{wildcards.family}/{wildcards.point}"
    if point_id not in POINTS:
        raise WorkflowError(
            f"{point_id!r} is not a sweep point of the config; known: {sorted(POINTS)}"
        )
    return POINTS[point_id]


def isotropic_point(wildcards):
    """The SweepPoint of an isotropic job's {point} wildcard."""
    return POINTS[f"isotropic/{wildcards.point}"]


# ------------------------------------------------------------------------------ paths
def ensemble_store(point):
    """Path of a sweep point's ensemble store."""
    return f"results/ensembles/{point.id}.zarr"


def response_store(point, experiment=None):
    """Path of a sweep point's response store: results/responses/{family}/{point}.zarr, or for
    an isotropic experiment (isotropic_floor, isotropic_ceiling, isotropic_hyperstatic_ceiling)
    results/responses/{experiment}/{point}.zarr."""
    if experiment is None:
        return f"results/responses/{point.id}.zarr"
    return f"results/responses/{experiment}/{point.name}.zarr"


def noise_inputs():
    """(label, response store) pairs of Fig. NoiseFunction: every isotropic point's floor store,
    and the sequential bidisperse points with an isotropic alpha (the paper compares packs of
    the same radius ratio); without such a point, the first sequential point."""
    seq = points_of("sequential")
    pairs = [
        (
            f"isotropic N={p.parameters['n_beads']} (floor, free top)",
            response_store(p, "isotropic_floor"),
        )
        for p in ISOTROPIC_POINTS
    ]
    alphas = {p.parameters["alpha"] for p in ISOTROPIC_POINTS}
    chosen = [
        p
        for p in seq
        if p.parameters["dispersity"] == "bidisperse" and p.parameters["alpha"] in alphas
    ] or seq[:1]
    pairs += [
        (
            f"sequential {p.parameters['dispersity']} alpha={p.parameters['alpha']:g} "
            f"N={p.parameters['n_beads']}",
            response_store(p),
        )
        for p in chosen
    ]
    return pairs


# ------------------------------------------------------------------------------ params
def point_record(wildcards):
    """The job's sweep point as a plain dict (SweepPoint(**record) rebuilds it)."""
    return sweep_point(wildcards).to_dict()


def isotropic_record(wildcards):
    """An isotropic job's sweep point as a plain dict."""
    return isotropic_point(wildcards).to_dict()


def n_packs(wildcards):
    """Packs to build for the job's family (ensemble.packs.<family>)."""
    return CONFIG["ensemble"]["packs"][wildcards.family]


def response_settings(wildcards):
    """The response settings of the job's family (response.*, forcings_per_pack) as a dict."""
    family = getattr(wildcards, "family", "isotropic")
    return dataclasses.asdict(ResponseSettings.from_config(CONFIG, family))


def family_response_settings(family):
    """The response settings of a family (response.*, forcings_per_pack) as a dict."""
    return dataclasses.asdict(ResponseSettings.from_config(CONFIG, family))
