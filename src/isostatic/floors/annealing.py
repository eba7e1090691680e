"""Simulated annealing of floor paths toward floors without a null space (paper Sec. IV.C,
Fig. ModifyFloor, Eqn. BoundaryProbability), and the choice among zero floors.

Annealing
---------
The directed contact graph G has an edge u -> v for every contact whose minimum-image dx from
u to v is positive. The start is the shortest (Euclidean length) once-wrapping cycle through the
bead nearest a height, among the beads within ``band_half_width`` of that height. A move picks
two beads i = path[a], j = path[a + k], ``2 <= k <= max_span``, and replaces the path between
them by the shortest directed path from i to j in G' = G without the current path's edges
between i and j (the paper's rule) and without the other path beads (such a detour would make
the cycle repeat a bead and be rejected anyway). A proposal is rejected without evaluation when
no such path is at most ``max_stretch`` times as long (Euclidean) as the segment it replaces
("much longer"), when the new cycle repeats a bead, or when its x winding is not exactly one or
its y winding not zero ("wraps twice"). The energy is dim null M of the floor network; a
proposal is kept with the Metropolis rule at temperature ``T_t = temperature / ln(t + 1)`` at
step ``t = 1, 2, ...``. Every distinct floor (distinct cut ends, :func:`floor_key`) with zero
null space is remembered.

Each floor is counted by a :class:`FloorNullCounter` whose band is the beads within
``band_half_width`` of a floor's height profile (:func:`path_band`); a new counter is built only
when no cached one holds the floor, so the floor can migrate anywhere while every count stays
small. ``confine=True`` instead keeps every detour inside the starting horizontal band (one
counter; the behaviour of the first version). Measured on jammed packs: in the starting band
(+-1.5 d) 60-75 % of proposals have no directed detour at all and no zero-null floor turned up
at N = 512; in the whole graph about half do, and zero floors are found at every size tried
(``benchmarks/bench_annealing.py``, README). Proposals are deterministic given (i, j) unless
``jitter`` > 0 randomises the metric; run from several heights (the paper: "a variety of
starting points").


Floor paths are :mod:`isostatic.floors.paths`; the exact count used as the energy is
:mod:`isostatic.floors.null_count`, the structural count (``energy="structural"``: a maximum
matching of the pattern of M, a lower bound equal to the exact count on typical floors, 10x
cheaper, with structural zeros verified by the rank rule; the zero floors at N = 1,024 were
found with it) is :mod:`isostatic.floors.structural_count`.
"""

from __future__ import annotations

import dataclasses
import heapq
import itertools
import math
import types
from collections.abc import Sequence

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from isostatic.errors import InvalidArgumentError
from isostatic.floors.cuts import offset_from_line
from isostatic.floors.null_count import _CounterCache
from isostatic.floors.paths import (
    _check_base,
    _validated_path,
    band_beads,
    floor_from_path,
    floor_key,
    path_band,
    path_winding,
)
from isostatic.floors.structural_count import StructuralFloorCounter
from isostatic.mechanics.matrices import dynamical_matrix
from isostatic.network import ContactNetwork
from isostatic.seeding import as_generator

__all__ = [
    "AnnealResult",
    "FloorChoice",
    "anneal_floor",
    "choose_floor",
    "lowest_eigenvalues",
    "shortest_floor_path",
]


# --------------------------------------------------------------------------- graph and paths
class _BandGraph:
    """Directed left-to-right contact graph restricted to a band of beads."""

    def __init__(self, network: ContactNetwork, band: np.ndarray) -> None:
        self.network = network
        self.lx = network.box[0]
        vec = network.contact_vectors()
        length = np.linalg.norm(vec, axis=1)
        self.adj: dict[int, list[tuple[int, float, float]]] = {
            int(i): [] for i in np.flatnonzero(band)
        }
        for (a, b), v, w in zip(network.contacts, vec, length, strict=True):
            if not (band[a] and band[b]) or v[0] == 0.0:
                continue
            a, b = int(a), int(b)
            if v[0] > 0:
                self.adj[a].append((b, float(w), float(v[0])))
            else:
                self.adj[b].append((a, float(w), float(-v[0])))
        self.length = {}
        for (a, b), w in zip(network.contacts, length, strict=True):
            self.length[(int(a), int(b))] = self.length[(int(b), int(a))] = float(w)

    def shortest(
        self,
        i,
        j,
        *,
        removed=frozenset(),
        excluded=frozenset(),
        cutoff=np.inf,
        noise=None,
        allowed=None,
    ):
        """Shortest directed path i -> j (list of beads, length, total dx), or None.

        ``noise``: optional ``(rng, jitter)``; each edge weight examined is multiplied by
        ``exp(jitter * g)``, g standard normal (a random metric). ``cutoff`` applies to the
        true lengths. ``allowed``: optional bool mask (N,); only those beads may be used.
        """
        dist = {i: 0.0}
        dxs = {i: 0.0}
        true_len = {i: 0.0}
        pred = {}
        heap = [(0.0, i)]
        done = set()
        while heap:
            d, u = heapq.heappop(heap)
            if u in done:
                continue
            done.add(u)
            if u == j:
                path = [j]
                while path[-1] != i:
                    path.append(pred[path[-1]])
                return path[::-1], true_len[j], dxs[j]
            for v, w, dx in self.adj[u]:
                if v in excluded or (u, v) in removed or v in done:
                    continue
                if allowed is not None and not allowed[v]:
                    continue
                if true_len[u] + w > cutoff:
                    continue
                nd = d + (
                    w if noise is None else w * math.exp(noise[1] * noise[0].standard_normal())
                )
                if nd < dist.get(v, np.inf):
                    dist[v], dxs[v], pred[v] = nd, dxs[u] + dx, u
                    true_len[v] = true_len[u] + w
                    heapq.heappush(heap, (nd, v))
        return None

    def shortest_cycle(self, s: int):
        """Shortest once-wrapping cycle through s (list of beads starting at s), or None."""
        x0 = self.network.positions[s, 0]
        xr = {u: (self.network.positions[u, 0] - x0) % self.lx for u in self.adj}
        xr[s] = 0.0
        dist, pred, done = {s: 0.0}, {}, set()
        heap = [(0.0, s, False)]
        while heap:
            d, u, closed = heapq.heappop(heap)
            if closed:
                path = [pred["end"]]
                while path[-1] != s:
                    path.append(pred[path[-1]])
                return path[::-1]
            if u in done:
                continue
            done.add(u)
            for v, w, dx in self.adj[u]:
                crosses = xr[u] + dx >= self.lx - 1e-9
                nd = d + w
                if crosses:
                    if v == s and nd < dist.get("end", np.inf):
                        dist["end"], pred["end"] = nd, u
                        heapq.heappush(heap, (nd, s, True))
                    continue
                if v != s and v not in done and nd < dist.get(v, np.inf):
                    dist[v], pred[v] = nd, u
                    heapq.heappush(heap, (nd, v, False))
        return None


def shortest_floor_path(
    network: ContactNetwork, height: float = 0.0, *, band_half_width: float = 1.5
) -> np.ndarray:
    """Shortest once-wrapping left-to-right contact cycle in the band around ``height``.

    Returns
    -------
    ndarray, shape (p,), int64
        The cycle, starting at the band bead nearest ``y = height``.

    Raises
    ------
    ValueError
        If the band graph has no such cycle (widen ``band_half_width``).
    """
    _check_base(network)
    band = band_beads(network, height, band_half_width)
    path = _start_path(network, band, height)
    return np.asarray(path, dtype=np.int64)


def _start_path(network, band, height):
    graph = _BandGraph(network, band)
    dy = offset_from_line(network, height)
    for s in np.flatnonzero(band)[np.argsort(np.abs(dy[band]))][:20]:
        path = graph.shortest_cycle(int(s))
        if path is not None:
            return path
    raise InvalidArgumentError(
        f"no once-wrapping contact path in the band |y - {height:g}| <= half width; "
        "widen band_half_width"
    )


# --------------------------------------------------------------------------- annealing
@dataclasses.dataclass(frozen=True)
class AnnealResult:
    """Outcome of :func:`anneal_floor`.

    Attributes
    ----------
    zero_null_floors : tuple of ndarray (p_k,), int64
        A path of every distinct floor (:func:`floor_key`: distinct cut ends, hence distinct
        M) met with energy 0 (dim null M = 0; with ``energy="structural"`` structural
        deficiency 0), in the order found.
    energies : ndarray, shape (steps + 1,), int64
        dim null M of the current floor before the first and after every step (fewer when
        ``stop_after_zero`` ended the run early).
    accepted : ndarray, shape (steps,), bool
        Whether each step's proposal was kept.
    proposed_energy : ndarray, shape (steps,), int64
        Energy of each step's proposal; -1 where it was rejected before evaluation.
    rejections : dict
        Counts of proposals rejected before evaluation by reason (``no_path`` = no path within
        ``max_stretch``, ``wraps`` = winding not (1, 0), ``repeats`` = repeated bead).
    final_path, best_path : ndarray (p,), int64
        Last and lowest-energy floor paths.
    best_energy : int
    temperature : float
        T0 of the schedule ``T_t = T0 / ln(t + 1)``.
    n_reduced, n_full : int
        Null-space counts by the reduced SVD and by the full fallback.
    band_size : int
        Number of beads of the starting band.
    n_ambiguous : int
        Floors the package rank rule could not decide, counted at their upper value
        (:func:`isostatic.floors.null_count.upper_null_dimension`) and never remembered as
        zero floors.
    restarts : int
        Times the run went back to its best floor and restarted the schedule
        (``restart_after``).
    first_zero_step : int
        Step at which the first zero-null-space floor was met (0: the start; -1: never).
    energy : str
        ``"exact"`` or ``"structural"`` (the count used, :func:`anneal_floor`).
    n_nongeneric : int
        With ``energy="structural"``: structural zeros that the rank rule found null vectors in
        (self-stresses a matching cannot see); 0 otherwise.
    counters_built : int
        :class:`FloorNullCounter` objects built (one per band; ``confine=False`` builds a
        new one when a floor leaves every cached band).
    visited : tuple of ndarray
        The current path after every step (only with ``record_paths=True``; ``visited[t]``
        is the floor whose energy is ``energies[t + 1]``).
    """

    zero_null_floors: tuple
    energies: np.ndarray
    accepted: np.ndarray
    proposed_energy: np.ndarray
    rejections: dict
    final_path: np.ndarray
    best_path: np.ndarray
    best_energy: int
    temperature: float
    n_reduced: int
    n_full: int
    band_size: int
    counters_built: int = 1
    visited: tuple = ()
    n_ambiguous: int = 0
    restarts: int = 0
    first_zero_step: int = -1
    energy: str = "exact"
    n_nongeneric: int = 0

    @property
    def acceptance_rate(self) -> float:
        return float(self.accepted.mean()) if self.accepted.size else float("nan")


def _propose(
    graph: _BandGraph,
    path: list,
    a: int,
    k: int,
    max_stretch: float,
    noise=None,
    allowed=None,
    fallback: bool = True,
):
    """Rewire ``path`` between positions a and a + k: (new cycle, "") or (None, reason).

    ``allowed`` (bool mask, N): search the detour among those beads first, and in the whole
    graph only when they hold none and ``fallback`` is true.
    """
    network = graph.network
    p = len(path)
    seg = [path[(a + q) % p] for q in range(k + 1)]
    rest = [path[(a + k + q) % p] for q in range(1, p - k)]
    removed = frozenset(itertools.pairwise(seg))
    old_len = sum(graph.length[(u, v)] for u, v in removed)
    excluded = frozenset(rest)
    found = None
    if allowed is not None:
        found = graph.shortest(
            seg[0], seg[-1], removed=removed, excluded=excluded, cutoff=max_stretch * old_len,
            noise=noise, allowed=allowed,
        )  # fmt: skip
    if found is None and (allowed is None or fallback):
        found = graph.shortest(
            seg[0], seg[-1], removed=removed, excluded=excluded, cutoff=max_stretch * old_len,
            noise=noise,
        )  # fmt: skip
    if found is None:
        return None, "no_path"
    candidate = found[0] + rest
    if len(set(candidate)) != len(candidate):
        return None, "repeats"
    if path_winding(network, candidate) != (1, 0):
        return None, "wraps"
    return candidate, ""


def _null_profile(network, cache, path, energy) -> np.ndarray:
    """Probability over path beads of lying where the floor's null vectors live (``aim``)."""
    p = np.asarray(path, dtype=np.int64)
    counter = cache.counter_of(p)
    contacts, weights = (
        counter.null_weights(p, energy) if counter is not None else (np.zeros(0, np.int64), ())
    )
    if contacts.size == 0 or not np.sum(weights) > 0:
        return np.full(p.size, 1.0 / p.size)
    a = network.contacts[contacts, 0]
    mid_x = network.positions[a, 0] + 0.5 * network.contact_vectors()[contacts, 0]
    lx = network.box[0]
    dx = (mid_x[:, None] - network.positions[p, 0][None, :] + 0.5 * lx) % lx - 0.5 * lx
    w = (np.asarray(weights)[:, None] * np.exp(-0.5 * dx**2)).sum(axis=0)
    # Keep every bead possible: a tenth of the mass spread uniformly.
    prob = 0.9 * w / w.sum() + 0.1 / p.size
    return prob / prob.sum()


def _check_anneal_arguments(
    steps, max_span, max_stretch, jitter, temperature, max_counters, restart_after,
    detour_half_width, stop_after_zero, aim, schedule, energy, confine, local_detours,
) -> None:  # fmt: skip
    """Refuse bad :func:`anneal_floor` arguments before any work (the message names each)."""
    if int(steps) != steps or steps < 0:
        raise InvalidArgumentError(f"steps must be a non-negative integer; got steps={steps!r}")
    if int(max_span) != max_span or max_span < 2:
        raise InvalidArgumentError(f"max_span must be an integer >= 2; got max_span={max_span!r}")
    if not (max_stretch >= 1.0 and math.isfinite(max_stretch)):
        raise InvalidArgumentError(
            f"max_stretch must be finite and >= 1; got max_stretch={max_stretch!r}"
        )
    if not (jitter >= 0 and math.isfinite(jitter)):
        raise InvalidArgumentError(f"jitter must be finite and >= 0; got jitter={jitter!r}")
    if not (temperature > 0 and math.isfinite(temperature)):
        raise InvalidArgumentError(f"temperature must be finite and positive; got {temperature!r}")
    if int(max_counters) != max_counters or max_counters < 1:
        raise InvalidArgumentError(f"max_counters must be an integer >= 1; got {max_counters!r}")
    if restart_after is not None and (int(restart_after) != restart_after or restart_after < 1):
        raise InvalidArgumentError(
            f"restart_after must be a positive integer or None; got restart_after={restart_after!r}"
        )
    if detour_half_width is not None and not (
        math.isfinite(detour_half_width) and 0 < detour_half_width
    ):
        raise InvalidArgumentError(
            f"detour_half_width must be finite and positive or None; got {detour_half_width!r}"
        )
    if stop_after_zero is not None and (
        int(stop_after_zero) != stop_after_zero or stop_after_zero < 0
    ):
        raise InvalidArgumentError(
            f"stop_after_zero must be an integer >= 0 or None; got {stop_after_zero!r}"
        )
    if not (0.0 <= aim <= 1.0):
        raise InvalidArgumentError(f"aim must lie in [0, 1]; got aim={aim!r}")
    if schedule not in ("log", "constant"):
        raise InvalidArgumentError(
            f"schedule must be 'log' or 'constant'; got schedule={schedule!r}"
        )
    if energy not in ("exact", "structural"):
        raise InvalidArgumentError(f"energy must be 'exact' or 'structural'; got energy={energy!r}")
    if energy == "structural":
        banded = {"confine": confine, "local_detours": local_detours, "aim": aim > 0,
                  "detour_half_width": detour_half_width is not None}  # fmt: skip
        clash = [name for name, on in banded.items() if on]
        if clash:
            raise InvalidArgumentError(
                f"energy='structural' counts without bands; it cannot be combined with {clash}"
            )


def _starting_floor(network, start, *, confine, height, band_half_width):
    """The first floor path and its band: ``start`` (validated) or the shortest band path.

    Returns
    -------
    band : ndarray (N,), bool
    path : list of int
    """
    if start is not None:
        start_p = _validated_path(network, start)
        if confine:
            floor_h = floor_from_path(network, start_p).info["floor_height"]
            band = band_beads(network, floor_h, band_half_width)
            if not band[start_p].all():
                raise InvalidArgumentError("start path leaves the band; widen band_half_width")
        else:
            # Unconfined runs count through bands that follow a floor: so does the start's
            # (a restart from a wiggly best floor need not fit a horizontal band).
            band = path_band(network, start_p, band_half_width)
        path = [int(i) for i in start_p]
    else:
        band = band_beads(network, height, band_half_width)
        path = _start_path(network, band, height)
    return band, path


def _graph_and_counter(network, band, *, energy, confine, band_half_width, max_counters):
    """The detour graph and the null-space counter of one annealing run."""
    everywhere = np.ones(network.n_beads, dtype=bool)
    if energy == "structural":
        return _BandGraph(network, everywhere), StructuralFloorCounter(network)
    if confine:
        return _BandGraph(network, band), _CounterCache(
            network, band_half_width, 1, fixed_band=band
        )
    return _BandGraph(network, everywhere), _CounterCache(network, band_half_width, max_counters)


class _Walk:
    """The Metropolis walk of :func:`anneal_floor`: its state, one step, and its result.

    ``options`` are :func:`anneal_floor`'s keywords of the same names (``max_span``,
    ``max_stretch``, ``temperature``, ``max_floors``, ``record_paths``, ``jitter``, ``confine``,
    ``restart_after``, ``schedule``, ``local_detours``, ``aim``, ``detour_half_width``,
    ``stop_after_zero``).
    """

    def __init__(self, network, graph, counter, rng, path, steps: int, **options):
        self.network, self.graph, self.counter, self.rng = network, graph, counter, rng
        self.o = types.SimpleNamespace(**options)
        self.path = path
        self.energy = energy = counter.count(path)
        self.energies = [energy]
        self.accepted = np.zeros(steps, dtype=bool)
        self.proposed = np.full(steps, -1, dtype=np.int64)
        self.rejections = {"no_path": 0, "wraps": 0, "repeats": 0}
        self.floors: dict[tuple[int, ...], np.ndarray] = {}
        self.best_path, self.best_energy = list(path), energy
        if energy == 0:
            self.floors[floor_key(network, path)] = np.array(path, dtype=np.int64)
        self.visited: list[np.ndarray] = []
        self.first_zero = 0 if energy == 0 else -1
        self.t_schedule, self.since_best, self.restarts = 0, 0, 0
        self.aimed = None  # (path object, probabilities over its beads) of the current floor
        self.near = None  # (path object, its detour band) with detour_half_width

    def run(self, steps: int) -> None:
        o = self.o
        for t in range(1, steps + 1):
            if (
                o.stop_after_zero is not None
                and self.first_zero >= 0
                and t > self.first_zero + o.stop_after_zero
            ):
                break
            self.step(t)

    def _move(self) -> tuple[int, int, np.ndarray | None, bool]:
        """Draw a move: start bead ``a``, span ``k``, the beads a detour may use, fallback."""
        o, rng, path, network = self.o, self.rng, self.path, self.network
        p = len(path)
        aiming = o.aim > 0 and self.energy > 0 and rng.random() < o.aim
        if aiming:
            if self.aimed is None or self.aimed[0] is not path:
                self.aimed = (path, _null_profile(network, self.counter, path, self.energy))
            a = int(rng.choice(p, p=self.aimed[1]))
        else:
            a = int(rng.integers(p))
        k = int(rng.integers(2, min(o.max_span, p - 1) + 1)) if p > 3 else 2
        if aiming:  # centre the rewired stretch on the drawn bead
            a = (a - k // 2) % p
        fallback = True
        if o.detour_half_width is not None and not o.confine:
            if self.near is None or self.near[0] is not path:
                self.near = (path, path_band(network, path, o.detour_half_width))
            allowed, fallback = self.near[1], False
        else:
            allowed = self.counter.band_of(path) if (o.local_detours and not o.confine) else None
        return a, k, allowed, fallback

    def step(self, t: int) -> None:
        o, rng = self.o, self.rng
        self.t_schedule += 1
        self.since_best += 1
        if (
            o.restart_after is not None
            and self.since_best > o.restart_after
            and self.best_energy > 0
        ):
            # Reheat from the best floor: the log schedule has frozen the walk in a basin.
            self.path, self.energy = list(self.best_path), self.best_energy
            self.t_schedule, self.since_best, self.restarts = 1, 1, self.restarts + 1
        a, k, allowed, fallback = self._move()
        if o.schedule == "log":
            temp = o.temperature / math.log(self.t_schedule + 1)
        else:
            temp = o.temperature
        candidate, reason = _propose(
            self.graph, self.path, a, k, o.max_stretch, (rng, o.jitter) if o.jitter > 0 else None,
            allowed, fallback,
        )  # fmt: skip
        if candidate is None:
            self.rejections[reason] += 1
        else:
            e_new = self.counter.count(candidate)
            self.proposed[t - 1] = e_new
            energy = self.energy
            if e_new <= energy or rng.random() < math.exp(-(e_new - energy) / temp):
                self._accept(t, candidate, e_new)
        self.energies.append(self.energy)
        if o.record_paths:
            self.visited.append(np.array(self.path, dtype=np.int64))

    def _accept(self, t: int, candidate: list[int], e_new: int) -> None:
        self.path, self.energy = candidate, e_new
        self.accepted[t - 1] = True
        if e_new < self.best_energy:
            self.best_path, self.best_energy = list(candidate), e_new
            self.since_best = 0
        if e_new == 0 and self.first_zero < 0:
            self.first_zero = t
        if e_new == 0 and len(self.floors) < self.o.max_floors:
            key = floor_key(self.network, candidate)
            if key not in self.floors:
                self.floors[key] = np.array(candidate, dtype=np.int64)

    def result(self, band_size: int, count_kind: str) -> AnnealResult:
        counter = self.counter
        done = len(self.energies) - 1  # steps taken (fewer than ``steps`` after stop_after_zero)
        return AnnealResult(
            zero_null_floors=tuple(self.floors.values()),
            energies=np.array(self.energies, dtype=np.int64),
            accepted=self.accepted[:done],
            proposed_energy=self.proposed[:done],
            rejections=self.rejections,
            final_path=np.array(self.path, dtype=np.int64),
            best_path=np.array(self.best_path, dtype=np.int64),
            best_energy=int(self.best_energy),
            temperature=float(self.o.temperature),
            n_reduced=counter.n_reduced,
            n_full=counter.n_full,
            band_size=band_size,
            counters_built=counter.n_built,
            visited=tuple(self.visited),
            n_ambiguous=counter.n_ambiguous,
            restarts=self.restarts,
            first_zero_step=self.first_zero,
            energy=count_kind,
            n_nongeneric=int(getattr(counter, "n_nongeneric", 0)),
        )


def anneal_floor(
    network: ContactNetwork,
    *,
    steps: int = 1000,
    seed,
    start: Sequence[int] | None = None,
    height: float = 0.0,
    band_half_width: float = 1.5,
    max_span: int = 6,
    max_stretch: float = 3.0,
    temperature: float = 1.0,
    max_floors: int = 1000,
    record_paths: bool = False,
    jitter: float = 0.0,
    confine: bool = False,
    max_counters: int = 16,
    restart_after: int | None = None,
    schedule: str = "log",
    local_detours: bool = False,
    aim: float = 0.0,
    detour_half_width: float | None = None,
    stop_after_zero: int | None = None,
    energy: str = "exact",
) -> AnnealResult:
    """Simulated annealing of a floor path minimising dim null M (module docstring).

    Parameters
    ----------
    network : ContactNetwork
        Periodic in x and y, no boundary yet (e.g. :func:`isostatic.packs.jammed.jammed`).
    steps : int
        Number of proposals.
    seed : int, SeedSequence or Generator
        Seeds the move choices and the Metropolis draws.
    start : sequence of int, optional
        Initial floor path (with ``confine=True``, inside the band around its mean height);
        default: :func:`shortest_floor_path`.
    height : float
        Centre of the band (mean diameters); with ``start`` it defaults to the start's height.
    band_half_width : float
        Half width (diameters) of the starting band around ``height`` and of every counter's
        band around a floor (:func:`path_band`). Wider bands cost more per count but need
        fewer counters (measured: ``benchmarks/README.md``, "Annealed floors").
    max_span : int
        A move rewires the path between beads at most ``max_span`` (>= 2) path steps apart.
    max_stretch : float
        Reject a new segment longer than ``max_stretch`` times the replaced one (Euclidean).
    temperature : float
        T0 of ``T_t = T0 / ln(t + 1)`` (energy units: null vectors).
    max_floors : int
        Stop remembering new zero-null-space floors after this many.
    record_paths : bool
        Keep the current path after every step in ``AnnealResult.visited``.
    jitter : float
        0 (default): the shortest detour, as the paper; > 0: the shortest in a random metric
        (contact lengths times ``exp(jitter * g)``, g standard normal, new for each proposal).
    confine : bool
        False (default): detours in the whole directed contact graph (the paper's G'), each
        floor counted by a :class:`FloorNullCounter` of the beads within ``band_half_width``
        of its height profile, built when no cached counter holds it. True: detours stay in
        the starting band and one counter serves the run (fewer proposals have a detour).
    max_counters : int
        Counters kept in the cache (oldest dropped first); only with ``confine=False``.
    restart_after : int, optional
        Go back to the best floor and restart the schedule at t = 1 (a reheat) after this many
        steps without a better energy (unless it is 0); None (default): never.
    schedule : {"log", "constant"}
        ``"log"`` (the paper, see ``temperature``); ``"constant"``: ``T_t = temperature`` (with
        ``restart_after`` a restart then only returns to the best floor).
    local_detours : bool
        With ``confine=False``: search each detour in the current counter's band first, in the
        whole graph only when it has none (the floor still migrates; far fewer new counters).
    aim : float in [0, 1]
        Probability that a move is centred where the current floor's null vectors live
        (:meth:`FloorNullCounter.null_weights` on the path beads within about a diameter in x)
        instead of on a uniformly drawn path bead (Appendix B: null vectors come from local
        floor configurations). 0 (default): the paper's uniform choice.
    detour_half_width : float, optional
        Keep every detour within this distance (mean diameters) of the current floor's height
        profile (the floor migrates step by step; ``confine=False`` only), so counters are
        rebuilt only after a drift of about ``band_half_width - detour_half_width``. None
        (default): no such limit.
    stop_after_zero : int, optional
        End the run this many steps after the first zero-null-space floor (``energies`` then
        has fewer than ``steps + 1`` entries); None (default): run all ``steps`` (the paper).
    energy : {"exact", "structural"}
        ``"exact"`` (default): dim null M by the package's rank rule (:class:`FloorNullCounter`).
        ``"structural"``: the structural deficiency of M
        (:class:`~isostatic.floors.structural_count.StructuralFloorCounter`), every structural
        zero counted again by the rank rule (a floor whose only small singular value lies in
        the rule's ambiguity band counts as 0; ``n_full`` and ``n_ambiguous`` of the result
        count the verified zeros and the ambiguous ones). Not with ``confine``,
        ``local_detours``, ``aim`` or ``detour_half_width`` (they need the exact count's bands).

    Returns
    -------
    AnnealResult
    """
    _check_base(network)
    _check_anneal_arguments(
        steps, max_span, max_stretch, jitter, temperature, max_counters, restart_after,
        detour_half_width, stop_after_zero, aim, schedule, energy, confine, local_detours,
    )  # fmt: skip
    rng = as_generator(seed)
    band, path = _starting_floor(
        network, start, confine=confine, height=height, band_half_width=band_half_width
    )
    graph, counter = _graph_and_counter(
        network, band, energy=energy, confine=confine, band_half_width=band_half_width,
        max_counters=max_counters,
    )  # fmt: skip
    walk = _Walk(
        network, graph, counter, rng, path, steps, max_span=max_span, max_stretch=max_stretch,
        temperature=temperature, max_floors=max_floors, record_paths=record_paths, jitter=jitter,
        confine=confine, restart_after=restart_after, schedule=schedule,
        local_detours=local_detours, aim=aim, detour_half_width=detour_half_width,
        stop_after_zero=stop_after_zero,
    )  # fmt: skip
    walk.run(steps)
    return walk.result(int(band.sum()), energy)


# --------------------------------------------------------------------------- choosing a floor
def lowest_eigenvalues(network: ContactNetwork, k: int = 6) -> np.ndarray:
    """The ``k`` lowest eigenvalues of D = M M^T (unit spring constants), ascending.

    Shift-invert ``eigsh`` about a small negative shift ``-1e-6 * s_max^2``, so that D - sigma I
    is positive definite even when D is singular; exact zero modes come out as ~0.

    Returns
    -------
    ndarray, shape (k,), float64
    """
    if int(k) != k or k < 1:
        raise InvalidArgumentError(f"k must be a positive integer; got k={k!r}")
    d = dynamical_matrix(network).tocsc()
    size = d.shape[0]
    if k >= size - 1:
        return np.linalg.eigvalsh(d.toarray())[:k]
    scale = float(abs(d).sum(axis=1).max()) or 1.0
    sigma = -1e-6 * scale
    lu = spla.splu((d - sigma * sp.identity(size, format="csc")).tocsc())
    op = spla.LinearOperator(d.shape, matvec=lu.solve, dtype=np.float64)
    v0 = np.ones(size) / math.sqrt(size)
    vals = spla.eigsh(
        d, k=k, sigma=sigma, OPinv=op, which="LM", v0=v0, return_eigenvectors=False, tol=1e-10
    )
    return np.sort(vals)


@dataclasses.dataclass(frozen=True)
class FloorChoice:
    """The floor chosen by :func:`choose_floor`.

    Attributes
    ----------
    index : int
        Position of the chosen floor in the candidates.
    network : ContactNetwork
    eigenvalues : ndarray, shape (C, k)
        Lowest eigenvalues of D of every candidate.
    distances : ndarray, shape (C,)
        RMS difference of log eigenvalues from the reference.
    """

    index: int
    network: ContactNetwork
    eigenvalues: np.ndarray
    distances: np.ndarray


def choose_floor(
    candidates: Sequence[ContactNetwork], reference_eigenvalues: np.ndarray
) -> FloorChoice:
    """Pick the floor whose lowest eigenvalues of D are closest to a reference.

    Parameters
    ----------
    candidates : sequence of ContactNetwork
        Zero-null-space floor networks (e.g. ``floor_from_path`` of
        ``AnnealResult.zero_null_floors``).
    reference_eigenvalues : ndarray, shape (k,) or (P, k)
        Lowest eigenvalues of D of sequential packs of the same size
        (:func:`lowest_eigenvalues`); with P packs their geometric mean is used.

    Returns
    -------
    FloorChoice
        Distance = RMS over the k eigenvalues of ``ln(lambda_candidate / lambda_reference)``;
        inf for a candidate with an eigenvalue <= 0 (singular to working precision).

    Raises
    ------
    ValueError
        No candidates, a bad reference, or every candidate singular to working precision.
    """
    ref = np.asarray(reference_eigenvalues, dtype=np.float64)
    if ref.ndim == 2:
        if np.any(ref <= 0):
            raise InvalidArgumentError("reference_eigenvalues must be positive")
        ref = np.exp(np.log(ref).mean(axis=0))
    if ref.ndim != 1 or ref.size == 0 or np.any(ref <= 0) or not np.all(np.isfinite(ref)):
        raise InvalidArgumentError(
            "reference_eigenvalues must be a positive array of shape (k,) or (P, k)"
        )
    if len(candidates) == 0:
        raise InvalidArgumentError("candidates is empty: annealing found no zero-null-space floor")
    k = ref.size
    eig = np.array([lowest_eigenvalues(c, k) for c in candidates])
    # A candidate whose lowest eigenvalue comes out <= 0 is singular to working precision
    # (structurally zero floors at N >= 512 reach s_min ~ 1e-10 s_max, lambda ~ 1e-20): it
    # cannot be compared on a log scale and is passed over (distance inf), not fatal.
    usable = np.all(eig > 0, axis=1)
    if not usable.any():
        raise InvalidArgumentError(
            "every candidate floor has a zero eigenvalue of D (a floppy mode)"
        )
    dist = np.full(len(candidates), np.inf)
    dist[usable] = np.sqrt(np.mean(np.log(eig[usable] / ref) ** 2, axis=1))
    best = int(np.argmin(dist))
    return FloorChoice(best, candidates[best], eig, dist)
