"""Isotropic jammed packs in a periodic box by the O'Hern protocol (paper Sec. IV.A).

Beads are placed at random in a periodic L x L box well below jamming and given the harmonic
overlap potential ``V_ij = eps (1 - r_ij / R_ij)**2`` (``R_ij = r_i + r_j``). The energy is
minimised by FIRE (numba, :mod:`isostatic.packs._fire`) until the largest net force on any bead
is below ``force_tol``; the beads are then swollen quasistatically (implemented as an affine
shrink of the box, which keeps lengths in mean diameters) and minimised again.

The build has two stages, both quasistatic, each minimisation starting from the last state:

1. **Jamming onset.** Swell by ``dphi0`` until the relaxed pressure exceeds the pressure window,
   then reach a relaxed pressure inside ``pressure_window`` (default 1e-8 .. 1e-6 eps / d**2)
   *from above*: above jamming the harmonic pressure is linear in phi, ``P = k (phi - phi_J)``,
   and each decompression aims at ``max(P_window_centre, P / 10)`` (``_DESCENT``) with ``k`` the
   secant of the last two jammed states (``P / 3`` with the measured ``k ~ 0.8``,
   ``_BULK_SLOPE``, while there is only one), so that a slope error of tens of per cent still
   leaves the pack jammed. Why: a relaxation that ends below or just at phi_J re-forms the
   contact network from an unjammed state and costs ~1e5 FIRE steps at N = 2,048, one from a
   jammed state by a factor <= 10 in pressure 3e3-5e4 (measured; aiming straight at the window
   from P ~ 5e-4 with the bulk slope landed below phi_J in 2 of 3 packs). Once a jammed state
   below the window is known, the secant or bisection on the bracket takes over. A pack that
   comes unjammed below a jammed state has rearranged and moved its jamming point (by 1e-3 at
   N = 1,024 and 5e-4 at N = 8,192 in traced packs, up past the jammed state itself): between
   the two every relaxation would re-form the network (2e5-1e6 FIRE steps each; 57 % of one
   N = 8,192 pack's steps), so stage 1 forgets the jammed states, swells by ``dphi0`` and comes
   down from above on the new branch (up to ``_MAX_LOST = 3`` times, then bisection). A
   decompression's FIRE run stops as unjammed once ``P < 1e-3`` of its target pressure is
   proven. After a restart's decompression the first swelling step is ``2 dphi0``, so that the
   pack does not land next to the old jamming point.
2. **Contact count (the paper's bisection, on a kept bracket).** With ``n`` contacts among the
   ``N'`` non-rattlers, a jammed state with ``n`` above the isostatic target (or a pressure above
   ``accept_window``) wants shrinking; one with ``n`` short of it, an unjammed one, or one with
   an ambiguous pair (below) wants swelling. The step starts at half the estimated distance
   ``P / (dP/dphi)`` to the jamming point and doubles at each step in the same direction (the
   paper keeps it fixed, which reaches the same end point in many more minimisations) until the
   wanted direction first reverses. From then on the search keeps the bracket, the largest phi
   whose state wants swelling and the smallest whose state wants shrinking, and relaxes at its
   midpoint: no phi is relaxed twice. The paper's rule (reverse and halve,
   ``dphi -> -dphi / 2``) bisects only at a reversal; two steps in one direction bring it back
   to a phi already bracketed out. When the swell end is unjammed (or jammed below the accept
   window's floor) the midpoint can land on phi_J itself, the costliest relaxation of all
   (critical slowing down), so the search aims instead at half the shrink end's pressure on the
   linear ``P = slope (phi - phi_J)`` (a regula falsi with the swell end at P = 0), bisecting
   when that guess lies within 5 % of the bracket of either end. Measured (benchmarks/README.md,
   "Bracketed contact-count search"): in the N = 2,048 pack ``SeedSequence([2012, 2048, 0])``
   four relaxations at one phi cost 363k of the pack's 1.94 M FIRE steps; over six packs at
   N = 2,048, stage 2 took 72 minimisations and 1.46 M steps with the paper's rule, 50 and
   0.98 M with the bracket's midpoint alone, 37 and 0.48 M with the half-pressure guess; the
   first search of a pack (same start under every rule) cost 38 % less over the three packs at
   2,048 whose search had to bisect. Whole-pack costs stay set by restarts, whose branches
   depend chaotically on where the stuck one ended: over ten packs at 2,048 the median is
   unchanged and one pack restarted three times instead of once. Most packs never step twice
   in one direction inside a bracket and are unchanged (7 of 10 at 2,048). The build stops
   when ``n`` equals the target at a pressure inside ``accept_window`` (default
   1e-9 .. 1e-3) with no ambiguous pair, leaves the
   branch (point 3) when half the bracket is narrower than ``dphi_min`` or spans less than
   ``_STUCK_FRACTION`` of the pressure (``slope * half < 0.02 P``), or when two hyperstatic
   states with the same contacts predict the network's first lost contact below the accept
   window's floor (point 3, "Floor-bound branches"), or gives up when the minimisation budget
   is spent.
3. **Restarts.** A branch of states can skip the target (the count jumps from +1 to -1 or
   lower at one phi, or stays above it down to the accept window's floor). Once the bracket
   spans less than 2 % of the pressure (``_STUCK_FRACTION``), or ``|dphi| < dphi_min``, or the
   branch is proven floor-bound (below), the build draws new random positions at ``phi_init``
   from its generator, relaxes them and resumes at stage 1; at most ``_MAX_RESTARTS = 5`` times
   (``info["restarts"]``) before giving up. The paper gives up at this point; restarting keeps
   the protocol quasistatic and the acceptance unchanged. Measured (benchmarks/README.md):
   without restarts about half of the N = 4,096 packs gave up.

   Why a new random state and not a jolt: the earlier rule (decompress by ``dphi0`` below the
   extrapolated phi_J, jolt every bead by at most ``_KICK = 0.01`` diameters, swell from
   ``2 dphi0``) re-jammed on the same branch: in ``SeedSequence([2012, 2048, 8])`` three
   successive restarts came back to phi = 0.8419858338 (10 digits) with the same contact count
   and excess, so one pack's branches were not independent draws, and a pack whose branch was
   floor-bound stayed so (3 of 18 fresh seeds at N = 4,096 gave up after 5 restarts, each
   ending at the floor). Small packs too: 2 of the default workflow's 30 packs at N = 64 gave
   up, their five restarts re-jamming at the same phi to 11 digits and jumping over the target
   at the same pressure; drawn afresh, each is accepted after one restart.

   Floor-bound branches. At N >= 2,048 most stuck searches end at the accept window's floor
   with the count 1-5 above the target, unchanged over a factor 6-100 in pressure (13 of 17
   stored ones). On such a branch the contact network does not change: its overlaps fall in
   proportion to P (N = 2,048: all 3,886 contacts within 1-3 % of the pressure ratio between
   P = 6e-8 and 1.5e-8, the weakest up to 25 % off by 4e-9), as on a fixed network, where
   overlaps and pressure are linear in phi. The pressure at which the network first loses a
   contact is therefore predicted by two hyperstatic states with the same contacts
   (``_opening_pressure``; 6e-10 in that pack, below the floor). Once the prediction lies
   below the floor, stage 2 leaves the branch at once instead of halving the pressure down to
   it (10-20 relaxations, each costlier as P falls). A floor lowered with N would not help:
   below P ~ 3e-9 the weakest contacts of a 4,096 pack overlap by 1e-12 .. 1e-13, inside the
   ambiguity band (5-29 ambiguous pairs in every stored floor-bound final state), so no state
   there could be accepted.

Unjammed states are not relaxed to the end: FIRE stops once the energy proves that the
relaxed pressure is below 1 % of the pressure the current stage decides on (``p_lo`` in
stage 1, a tenth of the target of a stage-1 decompression, the accept window's floor in
stage 2; ``P <= sqrt(3 N E) / A``). Such states are never counted as jammed.

A bead with fewer than 3 contacts is a rattler (it cannot be in stable force balance in 2-D);
rattlers are removed iteratively, because removing one can leave a neighbour with fewer than 3.

Isostatic target. ``target="paper"`` (default) asks for ``n = 2 N'``: the paper's count, which
makes the contact matrix M square (2 N' rows, n columns); the floor-cut experiments invert it
once the floor has removed the two periodic translations. ``target="goodrich"`` asks for
``n = 2 (N' - 1) + 1 = 2 N' - 1``, the minimal count of a rigid periodic packing (Goodrich, Liu &
Nagel, PRL 109, 095704 (2012)): d (N' - 1) non-trivial degrees of freedom once the two global
translations are discounted, plus one state of self-stress to carry a positive pressure. A
periodic pack at the jamming onset has this count; the paper's 2 N' is one contact above it,
which is why the accepted pressure falls with N (measured: P ~ 1e-4..8e-4 at N = 64,
2e-8..7e-7 at N = 1,024), and why the accept window reaches up to 1e-3.

Contacts and the pressure window. A contact is a pair with relative overlap
``1 - r_ij / R_ij > contact_overlap`` (default 1e-12) at the final relaxed state. With
``force_tol = 1e-13`` (defaults for N <= 1,024) a pair that carries no force (a rattler's touch)
overlaps by at most about ``force_tol * R_ij / 2 ~ 6e-14``, while the backbone's contacts
overlap by ~P/2 on average and its weakest ones by 1e-3..1e-4 of that. A state is accepted
only if no pair at all overlaps by between 0.1 and 10 times ``contact_overlap``
(``info["ambiguous_pairs"] == 0``); otherwise the pack is swollen further. In a 20-pack
N = 1,024 run, a pack accepted at P = 2.5e-10 (before this rule) had a pair at 7.7e-13, so the
accept window starts at P = 1e-9; the design notes found "overlap > 0" meaningless at
P ~ 1e-12. Its top, 1e-3, is needed by small packs only (above) and keeps them within ~1e-3 in
phi of jamming. Stage 1 aims at P ~ 1e-7 (1e-8 .. 1e-6), where the design notes' prototype
found n - 2 N' between -2 and +2.

Larger packs. The pressure of an exactly isostatic state falls like N^-1.44 and the number of
contacts grows like N, so at a fixed ``contact_overlap`` the chance that some weak contact falls
in the ambiguity band grows steeply with N: with the earlier defaults (both tolerances growing
as sqrt(N / 1024) with the round-off of absolute positions) the traced N = 8,192 searches found
2 N' states only at P = 9.5e-9..3.6e-8 and rejected every one for ambiguous pairs (three states
in two packs), and 4 of 5 packs gave up. FIRE therefore works on displacements from
the last pair-list build (``_fire``; forces resolved to ~1e-15 at any N), ``force_tol`` is
``1e-13 * 1024 / N`` above N = 1,024, and ``contact_overlap`` is ``10 * force_tol`` but at least
``2.5e-15 sqrt(N)``, ten times the round-off of an overlap computed from absolute positions in
a box of side ~sqrt(N) (N = 8,192: force_tol 1.25e-14, contact_overlap 2.3e-13, against
2.8e-13 and 2.8e-12 before). The returned network's own ``max_force_residual`` is then set by
that round-off (~1e-13 at N = 8,192), not by ``force_tol``.
``info["min_contact_overlap"]`` and ``info["max_gap_overlap"]`` (the largest overlap of a pair of
returned beads that is not a contact, 0 when none; both 0 for a pack without contacts) record
how clean the separation is.

Returned network: rattlers removed, positions in [0, L), box (L, L), periodic (True, True), and
lengths rescaled so that ``2 * mean(radii)`` of the returned beads is exactly 1.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import numpy as np

from isostatic.errors import InvalidArgumentError
from isostatic.network import ContactNetwork
from isostatic.packs import _fire
from isostatic.seeding import as_generator

__all__ = ["default_tolerances", "isostatic_target", "jammed", "remove_rattlers"]

_TARGETS = ("paper", "goodrich")
_DISPERSITIES = ("bidisperse", "polydisperse")
_MIN_BEADS = 16
# dP/dphi of relaxed harmonic bidisperse-1.4 packs just above jamming, measured: 0.77-0.92 at
# N = 1,024-2,048. Used only until two jammed states give the secant.
_BULK_SLOPE = 0.8
# Stage 2 leaves a branch once its bracket spans less than this fraction of the pressure.
_STUCK_FRACTION = 0.02
# Restarts from a jolted pack when a branch has no target count; jolt amplitude (diameters).
_MAX_RESTARTS = 5
_KICK = 1e-2
# Stage 2 leaves a branch whose contact network is predicted to keep its excess contacts down to
# the accept window's floor (_opening_pressure; module docstring, point 3).
_FLOOR_BOUND = True
# Restarts draw new random positions at phi_init (restart's docstring) instead of jolting.
_FRESH_RESTART = True
_TARGETED = True  # single-state pressure-targeted step in stage 1 (measured, see BENCHMARKS)
# Stage 1 reaches the pressure window from above, by decompressions of at most this factor.
_DESCENT = 10.0
# Times per stage 1 that a pack which came unjammed below a jammed state swells again (then the
# bracket between them is bisected).
_MAX_LOST = 3
# Round-off of an overlap computed from absolute positions, per sqrt(N): ~10 ulp of the box side
# (L ~ sqrt(N) mean diameters, ulp(L) ~ 2.2e-16 L), so that the ambiguity band's lower edge,
# contact_overlap / 10, stays above it.
_ROUND_OFF = 2.5e-15


def isostatic_target(n_nonrattlers: int, target: str = "paper") -> int:
    """Isostatic contact count for ``n_nonrattlers`` beads in a periodic 2-D box.

    ``"paper"``: ``2 N'``; ``"goodrich"``: ``2 N' - 1``. See the module docstring.
    """
    if target not in _TARGETS:
        raise InvalidArgumentError(f"target must be one of {_TARGETS}; got {target!r}")
    return 2 * int(n_nonrattlers) - (1 if target == "goodrich" else 0)


def remove_rattlers(n_beads: int, contacts: np.ndarray, min_contacts: int = 3) -> np.ndarray:
    """Mask of non-rattlers after iterative removal of beads with < ``min_contacts`` contacts.

    Parameters
    ----------
    n_beads : int
    contacts : ndarray, shape (n, 2), int
    min_contacts : int
        Beads with fewer contacts (counting only contacts with surviving beads) are removed,
        repeatedly until none is left.

    Returns
    -------
    ndarray, shape (N,), bool
        True for the beads that remain.
    """
    contacts = np.asarray(contacts, dtype=np.int64).reshape(-1, 2)
    alive = np.ones(n_beads, dtype=bool)
    while True:
        live = alive[contacts[:, 0]] & alive[contacts[:, 1]]
        z = np.bincount(contacts[live].ravel(), minlength=n_beads)
        keep = alive & (z >= min_contacts)
        if np.array_equal(keep, alive):
            return alive
        alive = keep


@dataclass(frozen=True)
class _Eval:
    """One relaxed state: its packing fraction, pressure and contact count."""

    phi: float
    pressure: float
    contacts: int
    nonrattlers: int
    excess: int  # contacts - target
    ambiguous: int  # pairs with overlap within a factor 10 of contact_overlap
    jammed: bool  # converged with P > p_floor (not stopped early as unjammed)
    # The counted contacts' pair keys i * N + j (sorted) and their overlaps, for stage 2's
    # prediction of the pressure at which this contact network first loses a contact.
    network: tuple[np.ndarray, np.ndarray] | None = field(repr=False, compare=False, default=None)


def _radii(n_beads: int, alpha: float, dispersity: str, rng: np.random.Generator) -> np.ndarray:
    if dispersity == "bidisperse":
        radii = np.ones(n_beads)
        radii[n_beads // 2 :] = alpha
    else:
        radii = rng.uniform(1.0, alpha, size=n_beads)
    return radii / (2.0 * radii.mean())


def _validate(n_beads, alpha, dispersity, target, kw) -> None:
    if isinstance(n_beads, bool) or not isinstance(n_beads, (int, np.integer)):
        raise InvalidArgumentError(f"n_beads must be an integer; got {n_beads!r}")
    if n_beads < _MIN_BEADS:
        raise InvalidArgumentError(f"n_beads must be >= {_MIN_BEADS}; got {n_beads}")
    if (
        isinstance(alpha, bool)
        or not isinstance(alpha, (int, float, np.integer, np.floating))
        or not (np.isfinite(alpha) and alpha >= 1.0)
    ):
        raise InvalidArgumentError(f"alpha must be finite and >= 1; got {alpha!r}")
    if dispersity not in _DISPERSITIES:
        raise InvalidArgumentError(f"dispersity must be one of {_DISPERSITIES}; got {dispersity!r}")
    if target not in _TARGETS:
        raise InvalidArgumentError(f"target must be one of {_TARGETS}; got {target!r}")
    phi_init = kw["phi_init"]
    if not (0.05 <= phi_init <= 0.82):
        raise InvalidArgumentError(
            f"phi_init must lie in [0.05, 0.82] (below jamming); got {phi_init!r}"
        )
    for name in ("dphi0", "dphi_min", "force_tol", "contact_overlap", "dt0", "dt_max", "skin"):
        value = kw[name]
        if not (np.isfinite(value) and value > 0):
            raise InvalidArgumentError(f"{name} must be finite and positive; got {value!r}")
    if kw["dphi_min"] >= kw["dphi0"]:
        raise InvalidArgumentError(
            f"dphi_min must be < dphi0 = {kw['dphi0']}; got {kw['dphi_min']!r}"
        )
    if kw["dt_max"] < kw["dt0"]:
        raise InvalidArgumentError(f"dt_max must be >= dt0 = {kw['dt0']}; got {kw['dt_max']!r}")
    for name in ("pressure_window", "accept_window"):
        lo, hi = kw[name]
        if not (np.isfinite(lo) and np.isfinite(hi) and 0 < lo < hi):
            raise InvalidArgumentError(
                f"{name} must be (lo, hi) with 0 < lo < hi; got {kw[name]!r}"
            )
    plo, phi_ = kw["pressure_window"]
    alo, ahi = kw["accept_window"]
    if not (alo <= plo and phi_ <= ahi):
        raise InvalidArgumentError(
            f"pressure_window {kw['pressure_window']!r} must lie inside "
            f"accept_window {kw['accept_window']!r}"
        )
    if kw["contact_overlap"] <= kw["force_tol"]:
        raise InvalidArgumentError(
            f"contact_overlap must exceed force_tol = {kw['force_tol']} so that force-free "
            f"touches are not counted; got {kw['contact_overlap']!r}"
        )
    for name in ("max_steps", "max_minimisations"):
        value = kw[name]
        if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < 1:
            raise InvalidArgumentError(f"{name} must be a positive integer; got {value!r}")


class _Fail(Exception):
    """The build gives up (a budget spent, a minimisation that did not converge)."""


class _Stuck(Exception):
    """This branch of states has no target count inside the accept window."""


def _settings(n_beads, alpha, *, force_tol, contact_overlap, dt0, dt_max, **given) -> dict:
    """The keyword settings of :func:`jammed`, with the size-dependent defaults filled in.

    ``given`` holds the other keywords (``phi_init`` ... ``max_minimisations``) in the order of
    :func:`jammed`'s signature, which is the order they are recorded in ``info``.
    """
    good_n = isinstance(n_beads, (int, np.integer)) and not isinstance(n_beads, bool)
    good_alpha = isinstance(alpha, (int, float, np.floating)) and np.isfinite(alpha)
    if good_n and n_beads > 0 and good_alpha and alpha >= 1:  # else _validate names the error
        default = default_tolerances(int(n_beads), float(alpha))
        force_tol = default["force_tol"] if force_tol is None else force_tol
        if contact_overlap is None:
            contact_overlap = max(10 * force_tol, default["contact_overlap"])
        dt_max = default["dt_max"] if dt_max is None else dt_max
        dt0 = 0.2 * dt_max if dt0 is None else dt0
    kw = dict(
        phi_init=given["phi_init"],
        dphi0=given["dphi0"],
        dphi_min=given["dphi_min"],
        pressure_window=tuple(given["pressure_window"]),
        accept_window=tuple(given["accept_window"]),
        force_tol=force_tol,
        contact_overlap=contact_overlap,
        dt0=dt0,
        dt_max=dt_max,
        skin=given["skin"],
        max_steps=given["max_steps"],
        max_minimisations=given["max_minimisations"],
    )
    return kw


class _Protocol:
    """One build's mutable state (positions, box, counters, trace) and its two stages.

    The steps of :func:`jammed` (module docstring): ``relax`` (one FIRE minimisation at a packing
    fraction), ``evaluate`` (pressure and contact count of the relaxed state), ``reach_window``
    (stage 1), ``count_search`` (stage 2) and ``restart`` (leave a branch with no target count).
    ``x`` is changed in place throughout.
    """

    def __init__(self, x, radii, box, rng, *, target: str, kw: dict, trace: bool):
        self.x = x
        self.radii = radii
        self.area = float(np.pi * np.sum(radii**2))
        self.box = box
        self.rng = rng
        self.n_beads = x.shape[0]
        self.target = target
        self.kw = kw
        self.trace = trace
        self.counters = {
            "steps": 0, "minimisations": 0, "unjammed_stops": 0, "rebuilds": 0, "restarts": 0
        }  # fmt: skip
        self.history: list[tuple] = []
        self.p_lo, self.p_hi = kw["pressure_window"]
        self.a_lo, self.a_hi = kw["accept_window"]
        # Below this the relaxed state is unjammed: force_tol bounds its residual overlaps.
        self.p_floor = 100.0 * kw["force_tol"]

    def relax(self, phi: float, stage: int, p_decision: float | None = None) -> _Eval:
        kw, counters = self.kw, self.counters
        force_tol, max_minimisations = kw["force_tol"], kw["max_minimisations"]
        if counters["minimisations"] >= max_minimisations:
            raise _Fail(f"minimisation budget max_minimisations={max_minimisations} spent")
        new_box = math.sqrt(self.area / phi)
        self.x *= new_box / self.box
        self.box = box = new_box
        # FIRE may stop as soon as the energy proves the relaxed state unjammed for the decision
        # this stage makes (P below p_lo in stage 1, below a_lo in stage 2): the virial pressure
        # is at most sum(overlap) / A <= sqrt(3 N E) / A (Cauchy-Schwarz over at most 3 N
        # overlapping pairs), and FIRE only lowers E further. Near jamming an unjammed state
        # otherwise takes 1e5 steps to shed its last 1e-13 of overlap. A stage-1 descent decides
        # only whether the pack stayed jammed near its target pressure (reach_window).
        if p_decision is None:
            p_decision = self.a_lo if stage == 2 else self.p_lo
        e_stop = (0.01 * p_decision * box * box) ** 2 / (3.0 * self.n_beads)
        t0 = time.perf_counter()
        status, steps, fmax, _, rebuilds = _fire.fire_minimise(
            self.x, self.radii, box, force_tol, kw["dt0"], kw["dt_max"], kw["max_steps"],
            kw["skin"], e_stop,
        )  # fmt: skip
        seconds = time.perf_counter() - t0
        counters["steps"] += int(steps)
        counters["minimisations"] += 1
        counters["rebuilds"] += int(rebuilds)
        unjammed = status == _fire.UNJAMMED
        if unjammed:
            counters["unjammed_stops"] += 1
        elif status != _fire.CONVERGED:
            why = "step budget max_steps" if status == _fire.STEP_BUDGET else "FIRE stalled"
            raise _Fail(
                f"minimisation at phi={phi:.10f} did not converge ({why}; "
                f"max force {fmax:.3e} > force_tol={force_tol:g} after {steps} steps)"
            )
        ev = self.evaluate(phi, unjammed)
        if self.trace:
            self.history.append(
                (ev.phi, ev.pressure, ev.contacts, ev.nonrattlers, ev.excess, int(steps), stage,
                 int(rebuilds), seconds, ev.ambiguous, ev.jammed)
            )  # fmt: skip
        return ev

    def evaluate(self, phi: float, unjammed: bool = False) -> _Eval:
        contact_overlap = self.kw["contact_overlap"]
        pairs, overlap = _fire.overlapping_pairs(self.x, self.radii, self.box)
        pressure = _virial_pressure(self.x, self.radii, self.box, pairs)
        touching = overlap > contact_overlap
        alive = remove_rattlers(self.n_beads, pairs[touching])
        n_alive = int(alive.sum())
        # The counted contacts: touching pairs of non-rattlers.
        counted = touching & alive[pairs[:, 0]] & alive[pairs[:, 1]]
        n_c = int(np.count_nonzero(counted))
        excess = n_c - isostatic_target(n_alive, self.target)
        band = (overlap > 0.1 * contact_overlap) & (overlap <= 10.0 * contact_overlap)
        jam = not unjammed and pressure > self.p_floor
        keys = pairs[counted, 0].astype(np.int64) * self.n_beads + pairs[counted, 1]
        order = np.argsort(keys, kind="stable")
        return _Eval(phi, pressure, n_c, n_alive, excess, int(np.count_nonzero(band)), jam,
                     (keys[order], overlap[counted][order]))  # fmt: skip

    def reach_window(self, ev: _Eval, first_step: float) -> tuple[_Eval, list[_Eval], _Eval | None]:
        """Stage 1: from ``ev``, a relaxed state with its pressure inside pressure_window.

        ``first_step`` is the first swelling step (``dphi0``, twice that after a restart's
        decompression, so that the pack does not land next to the old jamming point).
        """
        dphi0, dphi_min = self.kw["dphi0"], self.kw["dphi_min"]
        p_lo, p_hi = self.p_lo, self.p_hi
        lo: _Eval | None = None  # largest phi with P < p_lo
        hi: _Eval | None = None  # smallest phi with P > p_hi
        jammed_states: list[_Eval] = []
        softenings = 0
        lost = 0
        p_star = math.sqrt(p_lo * p_hi)
        while not (ev.jammed and p_lo <= ev.pressure <= p_hi):
            if not ev.jammed and hi is not None and lost < _MAX_LOST:
                # A relaxation below a jammed state ended unjammed: the pack has rearranged and
                # its jamming point moved (by up to 5e-4 in phi, measured at N = 8,192). Between
                # here and hi every relaxation would re-form the network (2e5-1e6 FIRE steps
                # each, against 2e4-1e5 for a decompression from above), so swell again and
                # come down from above on the new branch.
                lost += 1
                hi = None
                jammed_states = []
            if ev.jammed:
                jammed_states.append(ev)
            if not ev.jammed or ev.pressure < p_lo:
                lo = ev if lo is None or ev.phi > lo.phi else lo
            else:
                hi = ev if hi is None or ev.phi < hi.phi else hi
            if hi is not None and lo is not None and hi.phi - lo.phi < dphi_min:
                # Hysteresis: the jammed state above was reached by another path and the pack
                # approached from below does not jam there. Forget it and swell again from
                # here, more gently each time (bounded by max_minimisations).
                softenings += 1
                hi = None
                jammed_states = [s for s in jammed_states if s.phi <= lo.phi]
            # From above: jammed above the window with no jammed state below it yet.
            descend = (
                ev.jammed and ev.pressure > p_hi and not any(s.phi < ev.phi for s in jammed_states)
            )
            p_decision = None  # relax's default for stage 1 (p_lo)
            if hi is None:
                phi = ev.phi + first_step * 0.5**softenings
                first_step = dphi0
            elif descend:
                phi, p_target = _descent_phi(ev, jammed_states, p_star, lo)
                # Stop early once the energy proves P < 1e-3 p_target: the pack came unjammed.
                p_decision = max(p_lo, 0.1 * p_target)
            elif lo is None:
                phi = ev.phi - dphi0
            else:
                phi = _next_phi(lo, hi, jammed_states, p_star)
            ev = self.relax(phi, 1, p_decision)
        jammed_states.append(ev)
        return ev, jammed_states, lo

    def count_search(self, ev: _Eval, slope: float) -> _Eval:
        """Stage 2: bracketed search on the contact count; returns the accepted state."""
        dphi0, dphi_min = self.kw["dphi0"], self.kw["dphi_min"]
        a_lo, a_hi = self.a_lo, self.a_hi
        dphi = min(0.5 * ev.pressure / slope, dphi0)
        direction = 0
        swell: _Eval | None = None  # largest phi whose relaxed state wants swelling
        shrink: _Eval | None = None  # smallest phi whose relaxed state wants shrinking
        p_ref = ev.pressure  # pressure of the latest jammed state
        hyperstatic: list[_Eval] = []  # jammed, excess > 0
        while True:
            jammed_ = ev.jammed and ev.pressure > a_lo
            if jammed_:
                p_ref = ev.pressure
            if ev.excess == 0 and jammed_ and ev.pressure <= a_hi and ev.ambiguous == 0:
                return ev
            if _FLOOR_BOUND and jammed_ and ev.excess > 0:
                # Two hyperstatic states with the same contacts: on a fixed network the overlaps
                # are linear in phi, so the pressure of the network's first lost contact is
                # known. Below the accept window's floor: no target count on this branch.
                keys, overlap = ev.network
                for other in reversed(hyperstatic):
                    keys_o, overlap_o = other.network
                    if np.array_equal(keys, keys_o):
                        p_open = _opening_pressure(
                            ev, overlap, other, overlap_o, self.kw["contact_overlap"]
                        )
                        if p_open < a_lo:
                            raise _Stuck(
                                f"the contact network keeps {ev.excess:+d} contacts relative to "
                                f"the target down to P={p_open:.3e} (predicted from P="
                                f"{other.pressure:.3e} and {ev.pressure:.3e}), below the accept "
                                f"window's floor {a_lo:g}"
                            )
                        break
                hyperstatic.append(ev)
            # Hyperstatic or over-compressed: shrink. Hypostatic, unjammed, or a contact too
            # weak to count unambiguously: swell.
            want = -1 if jammed_ and (ev.excess > 0 or ev.pressure > a_hi) else 1
            if want > 0:
                swell = ev if swell is None or ev.phi > swell.phi else swell
            else:
                shrink = ev if shrink is None or ev.phi < shrink.phi else shrink
            if swell is not None and shrink is not None:
                phi = _bracketed_phi(swell, shrink, ev, slope, p_ref, dphi_min, a_lo)
            else:
                # Not yet bracketed: double the step in the same direction (the paper keeps it
                # fixed, which costs O(range / dphi) minimisations for the same end point).
                if direction == want:
                    dphi *= 2.0
                direction = want
                if dphi < dphi_min:
                    raise _Stuck(
                        f"packing-fraction step fell below dphi_min={dphi_min:g} with "
                        f"{ev.excess:+d} contacts relative to the target at P={ev.pressure:.3e}"
                    )
                phi = ev.phi + direction * dphi
            ev = self.relax(phi, 2)

    def restart(self, ev: _Eval, slope: float) -> _Eval:
        """Leave the branch of ``ev``: a new random state at phi_init, relaxed (returned).

        The old rule (decompress by dphi0 below the extrapolated jamming point, jolt every bead
        by up to _KICK diameters, swell again) returned the pack to the same jammed state:
        measured, N = 2,048, ``SeedSequence([2012, 2048, 8])``, three successive restarts
        re-jammed at the same phi to 1e-10 with the same contact count (benchmarks/README.md).
        Branches of one pack were therefore not independent, and a pack whose branch had no
        target count in the accept window gave up after _MAX_RESTARTS. New positions drawn from
        the build's generator make each branch an independent draw.
        """
        if _FRESH_RESTART:
            phi = self.kw["phi_init"]
            self.box = math.sqrt(self.area / phi)
            self.x[:] = self.rng.uniform(0.0, self.box, size=self.x.shape)
            return self.relax(phi, 0)
        dphi0 = self.kw["dphi0"]
        phi_j = ev.phi - max(ev.pressure, 0.0) / slope
        new_box = math.sqrt(self.area / (phi_j - dphi0))
        self.x *= new_box / self.box
        self.box = new_box
        self.x += self.rng.uniform(-_KICK, _KICK, size=self.x.shape)
        return self.relax(phi_j - dphi0, 0)

    def run(self, phi: float) -> tuple[str, str]:
        """Both stages from the initial state at ``phi``, restarts included: (status, reason)."""
        try:
            ev = self.relax(phi, 1)
            first_step = self.kw["dphi0"]
            while True:
                ev, jammed_states, _ = self.reach_window(ev, first_step)
                slope = _slope(ev, jammed_states)
                if not slope > 0:
                    slope = _BULK_SLOPE
                try:
                    ev = self.count_search(ev, slope)
                    return "isostatic", ""
                except _Stuck as stuck:
                    if self.counters["restarts"] >= _MAX_RESTARTS:
                        raise _Fail(f"{stuck}; gave up after {_MAX_RESTARTS} restarts") from None
                    self.counters["restarts"] += 1
                    ev = self.restart(ev, slope)
                    first_step = (1.0 if _FRESH_RESTART else 2.0) * self.kw["dphi0"]
        except _Fail as fail:
            return "gave_up", str(fail)

    def info_extra(self, identity: dict, t_start: float) -> dict:
        """``identity``, then the build's counters, time, trace and settings (for ``info``)."""
        counters = self.counters
        return dict(
            **identity,
            minimiser_steps=counters["steps"],
            minimisations=counters["minimisations"],
            unjammed_stops=counters["unjammed_stops"],
            pair_list_builds=counters["rebuilds"],
            restarts=counters["restarts"],
            build_time=time.perf_counter() - t_start,
            **({"trace": self.history} if self.trace else {}),
            **{k: (list(v) if isinstance(v, tuple) else v) for k, v in self.kw.items()},
        )


def _opening_pressure(a: _Eval, overlap_a, b: _Eval, overlap_b, contact_overlap: float) -> float:
    """Pressure at which a contact network first loses a contact on decompression.

    ``a`` and ``b`` are two relaxed states with the same contacts (``overlap_a``, ``overlap_b``:
    their overlaps, same order). While the network is fixed, the equilibrium overlaps and the
    pressure of harmonic disks are linear in phi (the geometry moves by ~P, 1e-7 d); each
    overlap is extrapolated to the phi where it falls to ``contact_overlap`` (where the count
    drops), and the pressure there is returned (0 when no overlap falls).
    """
    hi, lo = (a, b) if a.phi > b.phi else (b, a)
    ov_hi, ov_lo = (overlap_a, overlap_b) if a.phi > b.phi else (overlap_b, overlap_a)
    rate = (ov_hi - ov_lo) / (hi.phi - lo.phi)  # d overlap / d phi
    falling = rate > 0
    if not np.any(falling):
        return 0.0
    phi_open = float(np.max(lo.phi - (ov_lo[falling] - contact_overlap) / rate[falling]))
    p_rate = (hi.pressure - lo.pressure) / (hi.phi - lo.phi)
    return max(0.0, lo.pressure + (min(phi_open, lo.phi) - lo.phi) * p_rate)


def _bracketed_phi(swell, shrink, ev, slope, p_ref, dphi_min, a_lo) -> float:
    """Stage 2's next phi inside the bracket (swell.phi, shrink.phi); raises _Stuck at its end.

    Bisection: stepping on by the halved dphi (the paper's rule) lands again and again on phi
    values already bracketed out (module docstring).
    """
    half = 0.5 * (shrink.phi - swell.phi)
    if half < dphi_min:
        raise _Stuck(
            f"the bracket's half-width {half:.3e} fell below dphi_min={dphi_min:g} "
            f"with {ev.excess:+d} contacts relative to the target at "
            f"P={ev.pressure:.3e}"
        )
    if half * slope < _STUCK_FRACTION * p_ref:
        # The bracket spans less than a few per cent of the pressure: the count jumps over the
        # target there (or the target lies below the accept window), and bisecting on to
        # dphi_min would only locate the jump.
        raise _Stuck(
            f"the contact count jumps over the target near P={p_ref:.3e} "
            f"({ev.excess:+d} contacts relative to the target at P={ev.pressure:.3e})"
        )
    phi = swell.phi + half
    if not (swell.jammed and swell.pressure > a_lo):
        # Swell end unjammed (or below the accept floor): the midpoint can land on phi_J itself,
        # where a relaxation costs 6e4-1.6e5 FIRE steps (measured, N = 2,048) against ~1e4 for
        # halving the pressure. Aim at half the shrink end's pressure on P = slope (phi - phi_J);
        # bisect if that guess lies within 5 % of the bracket of either end.
        guess = shrink.phi - 0.5 * shrink.pressure / slope
        margin = 0.05 * (shrink.phi - swell.phi)
        if swell.phi + margin < guess < shrink.phi - margin:
            phi = guess
    return phi


def jammed(
    n_beads: int,
    alpha: float = 1.4,
    seed: int | np.random.SeedSequence | np.random.Generator | None = None,
    *,
    dispersity: str = "bidisperse",
    target: str = "paper",
    phi_init: float = 0.80,
    dphi0: float = 2e-3,
    dphi_min: float = 1e-12,
    pressure_window: tuple[float, float] = (1e-8, 1e-6),
    accept_window: tuple[float, float] = (1e-9, 1e-3),
    force_tol: float | None = None,
    contact_overlap: float | None = None,
    dt0: float | None = None,
    dt_max: float | None = None,
    skin: float = 0.1,
    max_steps: int = 2_000_000,
    max_minimisations: int = 400,
    trace: bool = False,
) -> ContactNetwork:
    """Build an isotropic, isostatic jammed pack by the O'Hern protocol (paper Sec. IV.A).

    Parameters
    ----------
    n_beads : int
        Number of beads N placed (>= 16); rattlers are removed from the result.
    alpha : float
        Size ratio (>= 1): bidisperse radii R and alpha R (50:50, N // 2 small beads), or
        polydisperse radii uniform on [R, alpha R].
    seed : int, SeedSequence or Generator
        Source of the random radii (polydisperse) and initial positions. Required.
    dispersity : {"bidisperse", "polydisperse"}
    target : {"paper", "goodrich"}
        Isostatic contact count ``2 N'`` or ``2 N' - 1`` (module docstring).
    phi_init : float
        Packing fraction of the random initial state.
    dphi0 : float
        Packing-fraction step of the initial swelling.
    dphi_min : float
        Floor of the packing-fraction step; below it the build gives up.
    pressure_window : (float, float)
        Relaxed pressure (eps / d**2) sought by stage 1 before the contact-count bisection.
    accept_window : (float, float)
        Pressures at which the target contact count is accepted.
    force_tol : float, optional
        Convergence threshold of every minimisation on max_i |F_i| (eps / d). Default
        ``1e-13 * min(1, 1024 / N)`` (module docstring, "Larger packs").
    contact_overlap : float, optional
        Relative overlap ``1 - r / R_ij`` above which a pair is a contact. Default
        ``max(10 * force_tol, 1e-12 * min(1, 1024 / N), 2.5e-15 * sqrt(N))``.
    dt0, dt_max : float, optional
        FIRE initial and largest time step (mass 1, eps 1, d 1). Default
        ``dt_max = 0.35 * d_min`` (d_min the smallest bead diameter, about a third of the
        harmonic stability limit of the stiffest contacts) and ``dt0 = dt_max / 5``. FIRE is very
        sensitive to this: dt_max = 0.5 for alpha = 1.4 costs 20-40x more steps.
    skin : float
        Verlet-list skin (diameters); the cell list is rebuilt when a bead has moved skin / 2.
        0.1 costs 13-22 % less per FIRE step than 0.3 (fewer candidate pairs) for ~1 rebuild
        per 1,000 steps.
    max_steps : int
        FIRE step budget of one minimisation.
    max_minimisations : int
        Budget of minimisations for the whole build.
    trace : bool
        Record ``info["trace"]``: one ``(phi, pressure, contacts, nonrattlers, excess, steps,
        stage, pair_list_builds, seconds, ambiguous_pairs, jammed)`` tuple per minimisation;
        stage 1 (pressure window), 2 (contact count) or 0 (relaxation after a restart's jolt);
        ``jammed`` is False for a state FIRE stopped as unjammed or with P below 100 force_tol.

    Returns
    -------
    ContactNetwork
        Non-rattler beads and their contacts, periodic in x and y; lengths in mean diameters
        of the returned beads. ``info`` holds ``builder``, ``status`` ("isostatic" or
        "gave_up"), ``reason``, ``target`` (name), ``target_contacts``, ``excess``
        (contacts - target_contacts), ``phi`` (all beads, rattlers included), ``phi_backbone``
        (returned beads only), ``pressure`` (eps / d**2 of the returned network, virial
        ``sum f r / (2 L**2)``), ``max_force_residual`` (largest net force on a returned bead
        from the returned contacts, eps / d), ``minimiser_steps``, ``minimisations``,
        ``restarts``, ``unjammed_stops``, ``pair_list_builds``, ``contacts``, ``nonrattlers``,
        ``rattlers``, ``n_beads``, ``alpha``, ``dispersity``,
        ``min_contact_overlap``, ``max_gap_overlap``, ``build_time`` (s) and the parameters.

    Raises
    ------
    ValueError
        For bad parameters (named in the message), before any work.
    """
    kw = _settings(
        n_beads, alpha, phi_init=phi_init, dphi0=dphi0, dphi_min=dphi_min,
        pressure_window=pressure_window, accept_window=accept_window, force_tol=force_tol,
        contact_overlap=contact_overlap, dt0=dt0, dt_max=dt_max, skin=skin, max_steps=max_steps,
        max_minimisations=max_minimisations,
    )  # fmt: skip
    _validate(n_beads, alpha, dispersity, target, kw)
    rng = as_generator(seed)
    t_start = time.perf_counter()
    n_beads = int(n_beads)
    alpha = float(alpha)

    radii = _radii(n_beads, alpha, dispersity, rng)
    box = math.sqrt(float(np.pi * np.sum(radii**2)) / phi_init)
    x = rng.uniform(0.0, box, size=(n_beads, 2))
    build = _Protocol(x, radii, box, rng, target=target, kw=kw, trace=trace)
    status, reason = build.run(phi_init)
    identity = dict(builder="jammed", n_beads=n_beads, alpha=alpha, dispersity=dispersity)
    return _finish(
        build.x, radii, build.box, status=status, reason=reason, target=target,
        contact_overlap=kw["contact_overlap"], info_extra=build.info_extra(identity, t_start),
    )  # fmt: skip


def default_tolerances(n_beads: int, alpha: float) -> dict[str, float]:
    """Default ``force_tol``, ``contact_overlap``, ``dt0`` and ``dt_max`` of :func:`jammed`.

    Parameters
    ----------
    n_beads : int
        Number of beads N.
    alpha : float
        Size ratio (sets the smallest diameter, hence the time steps).

    Returns
    -------
    dict
        ``force_tol`` (eps / d, ``1e-13 min(1, 1024 / N)``), ``contact_overlap`` (d; for the
        default ``force_tol``: ``jammed`` takes ``max(10 * force_tol, this)`` for a given one),
        ``dt0`` and ``dt_max`` (FIRE time steps, units of sqrt(m d^2 / eps)).
    """
    # The weakest contacts of an exactly isostatic pack get weaker with N (the pressure at which
    # it has 2 N' contacts falls like N^-1.44), so the count must be resolved more finely: FIRE
    # works on displacements (round-off ~1e-16, _fire) and converges to 1e-15 at any N.
    force_tol = 1e-13 * min(1.0, 1024 / n_beads)
    # Overlaps are classified from the absolute positions, whose round-off grows with the box
    # (side ~ sqrt(N) diameters): keep the ambiguity band's lower edge above it.
    contact_overlap = max(10 * force_tol, _ROUND_OFF * math.sqrt(n_beads))
    d_min = 2.0 / (1.0 + alpha)  # smallest diameter when the mean diameter is 1
    dt_max = 0.35 * d_min
    return dict(
        force_tol=force_tol, contact_overlap=contact_overlap, dt0=0.2 * dt_max, dt_max=dt_max
    )


def _virial_pressure(x, radii, box, pairs) -> float:
    """``sum_contacts f_ij r_ij / (2 L**2)`` for the harmonic potential (eps / d**2)."""
    if pairs.shape[0] == 0:
        return 0.0
    d = x[pairs[:, 1]] - x[pairs[:, 0]]
    d -= box * np.floor(d / box + 0.5)
    r = np.hypot(d[:, 0], d[:, 1])
    rij = radii[pairs[:, 0]] + radii[pairs[:, 1]]
    f = 2.0 * np.clip(1.0 - r / rij, 0.0, None) / rij
    return float(np.sum(f * r) / (2.0 * box * box))


def _slope(ev: _Eval, states: list[_Eval]) -> float:
    """dP/dphi from the jammed state nearest in phi to ``ev`` (0 if none)."""
    others = [s for s in states if s.phi != ev.phi]
    if not others:
        return 0.0
    s = min(others, key=lambda s: abs(s.phi - ev.phi))
    return (s.pressure - ev.pressure) / (s.phi - ev.phi)


def _descent_phi(ev: _Eval, jammed_states: list[_Eval], p_star: float, lo) -> tuple[float, float]:
    """Decompression step from the jammed state ``ev`` (above the window) towards ``p_star``.

    Returns the packing fraction and the pressure it aims at.

    The target pressure is at most a factor ``_DESCENT`` below ``ev``'s (a factor 3 while the
    slope dP/dphi is only the measured ``_BULK_SLOPE``), so that a slope error of tens of per
    cent still leaves the pack jammed: a relaxation that ends below phi_J costs 1e5 FIRE steps,
    one from a jammed state by a factor <= 10 in pressure 3e3-1e4 (measured, benchmarks/README.md).
    """
    # The caller descends only while no jammed state lies below ``ev``: the nearest one is the
    # previous step above it.
    slope = _slope(ev, jammed_states)
    factor = _DESCENT
    if not slope > 0:
        slope, factor = _BULK_SLOPE, min(3.0, _DESCENT)
    target = max(p_star, ev.pressure / factor)
    phi = ev.phi - (ev.pressure - target) / slope
    if lo is not None and phi <= lo.phi:
        phi = 0.5 * (lo.phi + ev.phi)
    return phi, target


def _next_phi(lo: _Eval, hi: _Eval, jammed_states: list[_Eval], p_star: float) -> float:
    """Next trial phi inside (lo.phi, hi.phi).

    Above jamming the harmonic pressure is close to linear in phi, ``P = k (phi - phi_J)``, so
    phi_J is extrapolated and the phi of pressure ``p_star`` tried first: from the two jammed
    states nearest to ``p_star`` (in log P), or from ``hi`` alone with the measured slope
    ``_BULK_SLOPE`` while it is the only one; bisection when the guess leaves the bracket.
    """
    mid = 0.5 * (lo.phi + hi.phi)
    margin = 0.02 * (hi.phi - lo.phi)
    guess = None
    if len(jammed_states) >= 2:
        a, b = sorted(jammed_states, key=lambda s: abs(math.log(s.pressure / p_star)))[:2]
        if a.phi != b.phi and a.pressure != b.pressure:
            guess = a.phi + (p_star - a.pressure) * (b.phi - a.phi) / (b.pressure - a.pressure)
    elif _TARGETED:
        guess = hi.phi - (hi.pressure - p_star) / _BULK_SLOPE
    if guess is not None and lo.phi + margin < guess < hi.phi - margin:
        return guess
    return mid


def _finish(x, radii, box, *, status, reason, target, contact_overlap, info_extra):
    n_beads = x.shape[0]
    pairs, overlap = _fire.overlapping_pairs(x, radii, box)
    is_contact = overlap > contact_overlap
    contacts = pairs[is_contact]
    alive = remove_rattlers(n_beads, contacts)
    keep = np.flatnonzero(alive)
    new_index = -np.ones(n_beads, dtype=np.int64)
    new_index[keep] = np.arange(keep.size)
    both = alive[pairs[:, 0]] & alive[pairs[:, 1]]
    kept_contacts = new_index[pairs[both & is_contact]]
    gap = overlap[both & ~is_contact]
    min_contact = float(overlap[both & is_contact].min()) if kept_contacts.size else 0.0
    phi_all = float(np.pi * np.sum(radii**2) / box**2)

    if keep.size:
        scale = 1.0 / (2.0 * float(np.mean(radii[keep])))
    else:
        scale = 1.0
    r_out = radii[keep] * scale
    box_out = box * scale
    x_out = np.mod(x[keep] * scale, box_out)
    x_out[x_out >= box_out] = 0.0
    pressure = _virial_pressure(x_out, r_out, box_out, kept_contacts)
    forces = _fire.pair_forces(x_out, r_out, box_out, kept_contacts.reshape(-1, 2))
    residual = float(np.max(np.hypot(forces[:, 0], forces[:, 1]))) if keep.size else 0.0
    n_c = int(kept_contacts.shape[0])
    target_n = isostatic_target(keep.size, target)
    if status == "isostatic" and n_c != target_n:  # pragma: no cover - guards the bookkeeping
        status, reason = "gave_up", f"final contact count {n_c} != target {target_n}"
    ambiguous = int(
        np.count_nonzero((overlap > 0.1 * contact_overlap) & ~(overlap > 10 * contact_overlap))
    )
    info = dict(
        ambiguous_pairs=ambiguous,
        status=status,
        reason=reason,
        target=target,
        target_contacts=target_n,
        excess=n_c - target_n,
        phi=phi_all,
        phi_backbone=float(np.pi * np.sum(r_out**2) / box_out**2),
        pressure=pressure,
        max_force_residual=residual,
        contacts=n_c,
        nonrattlers=int(keep.size),
        rattlers=int(n_beads - keep.size),
        min_contact_overlap=min_contact,
        # 0 when no pair of returned beads overlaps without being a contact (keeps stores finite).
        max_gap_overlap=float(gap.max()) if gap.size else 0.0,
    )
    info.update(info_extra)
    return ContactNetwork(
        positions=x_out,
        radii=r_out,
        contacts=kept_contacts.reshape(-1, 2),
        box=(box_out, box_out),
        periodic=(True, True),
        info=info,
    )
