"""Annealed floors of the isotropic packs (issue 6, "Annealed floors"; paper Sec. IV.C).

For every doubly periodic isotropic pack and a few starting heights, :func:`anneal_floor`
anneals a floor path minimising dim null M. Per run the study records the start energy (dim null
M of the shortest once-wrapping start path at that height), the best energy, the number of
distinct zero-null-space floors, the acceptance rate and the wall time. For every pack with at
least one zero-null-space floor, :func:`choose_floor` picks among them (distinct floors of all
the pack's runs) by the lowest eigenvalues of D = M M^T against sequential packs of the same
size (``sequential(N, max(sqrt(N), minimum_width(1.4)), 1.4)``, ``n_reference`` of them), and
the chosen floor's null space is verified to be 0 by a dense SVD
(:func:`isostatic.mechanics.rank.rank_analysis`, ``method="dense"``).

Heights are given as fractions of the box height L_y (size independent); the run at fraction h
starts at ``y = h L_y``. Each run is seeded with
``derive_rng(seed, "annealing", N, pack, height_index)``; the reference sequential packs with
``derive_rng(seed, "annealing-reference", N, r)``. A run or a choice that fails records its
reason (``failure``) and never contributes numbers.

Starts: ``heights`` (fractions of L_y) or, with ``start_spacing`` (mean diameters), every
``start_spacing`` from y = 0 up the box (the paper's "variety of starting points"; at most
``max_starts`` of them, evenly spread). The run options (moves, schedule, restarts) are
``anneal_options`` (the config's ``annealing`` section).

Appendix B (paper Sec. GoodFloors): for every start height the straight floor
(:func:`isostatic.floors.cuts.floor_cut`) is counted too (``straight_null``, full rank; an
ambiguous count is recorded at its upper value and flagged). Per N the summary compares the
fraction of straight floors with no null vector with the paper's ``(1 - alpha)^l`` and the
Poisson ``exp(-alpha l)``, with ``l = L_x`` (the straight floor's length in mean diameters) and
``alpha`` = mean straight-floor null dimension / L_x (the per-length rate; the paper ~0.3),
and the distinct zero floors found per pack with the estimate
``E_0 = 3 sqrt(2 / (pi l)) 2^l (1 - alpha)^l`` of how many exist (same l and alpha).

Eigenvalue criterion: the chosen floor minimises the RMS over the k lowest eigenvalues of D of
``ln(lambda / lambda_ref)``, lambda_ref the geometric mean over the reference sequential packs;
the summary gives it per N beside the same distance of each reference pack from that mean (the
scatter among sequential packs themselves, the yardstick of "similar").

Responses (paper Sec. IV.C, last paragraph): on every chosen floor (free top, frame of
:func:`isostatic.floors.paths.floor_frame`) and on the straight floor cut at the same mean
height of the same pack, ``forcings`` unit downward (cluster) forces on interior beads
(:func:`isostatic.observables.realisations.pack_responses`, the isotropic response settings);
the JSON keeps the mean G_y profiles at ``depth`` and the noise function c(N_R) of both.

Pure and in memory: :func:`annealing_study` takes networks and returns an :class:`AnnealingStudy`;
:mod:`isostatic.workflow.jobs.annealing` reads the stores and writes the JSON and figures.
"""

from __future__ import annotations

import dataclasses
import math
import time
from collections.abc import Callable, Mapping, Sequence

import numpy as np

from isostatic.errors import IsostaticError
from isostatic.floors.annealing import anneal_floor, choose_floor, lowest_eigenvalues
from isostatic.floors.cuts import floor_cut
from isostatic.floors.null_count import upper_null_dimension
from isostatic.floors.paths import floor_frame, floor_from_path, floor_key
from isostatic.forcing import ResponseSettings, choose_forcings, forcing_candidates
from isostatic.mechanics.matrices import contact_matrix
from isostatic.mechanics.rank import rank_analysis
from isostatic.mechanics.solvers import structural_rank
from isostatic.network import ContactNetwork
from isostatic.observables.noise import noise_function
from isostatic.observables.realisations import common_x_range, pack_responses
from isostatic.seeding import derive_rng

# Numerical failures a run, a choice or a response records instead of stopping the study.
_RECORDED = (IsostaticError, ValueError, ArithmeticError, np.linalg.LinAlgError, RuntimeError)

__all__ = [
    "AnnealRun",
    "AnnealingStudy",
    "PackChoice",
    "annealing_study",
    "isostatic_packs_by_size",
    "start_heights",
]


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
        Steps taken (``stop_after_zero`` may end a run before the steps asked for).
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
    cpu_seconds : float
        Process CPU time of the run (the machine is shared: the budget is core time).
    first_zero_step : int
        Step of the first zero-null-space floor (-1: none).
    n_ambiguous : int
        Floors whose count was ambiguous, counted at their upper value.
    restarts : int
        Returns to the best floor (``restart_after``).
    straight_null : int
        dim null M of the straight floor cut at the start height (-1 if it could not be
        counted); ``straight_ambiguous``: that count was ambiguous and is the upper value.
    straight_length : float
        Its length L_x (mean diameters).
    n_nongeneric : int
        Structural zeros the rank rule found null vectors in (``energy="structural"``).
    repeat : int
        Which of the ``repeats`` runs from this start height (the straight floor is counted
        on repeat 0 only: ``straight_null`` is -1 on the others).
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
    cpu_seconds: float = float("nan")
    first_zero_step: int = -1
    n_ambiguous: int = 0
    restarts: int = 0
    straight_null: int = -1
    straight_ambiguous: bool = False
    straight_length: float = float("nan")
    repeat: int = 0
    n_nongeneric: int = 0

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
        Empty, or why no floor was chosen (a candidate with null vectors by the dense SVD
        fails the choice; one whose smallest singular value lies in the package rule's
        ambiguity band does not, see ``verified_verdict``).
    candidate_distances : tuple of float
        The distance of every candidate compared (the chosen one is the smallest).
    floor_height : float
        Mean height of the chosen floor's beads (mean diameters, pack frame).
    verified_s_min_relative : float
        Smallest singular value of the chosen floor's M over s_max (dense SVD).
    verified_verdict : str
        ``"zero"``, or ``"ambiguous"``: invertible, but its smallest singular value lies within
        ``GAP_FACTOR`` above the rank tolerance (the zero floors at N = 1,024, ~2e-10 s_max).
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
    candidate_distances: tuple = ()
    floor_height: float = float("nan")
    verified_s_min_relative: float = float("nan")
    verified_verdict: str = ""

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
    responses : dict str -> dict
        Per N (string key): the annealed- and straight-floor responses (module docstring);
        empty when responses were not asked for or no floor was chosen.
    """

    runs: tuple
    choices: tuple
    reference_eigenvalues: dict
    parameters: dict
    responses: dict = dataclasses.field(default_factory=dict)

    @property
    def sizes(self) -> list[int]:
        return sorted({r.n_beads for r in self.runs})

    def _ok(self, n_beads: int) -> list[AnnealRun]:
        return [r for r in self.runs if r.n_beads == n_beads and not r.failure]

    def zero_fraction(self, n_beads: int) -> tuple[float, int]:
        """Fraction of successful (pack, height) starts of size N that reached a zero floor,
        and the number of such starts."""
        ok = self._ok(n_beads)
        if not ok:
            return float("nan"), 0
        return sum(r.n_zero_floors > 0 for r in ok) / len(ok), len(ok)

    def zero_floors_per_pack(self, n_beads: int) -> list[int]:
        """Distinct zero-null-space floors found in each pack of size N over all its starts."""
        ok = self._ok(n_beads)
        found = {c.pack: c.n_candidates for c in self.choices if c.n_beads == n_beads}
        return [int(found.get(p, 0)) for p in sorted({r.pack for r in ok})]

    def success_per_core_minute(self, n_beads: int) -> float:
        """Starts that reached a zero floor per CPU minute of annealing (NaN without runs)."""
        ok = self._ok(n_beads)
        cpu = sum(r.cpu_seconds for r in ok) / 60.0
        return sum(r.n_zero_floors > 0 for r in ok) / cpu if cpu > 0 else float("nan")

    def appendix_b(self, n_beads: int) -> dict:
        """Straight-floor statistics against the paper's counting argument (module docstring)."""
        ok = [r for r in self._ok(n_beads) if r.straight_null >= 0]
        if not ok:
            return {"straight_floors": 0}
        dims = np.array([r.straight_null for r in ok], dtype=np.float64)
        length = float(np.mean([r.straight_length for r in ok]))
        alpha = float(dims.mean() / length)
        p0 = float(np.mean(dims == 0))
        found = self.zero_floors_per_pack(n_beads)
        ln_e0 = (
            math.log(3.0 * math.sqrt(2.0 / (math.pi * length)))
            + length * math.log(2.0)
            + (length * math.log1p(-alpha) if alpha < 1 else -math.inf)
        )
        return {
            "straight_floors": len(ok),
            "straight_ambiguous": int(sum(r.straight_ambiguous for r in ok)),
            "l_definition": "l = L_x, the straight floor's length in mean diameters",
            "l": length,
            "alpha_per_diameter": alpha,
            "mean_straight_null": float(dims.mean()),
            "variance_straight_null": float(dims.var(ddof=1)) if dims.size > 1 else float("nan"),
            "p_no_null_measured": p0,
            "p_no_null_binomial": float((1.0 - alpha) ** length) if alpha < 1 else 0.0,
            "p_no_null_poisson": float(math.exp(-alpha * length)),
            "E0_estimate": float(math.exp(ln_e0)),
            "E0_definition": "3 sqrt(2 / (pi l)) 2^l (1 - alpha)^l",
            "zero_floors_found_per_pack": found,
            "median_zero_floors_found": float(np.median(found)) if found else float("nan"),
        }

    def eigenvalue_criterion(self, n_beads: int) -> dict:
        """How close the chosen floors' lowest eigenvalues of D get to the sequential packs'."""
        chosen = [c for c in self.choices if c.n_beads == n_beads and not c.failure]
        ref = self.reference_eigenvalues.get(n_beads)
        out = {
            "criterion": "min over candidates of RMS_k ln(lambda_k / lambda_ref_k), lambda_ref "
            "the geometric mean of the reference sequential packs",
            "chosen_distances": [c.distance for c in chosen],
            "median_chosen_distance": _median(c.distance for c in chosen),
            "median_candidate_distance": _median(d for c in chosen for d in c.candidate_distances),
        }
        if ref is not None and len(ref) > 1:
            lr = np.log(np.asarray(ref))
            spread = np.sqrt(np.mean((lr - lr.mean(axis=0)) ** 2, axis=1))
            out["reference_spread"] = [float(v) for v in spread]
            out["median_reference_spread"] = float(np.median(spread))
        return out

    def summary(self) -> dict:
        out = {}
        for n in self.sizes:
            ok = self._ok(n)
            frac, count = self.zero_fraction(n)
            packs = {r.pack for r in ok}
            packs_zero = {r.pack for r in ok if r.n_zero_floors > 0}
            firsts = [r.first_zero_step for r in ok if r.first_zero_step >= 0]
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
                "mean_cpu_seconds_per_run": _mean(r.cpu_seconds for r in ok),
                "success_per_core_minute": self.success_per_core_minute(n),
                "median_first_zero_step": _median(firsts),
                "ambiguous_counts": int(sum(r.n_ambiguous for r in ok)),
                "verified_structural_zeros": int(sum(r.n_full for r in ok))
                if self.parameters.get("anneal_options", {}).get("energy") == "structural"
                else 0,
                "nongeneric_structural_zeros": int(sum(r.n_nongeneric for r in ok)),
                "chosen_floors_verified_zero": sum(
                    c.n_beads == n and c.verified_null_dimension == 0 for c in self.choices
                ),
                "chosen_floors_ambiguous": sum(
                    c.n_beads == n and c.verified_verdict == "ambiguous" for c in self.choices
                ),
                "chosen_s_min_relative": [
                    c.verified_s_min_relative
                    for c in self.choices
                    if c.n_beads == n and not c.failure
                ],
                "fraction_packs_zero": len(packs_zero) / len(packs) if packs else float("nan"),
                "distinct_zero_floors_per_pack": self.zero_floors_per_pack(n),
                "appendix_b": self.appendix_b(n),
                "eigenvalue_criterion": self.eigenvalue_criterion(n),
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
            "responses": self.responses,
        }


def _median(values) -> float:
    v = list(values)
    return float(np.median(v)) if v else float("nan")


def _reference_eigenvalues(n_beads: int, n_reference: int, k: int, seed) -> np.ndarray:
    from isostatic.packs import minimum_width, sequential

    # sqrt(N) as the sweep's width rule, but never below the builder's minimum (N < 49 at 1.4).
    width = max(math.sqrt(n_beads), minimum_width(1.4))
    rows = []
    for r in range(n_reference):
        pack = sequential(
            n_beads,
            width,
            1.4,
            seed=derive_rng(seed, "annealing-reference", n_beads, r),
        )
        rows.append(lowest_eigenvalues(pack, k))
    return np.array(rows, dtype=np.float64)


def start_heights(box_height: float, *, fractions=None, spacing=None, max_starts=None) -> list:
    """Start heights (mean diameters): fractions of L_y, or every ``spacing`` up the box.

    With ``spacing``, ``floor(L_y / spacing)`` heights ``0, spacing, 2 spacing, ...``; when
    ``max_starts`` is smaller, that many of them evenly spread over the box.
    """
    if spacing is None:
        return [float(f) * box_height for f in fractions]
    if not (spacing > 0 and math.isfinite(spacing)):
        raise ValueError(f"start_spacing must be finite and positive; got {spacing!r}")
    count = max(1, int(box_height // spacing))
    heights = [q * spacing for q in range(count)]
    if max_starts is not None and count > max_starts:
        pick = np.linspace(0, count, int(max_starts), endpoint=False).astype(int)
        heights = [heights[i] for i in pick]
    return heights


def _straight_count(net: ContactNetwork, height: float, energy: str = "exact") -> tuple[int, bool]:
    """dim null M of the straight floor cut at ``height`` (upper value when ambiguous).

    With ``energy="structural"`` the structural deficiency, as the annealing counts (an SVD of a
    straight floor with ~15 null vectors fell back to a dense 3,900-square SVD at N = 2,048).
    """
    cut = floor_cut(net, height)
    if energy == "structural":
        matrix = contact_matrix(cut)
        return int(matrix.shape[1] - structural_rank(matrix)), False
    ra = rank_analysis(cut)
    if ra.ambiguous:
        return upper_null_dimension(cut), True
    return int(ra.null_space_dimension), False


def _check_arguments(
    steps, heights, start_spacing, n_reference, max_packs, max_candidates, max_starts, repeats
) -> None:
    """Refuse what :func:`annealing_study` cannot run (messages name the argument)."""
    if int(steps) != steps or steps < 1:
        raise ValueError(f"steps must be a positive integer; got steps={steps!r}")
    if start_spacing is None and (not heights or any(not (0.0 <= h < 1.0) for h in heights)):
        raise ValueError(f"heights must be fractions of L_y in [0, 1); got heights={heights!r}")
    if int(n_reference) != n_reference or n_reference < 1:
        raise ValueError(f"n_reference must be a positive integer; got {n_reference!r}")
    if max_packs is not None and (int(max_packs) != max_packs or max_packs < 1):
        raise ValueError(f"max_packs must be a positive integer or None; got {max_packs!r}")
    if int(max_candidates) != max_candidates or max_candidates < 1:
        raise ValueError(f"max_candidates must be a positive integer; got {max_candidates!r}")
    if max_starts is not None and (int(max_starts) != max_starts or max_starts < 1):
        raise ValueError(f"max_starts must be a positive integer or None; got {max_starts!r}")
    if isinstance(repeats, bool) or int(repeats) != repeats or repeats < 1:
        raise ValueError(f"repeats must be a positive integer; got repeats={repeats!r}")


@dataclasses.dataclass(frozen=True)
class _Start:
    """One start of a pack: where it starts and its straight-floor count (Appendix B)."""

    n_beads: int
    pack: int
    height_index: int
    height: float
    height_fraction: float
    straight_null: int
    straight_ambiguous: bool


def _anneal_once(net, start: _Start, rep: int, steps, seed, options) -> tuple[AnnealRun, list]:
    """One annealing run from ``start`` (repeat ``rep``): its record and its zero floors."""
    identity = (start.n_beads, start.pack, start.height_index) + ((rep,) if rep else ())
    rng = derive_rng(seed, "annealing", *identity)
    t0, c0 = time.perf_counter(), time.process_time()
    try:
        res = anneal_floor(net, steps=steps, seed=rng, height=start.height, **options)
    except _RECORDED as exc:  # recorded, never stored as a result
        failed = AnnealRun(
            start.n_beads, start.pack, start.height, start.height_fraction, -1, -1, 0,
            int(steps), float("nan"), 0, 0, 0, time.perf_counter() - t0,
            np.zeros(0, np.int64), f"{type(exc).__name__}: {exc}",
            cpu_seconds=time.process_time() - c0,
        )  # fmt: skip
        return failed, []
    seconds, cpu = time.perf_counter() - t0, time.process_time() - c0
    run = AnnealRun(
        n_beads=start.n_beads,
        pack=start.pack,
        height=start.height,
        height_fraction=start.height_fraction,
        start_energy=int(res.energies[0]),
        best_energy=int(res.best_energy),
        n_zero_floors=len(res.zero_null_floors),
        steps=int(res.energies.size - 1),  # fewer with stop_after_zero
        acceptance_rate=res.acceptance_rate,
        n_reduced=res.n_reduced,
        n_full=res.n_full,
        band_size=res.band_size,
        seconds=seconds,
        energies=res.energies,
        counters_built=res.counters_built,
        cpu_seconds=cpu,
        first_zero_step=int(res.first_zero_step),
        n_ambiguous=int(res.n_ambiguous),
        restarts=int(res.restarts),
        straight_null=int(start.straight_null) if rep == 0 else -1,
        straight_ambiguous=bool(start.straight_ambiguous),
        straight_length=float(net.box[0]),
        repeat=rep,
        n_nongeneric=int(res.n_nongeneric),
    )
    return run, list(res.zero_null_floors)


def _anneal_pack(net, n_nominal, p_idx, hs, steps, seed, options, count_straight, repeats):
    """Every run of one pack: (runs, distinct zero floors keyed by :func:`floor_key`)."""
    runs: list[AnnealRun] = []
    floors: dict[tuple, np.ndarray] = {}
    for h_idx, height in enumerate(hs):
        straight, straight_amb = -1, False
        if count_straight:
            try:
                straight, straight_amb = _straight_count(
                    net, height, options.get("energy", "exact")
                )
            except _RECORDED:
                straight = -1
        start = _Start(int(n_nominal), p_idx, h_idx, height, height / float(net.box[1]),
                       straight, straight_amb)  # fmt: skip
        for rep in range(int(repeats)):
            run, zero_floors = _anneal_once(net, start, rep, steps, seed, options)
            runs.append(run)
            for path in zero_floors:
                floors.setdefault(floor_key(net, path), path)
    return runs, floors


def _study_parameters(
    seed, steps, heights, start_spacing, max_starts, n_reference, max_packs, n_eigenvalues,
    max_candidates, repeats, options, responses,
) -> dict:  # fmt: skip
    """The JSON-ready parameters record of an :class:`AnnealingStudy`."""
    return {
        "seed": seed if isinstance(seed, int) else repr(seed),
        "steps": int(steps),
        "height_fractions": list(heights) if start_spacing is None else None,
        "start_spacing": start_spacing,
        "max_starts": max_starts,
        "n_reference": int(n_reference),
        "reference_builder": "sequential(N, max(sqrt(N), minimum_width(1.4)), 1.4, bidisperse)",
        "max_packs": max_packs,
        "n_eigenvalues": int(n_eigenvalues),
        "max_candidates": int(max_candidates),
        "repeats": int(repeats),
        "anneal_options": options,
        "responses": None if responses is None else dataclasses.asdict(responses),
    }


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
    start_spacing: float | None = None,
    max_starts: int | None = None,
    count_straight: bool = True,
    responses: ResponseSettings | None = None,
    response_splits: int = 25,
    repeats: int = 1,
    progress: Callable[[str], None] | None = None,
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
        Starting heights as fractions of the box height L_y (ignored with ``start_spacing``).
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
    start_spacing : float, optional
        Start every ``start_spacing`` mean diameters up the box (:func:`start_heights`).
    max_starts : int, optional
        At most this many starts per pack with ``start_spacing``.
    count_straight : bool
        Count the straight floor at every start height (Appendix B statistics).
    responses : ResponseSettings, optional
        When given, responses on the chosen floors and on straight floors (module docstring).
    response_splits : int
        Random splits of the noise function.
    repeats : int
        Independent runs (own seeds) from every start height; repeat 0 keeps the seed of a
        single run, ``derive_rng(seed, "annealing", N, pack, height_index)``, repeat r > 0 adds
        r to the identity.
    progress : callable, optional
        Called with one line after each pack's runs (the workflow logs it with a timestamp).

    Returns
    -------
    AnnealingStudy
    """
    heights = tuple(float(h) for h in heights)
    _check_arguments(steps, heights, start_spacing, n_reference, max_packs, max_candidates,
                     max_starts, repeats)  # fmt: skip
    options = dict(anneal_options or {})
    runs: list[AnnealRun] = []
    choices: list[PackChoice] = []
    references: dict[int, np.ndarray] = {}
    chosen_nets: dict[int, list] = {}
    for n_nominal in sorted(packs_by_N):
        packs = list(packs_by_N[n_nominal])[: max_packs or None]
        for p_idx, net in enumerate(packs):
            hs = start_heights(
                float(net.box[1]), fractions=heights, spacing=start_spacing, max_starts=max_starts
            )
            pack_runs, floors = _anneal_pack(
                net, n_nominal, p_idx, hs, steps, seed, options, count_straight, repeats
            )
            runs.extend(pack_runs)
            if progress is not None:
                progress(
                    f"N = {n_nominal}: pack {p_idx + 1} of {len(packs)} annealed "
                    f"({len(pack_runs)} runs, {len(floors)} zero-null-space floors)"
                )
            if not floors:
                continue
            if n_nominal not in references:
                references[n_nominal] = _reference_eigenvalues(
                    int(n_nominal), int(n_reference), int(n_eigenvalues), seed
                )
            choice = _choose(
                int(n_nominal), p_idx, net, list(floors.values()), references, max_candidates
            )
            choices.append(choice)
            if not choice.failure:
                chosen_nets.setdefault(int(n_nominal), []).append((p_idx, net, choice))
    params = _study_parameters(seed, steps, heights, start_spacing, max_starts, n_reference,
                               max_packs, n_eigenvalues, max_candidates, repeats, options,
                               responses)  # fmt: skip
    out_responses = {}
    if responses is not None:
        for n_nominal, items in chosen_nets.items():
            out_responses[str(n_nominal)] = _responses(
                n_nominal, items, responses, seed, response_splits
            )
    return AnnealingStudy(tuple(runs), tuple(choices), references, params, out_responses)


def isostatic_packs_by_size(
    networks: Sequence[ContactNetwork],
) -> tuple[dict[int, list[ContactNetwork]], dict[str, int]]:
    """Group packs by nominal N (``info["n_beads"]``), leaving out those not isostatic.

    Returns
    -------
    packs : dict int -> list of ContactNetwork
        The packs whose ``info["status"]`` is ``"isostatic"`` (or absent), by nominal N.
    skipped : dict str -> int
        Packs left out per nominal N (string key, as in the JSON record).
    """
    packs: dict[int, list[ContactNetwork]] = {}
    skipped: dict[str, int] = {}
    for net in networks:
        n_nominal = int(net.info.get("n_beads", net.n_beads))
        if net.info.get("status", "isostatic") != "isostatic":
            skipped[str(n_nominal)] = skipped.get(str(n_nominal), 0) + 1
            continue
        packs.setdefault(n_nominal, []).append(net)
    return packs, skipped


def _choose(n_nominal, p_idx, net, paths, references, max_candidates) -> PackChoice:
    # Floors met in succession differ by one move: spread the candidates over the whole list.
    pick = np.unique(np.linspace(0, len(paths) - 1, min(len(paths), max_candidates)).round())
    used = [paths[int(i)] for i in pick]
    try:
        candidates = [floor_from_path(net, p) for p in used]
        choice = choose_floor(candidates, references[n_nominal])
        check = rank_analysis(choice.network, method="dense")
    except _RECORDED as exc:
        return PackChoice(
            n_nominal, p_idx, len(paths), (), (), float("nan"), -1, "",
            f"{type(exc).__name__}: {exc}",
        )  # fmt: skip
    dim = int(check.null_space_dimension)
    s_rel = float(check.s_min_nonzero / check.s_max) if check.s_max > 0 else float("nan")
    return PackChoice(
        n_beads=n_nominal,
        pack=p_idx,
        n_candidates=len(paths),
        path=tuple(int(i) for i in used[choice.index]),
        eigenvalues=tuple(float(e) for e in choice.eigenvalues[choice.index]),
        distance=float(choice.distances[choice.index]),
        verified_null_dimension=dim,
        verified_method=str(check.method),
        failure="" if dim == 0 else f"dense SVD: dim null M = {dim}",
        candidate_distances=tuple(float(d) for d in choice.distances),
        floor_height=float(choice.network.info["floor_height"]),
        verified_s_min_relative=s_rel,
        verified_verdict=("ambiguous" if check.ambiguous else "zero") if dim == 0 else "null",
    )


def _responses(n_nominal, items, settings, seed, n_splits) -> dict:
    """Annealed- and straight-floor responses of the chosen floors of one size (JSON-ready)."""
    kinds: dict[str, list] = {"annealed": [], "straight": []}
    for p_idx, net, choice in items:
        annealed = floor_frame(floor_from_path(net, list(choice.path)))
        kinds["annealed"].append((p_idx, annealed))
        try:
            kinds["straight"].append((p_idx, floor_cut(net, choice.floor_height)))
        except _RECORDED:
            continue
    x_range = common_x_range([n for _, n in kinds["annealed"] + kinds["straight"]],
                             settings.bin_width)  # fmt: skip
    out: dict = {}
    for kind, nets in kinds.items():
        rows, status, clusters, fmax = [], [], [], []
        edges = None
        for p_idx, floor in nets:
            rng = derive_rng(seed, "annealing-response", kind, int(n_nominal), int(p_idx))
            beads = choose_forcings(forcing_candidates(floor, settings), settings.forcings, rng)
            if beads.size == 0:
                status.append("no_candidate")
                continue
            res = pack_responses(floor, beads, settings, x_range, p_idx)
            edges = res.bin_edges
            for i, st in enumerate(res.status):
                status.append(st)
                if st == "ok":
                    rows.append(res.profiles[i])
                    clusters.append(int(res.cluster_beads[i]))
                    fmax.append(float(res.max_abs_force[i]))
        entry: dict = {
            "packs": len(nets),
            "realisations": len(rows),
            "failed": sum(s != "ok" for s in status),
            "failure_kinds": sorted(set(s for s in status if s != "ok")),
        }
        if rows:
            prof = np.array(rows)  # (R, nbins, 2)
            centres = 0.5 * (edges[1:] + edges[:-1])
            entry.update(
                bin_centres=centres.tolist(),
                mean_Gy=prof[:, :, 1].mean(axis=0).tolist(),
                profiles_Gy=prof[:, :, 1].tolist(),
                median_cluster_beads=float(np.median(clusters)),
                median_max_abs_force=float(np.median(fmax)),
                max_max_abs_force=float(np.max(fmax)),
            )
            sizes = [m for m in (1, 2, 4, 8, 16, 32, 64) if 2 * m <= len(rows)]
            if sizes:
                rng = derive_rng(seed, "annealing-noise", kind, int(n_nominal))
                nf = noise_function(prof, sizes, n_splits=n_splits, seed=rng)
                entry["noise"] = {
                    "n_realisations": [int(v) for v in nf.n_realisations],
                    "mean": [float(v) for v in nf.mean],
                    "std": [float(v) for v in nf.std],
                }
        out[kind] = entry
    out["depth"] = settings.depth
    return out
