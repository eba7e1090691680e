"""Which stores a core figure reads, decided from the sweep (kept out of the ``.smk`` files).

Fig. NoiseFunction compares the isotropic packs with sequential packs of the same radius ratio
(the paper's comparison); :func:`noise_inputs` lists its curves.
"""

from __future__ import annotations

from collections.abc import Sequence

from isostatic.workflow.config import SweepPoint

__all__ = ["noise_inputs"]


def noise_inputs(points: Sequence[SweepPoint]) -> list[tuple[str, str]]:
    """(label, response store) pairs of Fig. NoiseFunction.

    Every isotropic point's floor store, and the sequential bidisperse points with an isotropic
    alpha (the paper compares packs of the same radius ratio); without such a point, the first
    sequential point.
    """
    iso = [p for p in points if p.family == "isotropic"]
    seq = [p for p in points if p.family == "sequential"]
    pairs = [
        (
            f"isotropic N={p.parameters['n_beads']} (floor, free top)",
            f"results/responses/isotropic_floor/{p.name}.zarr",
        )
        for p in iso
    ]
    alphas = {p.parameters["alpha"] for p in iso}
    chosen = [
        p
        for p in seq
        if p.parameters["dispersity"] == "bidisperse" and p.parameters["alpha"] in alphas
    ] or seq[:1]
    pairs += [
        (
            f"sequential {p.parameters['dispersity']} alpha={p.parameters['alpha']:g} "
            f"N={p.parameters['n_beads']}",
            f"results/responses/{p.id}.zarr",
        )
        for p in chosen
    ]
    return pairs
