"""Annealed floors of the isotropic packs (issue 6, "Annealed floors"; paper Sec. IV.C).

For every doubly periodic isotropic pack and a few starting heights, :func:`anneal_floor`
anneals a floor path minimising dim null M. Per run the study records the start energy (dim null
M of the shortest once-wrapping start path at that height), the best energy, the number of
distinct zero-null-space floors, the acceptance rate and the wall time. For every pack with at
least one zero-null-space floor, :func:`choose_floor` picks among them (distinct floors of all
the pack's runs) by the lowest eigenvalues of D = M M^T against sequential packs of the same
size (``sequential(N, sqrt(N), 1.4)``, ``n_reference`` of them), and the chosen floor's null
space is verified to be 0 by a dense SVD (:func:`isostatic.mechanics.rank.rank_analysis`,
``method="dense"``).

Heights are given as fractions of the box height L_y (size independent); the run at fraction h
starts at ``y = h L_y``. Each run is seeded with
``derive_rng(seed, "annealing", N, pack, height_index)``; the reference sequential packs with
``derive_rng(seed, "annealing-reference", N, r)``. A run or a choice that fails records its
reason (``failure``) and never contributes numbers.
"""

from __future__ import annotations

import dataclasses
import json
import math
import os
import time
from collections.abc import Mapping, Sequence
from pathlib import Path

import numpy as np

from isostatic.floors.annealing import anneal_floor, choose_floor, lowest_eigenvalues
from isostatic.floors.paths import floor_from_path, floor_key
from isostatic.mechanics.rank import rank_analysis
from isostatic.network import ContactNetwork
from isostatic.plotting.annealing import plot_annealing
from isostatic.seeding import derive_rng
from isostatic.workflow.jsonfile import write_json_atomic

__all__ = ["AnnealRun", "AnnealingStudy", "PackChoice", "annealing_study", "run_annealing_job"]


def _mean(values) -> float:
    """Mean of the values, NaN when there are none."""
    v = list(values)
    return float(np.mean(v)) if v else float("nan")


@dataclasses.dataclass(frozen=True)
class AnnealRun:
    """One annealing run (one pack, one starting height).

    Attributes
    ----------
    n_beads : int
        Nominal N of the sweep point.
    pack : int
        Index of the pack within its size.
    height : float
        Starting height (mean diameters); ``height_fraction`` times L_y.
    height_fraction : float
    start_energy, best_energy : int
        dim null M of the start floor and the lowest met (-1 if the run failed).
    n_zero_floors : int
        Distinct floors with dim null M = 0 met by this run.
    steps : int
    acceptance_rate : float
    n_reduced, n_full : int
        Null-space counts by the reduced SVD and by the full fallback.
    band_size : int
    seconds : float
        Wall time of the run.
    energies : ndarray, shape (steps + 1,), int64
        Energy history (empty if the run failed).
    failure : str
        Empty, or the reason the run failed.
    counters_built : int
        Null-space counters (bands) the run built (:func:`isostatic.floors.annealing.anneal_floor`).
    """

    n_beads: int
    pack: int
    height: float
    height_fraction: float
    start_energy: int
    best_energy: int
    n_zero_floors: int
    steps: int
    acceptance_rate: float
    n_reduced: int
    n_full: int
    band_size: int
    seconds: float
    energies: np.ndarray
    failure: str = ""
    counters_built: int = 0

    def to_dict(self) -> dict:
        out = dataclasses.asdict(self)
        out["energies"] = [int(e) for e in self.energies]
        return out


@dataclasses.dataclass(frozen=True)
class PackChoice:
    """The floor chosen for one pack among its zero-null-space floors.

    Attributes
    ----------
    n_beads, pack : int
    n_candidates : int
        Distinct zero-null-space floors of all the pack's runs (at most ``max_candidates`` used).
    path : tuple of int
        The chosen floor path (empty on failure).
    eigenvalues : tuple of float
        Its lowest eigenvalues of D.
    distance : float
        RMS log distance of its eigenvalues from the reference.
    verified_null_dimension : int
        dim null M of the chosen floor by dense SVD (must be 0; -1 on failure).
    verified_method : str
    failure : str
    """

    n_beads: int
    pack: int
    n_candidates: int
    path: tuple
    eigenvalues: tuple
    distance: float
    verified_null_dimension: int
    verified_method: str
    failure: str = ""

    def to_dict(self) -> dict:
        return dataclasses.asdict(self)


@dataclasses.dataclass(frozen=True)
class AnnealingStudy:
    """All runs, choices and reference eigenvalues of :func:`annealing_study`.

    Attributes
    ----------
    runs : tuple of AnnealRun
    choices : tuple of PackChoice
    reference_eigenvalues : dict int -> ndarray (n_reference, k)
        Lowest eigenvalues of D of the sequential reference packs per N.
    parameters : dict
    """

    runs: tuple
    choices: tuple
    reference_eigenvalues: dict
    parameters: dict

    @property
    def sizes(self) -> list[int]:
        return sorted({r.n_beads for r in self.runs})

    def zero_fraction(self, n_beads: int) -> tuple[float, int]:
        """Fraction of successful (pack, height) starts of size N that reached a zero floor,
        and the number of such starts."""
        ok = [r for r in self.runs if r.n_beads == n_beads and not r.failure]
        if not ok:
            return float("nan"), 0
        return sum(r.n_zero_floors > 0 for r in ok) / len(ok), len(ok)

    def zero_floors_per_pack(self, n_beads: int) -> list[int]:
        """Distinct zero-null-space floors found in each pack of size N over all its starts."""
        ok = [r for r in self.runs if r.n_beads == n_beads and not r.failure]
        found = {c.pack: c.n_candidates for c in self.choices if c.n_beads == n_beads}
        return [int(found.get(p, 0)) for p in sorted({r.pack for r in ok})]

    def summary(self) -> dict:
        out = {}
        for n in self.sizes:
            ok = [r for r in self.runs if r.n_beads == n and not r.failure]
            frac, count = self.zero_fraction(n)
            packs = {r.pack for r in ok}
            packs_zero = {r.pack for r in ok if r.n_zero_floors > 0}
            out[str(n)] = {
                "starts": count,
                "failed_runs": sum(r.n_beads == n and bool(r.failure) for r in self.runs),
                "fraction_starts_zero": frac,
                "packs": len(packs),
                "packs_with_zero_floor": len(packs_zero),
                "mean_start_energy": _mean(r.start_energy for r in ok),
                "mean_best_energy": _mean(r.best_energy for r in ok),
                "mean_acceptance_rate": _mean(r.acceptance_rate for r in ok),
                "mean_seconds_per_run": _mean(r.seconds for r in ok),
                "chosen_floors_verified_zero": sum(
                    c.n_beads == n and c.verified_null_dimension == 0 for c in self.choices
                ),
                "fraction_packs_zero": len(packs_zero) / len(packs) if packs else float("nan"),
                "distinct_zero_floors_per_pack": self.zero_floors_per_pack(n),
            }
        return out

    def to_dict(self) -> dict:
        return {
            "parameters": dict(self.parameters),
            "summary": self.summary(),
            "runs": [r.to_dict() for r in self.runs],
            "choices": [c.to_dict() for c in self.choices],
            "reference_eigenvalues": {
                str(n): np.asarray(v).tolist() for n, v in self.reference_eigenvalues.items()
            },
        }


def _reference_eigenvalues(n_beads: int, n_reference: int, k: int, seed) -> np.ndarray:
    from isostatic.packs import sequential

    rows = []
    for r in range(n_reference):
        pack = sequential(
            n_beads,
            math.sqrt(n_beads),
            1.4,
            seed=derive_rng(seed, "annealing-reference", n_beads, r),
        )
        rows.append(lowest_eigenvalues(pack, k))
    return np.array(rows, dtype=np.float64)


def annealing_study(
    packs_by_N: Mapping[int, Sequence[ContactNetwork]],
    *,
    seed,
    steps: int = 500,
    heights: Sequence[float] = (0.0, 0.5),
    n_reference: int = 3,
    max_packs: int | None = None,
    n_eigenvalues: int = 6,
    max_candidates: int = 20,
    anneal_options: Mapping | None = None,
) -> AnnealingStudy:
    """Anneal floors of isotropic packs and choose among the zero-null-space floors.

    Parameters
    ----------
    packs_by_N : mapping int -> sequence of ContactNetwork
        Doubly periodic packs without boundary, by nominal N.
    seed : int
        Config seed; runs use ``derive_rng(seed, "annealing", N, pack, height_index)``.
    steps : int
        Annealing steps per run.
    heights : sequence of float in [0, 1)
        Starting heights as fractions of the box height L_y.
    n_reference : int
        Sequential reference packs per N for :func:`choose_floor`.
    max_packs : int, optional
        Use only the first ``max_packs`` packs of each size.
    n_eigenvalues : int
        k lowest eigenvalues of D compared.
    max_candidates : int
        At most this many zero floors per pack (first found) enter :func:`choose_floor`.
    anneal_options : mapping, optional
        Further keyword arguments of :func:`anneal_floor` (``band_half_width``, ...).

    Returns
    -------
    AnnealingStudy
    """
    if int(steps) != steps or steps < 1:
        raise ValueError(f"steps must be a positive integer; got steps={steps!r}")
    heights = tuple(float(h) for h in heights)
    if not heights or any(not (0.0 <= h < 1.0) for h in heights):
        raise ValueError(f"heights must be fractions of L_y in [0, 1); got heights={heights!r}")
    if int(n_reference) != n_reference or n_reference < 1:
        raise ValueError(f"n_reference must be a positive integer; got {n_reference!r}")
    if max_packs is not None and (int(max_packs) != max_packs or max_packs < 1):
        raise ValueError(f"max_packs must be a positive integer or None; got {max_packs!r}")
    if int(max_candidates) != max_candidates or max_candidates < 1:
        raise ValueError(f"max_candidates must be a positive integer; got {max_candidates!r}")
    options = dict(anneal_options or {})
    runs: list[AnnealRun] = []
    choices: list[PackChoice] = []
    references: dict[int, np.ndarray] = {}
    for n_nominal in sorted(packs_by_N):
        packs = list(packs_by_N[n_nominal])[: max_packs or None]
        for p_idx, net in enumerate(packs):
            floors: dict[tuple, np.ndarray] = {}
            for h_idx, frac in enumerate(heights):
                height = frac * float(net.box[1])
                rng = derive_rng(seed, "annealing", int(n_nominal), p_idx, h_idx)
                t0 = time.perf_counter()
                try:
                    res = anneal_floor(net, steps=steps, seed=rng, height=height, **options)
                except Exception as exc:  # recorded, never stored as a result
                    runs.append(
                        AnnealRun(
                            int(n_nominal), p_idx, height, frac, -1, -1, 0, int(steps),
                            float("nan"), 0, 0, 0, time.perf_counter() - t0,
                            np.zeros(0, np.int64), f"{type(exc).__name__}: {exc}",
                        )
                    )  # fmt: skip
                    continue
                seconds = time.perf_counter() - t0
                for path in res.zero_null_floors:
                    floors.setdefault(floor_key(net, path), path)
                runs.append(
                    AnnealRun(
                        n_beads=int(n_nominal),
                        pack=p_idx,
                        height=height,
                        height_fraction=frac,
                        start_energy=int(res.energies[0]),
                        best_energy=int(res.best_energy),
                        n_zero_floors=len(res.zero_null_floors),
                        steps=int(steps),
                        acceptance_rate=res.acceptance_rate,
                        n_reduced=res.n_reduced,
                        n_full=res.n_full,
                        band_size=res.band_size,
                        seconds=seconds,
                        energies=res.energies,
                        counters_built=res.counters_built,
                    )
                )
            if floors:
                if n_nominal not in references:
                    references[n_nominal] = _reference_eigenvalues(
                        int(n_nominal), int(n_reference), int(n_eigenvalues), seed
                    )
                choices.append(
                    _choose(int(n_nominal), p_idx, net, list(floors.values()), references,
                            max_candidates)
                )  # fmt: skip
    params = {
        "seed": seed if isinstance(seed, int) else repr(seed),
        "steps": int(steps),
        "height_fractions": list(heights),
        "n_reference": int(n_reference),
        "reference_builder": "sequential(N, sqrt(N), 1.4, bidisperse)",
        "max_packs": max_packs,
        "n_eigenvalues": int(n_eigenvalues),
        "max_candidates": int(max_candidates),
        "anneal_options": options,
    }
    return AnnealingStudy(tuple(runs), tuple(choices), references, params)


def _choose(n_nominal, p_idx, net, paths, references, max_candidates) -> PackChoice:
    # Floors met in succession differ by one move: spread the candidates over the whole list.
    pick = np.unique(np.linspace(0, len(paths) - 1, min(len(paths), max_candidates)).round())
    used = [paths[int(i)] for i in pick]
    try:
        candidates = [floor_from_path(net, p) for p in used]
        choice = choose_floor(candidates, references[n_nominal])
        check = rank_analysis(choice.network, method="dense")
    except Exception as exc:
        return PackChoice(
            n_nominal, p_idx, len(paths), (), (), float("nan"), -1, "",
            f"{type(exc).__name__}: {exc}",
        )  # fmt: skip
    dim = int(check.null_space_dimension)
    return PackChoice(
        n_beads=n_nominal,
        pack=p_idx,
        n_candidates=len(paths),
        path=tuple(int(i) for i in used[choice.index]),
        eigenvalues=tuple(float(e) for e in choice.eigenvalues[choice.index]),
        distance=float(choice.distances[choice.index]),
        verified_null_dimension=dim,
        verified_method=str(check.method),
        failure="" if dim == 0 else f"dense SVD finds dim null M = {dim}, not 0",
    )


def run_annealing_job(
    ensemble_paths: Sequence[str | os.PathLike],
    json_path: str | os.PathLike,
    figure_path: str | os.PathLike,
    *,
    seed: int,
    steps: int,
    heights: Sequence[float],
    n_reference: int,
    max_packs: int,
    log_path: str | os.PathLike | None = None,
) -> AnnealingStudy:
    """Read isotropic stores, run :func:`annealing_study`, write JSON (atomically) and figure.

    Packs whose ``info["status"]`` is not ``"isostatic"`` are skipped and counted.
    """
    from isostatic.workflow.stores import read_ensemble

    t0 = time.perf_counter()
    packs: dict[int, list[ContactNetwork]] = {}
    skipped: dict[str, int] = {}
    for path in ensemble_paths:
        for net in read_ensemble(path):
            n_nominal = int(net.info.get("n_beads", net.n_beads))
            if net.info.get("status", "isostatic") != "isostatic":
                skipped[str(n_nominal)] = skipped.get(str(n_nominal), 0) + 1
                continue
            packs.setdefault(n_nominal, []).append(net)
    study = annealing_study(
        packs,
        seed=seed,
        steps=steps,
        heights=heights,
        n_reference=n_reference,
        max_packs=max_packs,
    )
    out = study.to_dict()
    out["inputs"] = [str(p) for p in ensemble_paths]
    out["skipped_packs_not_isostatic"] = skipped
    out["seconds"] = time.perf_counter() - t0
    write_json_atomic(json_path, out)
    plot_annealing(study, figure_path)
    if log_path is not None:
        Path(log_path).parent.mkdir(parents=True, exist_ok=True)
        lines = [f"annealed floors: sizes {study.sizes}, {len(study.runs)} runs, "
                 f"{out['seconds']:.1f} s"]  # fmt: skip
        lines += [f"N={n}: {json.dumps(s)}" for n, s in out["summary"].items()]
        lines += [f"failed run N={r.n_beads} pack={r.pack}: {r.failure}"
                  for r in study.runs if r.failure]  # fmt: skip
        lines += [f"failed choice N={c.n_beads} pack={c.pack}: {c.failure}"
                  for c in study.choices if c.failure]  # fmt: skip
        Path(log_path).write_text("\n".join(lines) + "\n")
    return study
