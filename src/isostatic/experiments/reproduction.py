"""The reproduction page: every figure and table of the paper, the outputs that reproduce it, the
paper's values, this run's values and a status for each.

Pure: the catalogue of the paper's figures and tables (:data:`PAPER_ITEMS`, in the paper's order,
numbered as the paper numbers them), the comparisons of the paper's stated numbers with values a
run measured (:func:`compare`), the builders that read those values out of already parsed result
records (rows of a CSV table, JSON documents: :func:`table_comparisons`,
:func:`kagome_comparisons`, :func:`moduli_comparisons`, :func:`noise_comparisons`), the status of
an item (:func:`item_status`) and the Markdown page (:func:`reproduction_markdown`). The file
reading is :mod:`isostatic.workflow.jobs.reproduction`.

Only the paper's own numbers are written here, each with the place of the paper that states it
(:class:`PaperValue` ``source``); the values of Table AnglesVsPeakPositions and the moduli
exponents are those the library already holds
(:data:`isostatic.experiments.angle_table.PAPER_VALUES`,
:data:`isostatic.observables.moduli.PAPER_EXPONENTS`).

Statuses: ``"within error"`` (``|run - paper| <= SIGMA_LIMIT * sigma``, sigma the paper's and
the run's errors added in quadrature), ``"differs (n sigma)"``, ``"figure only"`` / ``"table only"``
(the paper states no number the run measures), ``"not in this run (study off)"``, ``"not in this run
(output missing)"`` and ``"out of scope (reason)"``.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Iterable, Mapping, Sequence
from typing import Any

__all__ = [
    "CAPTIONS",
    "PAPER_ITEMS",
    "SIGMA_LIMIT",
    "Comparison",
    "ItemResult",
    "Measurement",
    "PaperItem",
    "PaperValue",
    "compare",
    "item_status",
    "kagome_comparisons",
    "moduli_comparisons",
    "noise_comparisons",
    "poisson_comparisons",
    "reproduction_markdown",
    "reproduction_record",
    "table_comparisons",
]

#: A run's value is "within error" of the paper's when it is at most this many sigma away.
SIGMA_LIMIT = 2.0

WITHIN = "within error"
FIGURE_ONLY = "figure only"
STUDY_OFF = "not in this run (study off)"
MISSING = "not in this run (output missing)"
NOT_MEASURED = "not measured"


@dataclasses.dataclass(frozen=True)
class PaperItem:
    """One figure or table of the paper.

    Attributes
    ----------
    kind : {"Fig.", "Table"}
    number : int
        The paper's number (figures and tables numbered separately, in order of appearance).
    label : str
        The LaTeX label, e.g. ``"Fig:AveragingResponses"``.
    title : str
        The first sentence of the caption, shortened.
    outputs : tuple of str
        Workflow outputs (paths under ``results/``, ``{point}`` for one file per sweep point)
        that reproduce it; empty when out of scope.
    study : str or None
        The entry of the config's ``studies`` that produces the outputs; None for the core run.
    out_of_scope : str
        Why the item is not reproduced (empty when it is).
    """

    kind: str
    number: int
    label: str
    title: str
    outputs: tuple[str, ...] = ()
    study: str | None = None
    out_of_scope: str = ""

    @property
    def name(self) -> str:
        """``"Fig. 3 - Averaging responses (Fig:AveragingResponses)"``."""
        return f"{self.kind} {self.number} - {self.title} ({self.label})"


def _fig(number, label, title, outputs=(), study=None, out_of_scope=""):
    return PaperItem("Fig.", number, label, title, tuple(outputs), study, out_of_scope)


FIG = "results/figures"
#: Every figure and table of the paper, in the paper's order (figures, then the one table).
PAPER_ITEMS: tuple[PaperItem, ...] = (
    _fig(1, "Fig:CompareStressCartoon", "Cartoons of sigma_yy below a point force",
         out_of_scope="a cartoon of the expected stress, no data"),
    _fig(2, "Fig:CompareDensityOfStates", "Density of states, isostatic and hyperstatic",
         [f"{FIG}/density_of_states.png", "results/spectrum/density_of_states.json"],
         "density_of_states"),
    _fig(3, "Fig:AveragingResponses", "Response to a point force, one pack and averaged",
         [f"{FIG}/light_cone/sequential/{{point}}.png",
          f"{FIG}/response_map/sequential/{{point}}.png"]),
    _fig(4, "Fig:SampleComputation", "A very small sample pack to illustrate the method",
         out_of_scope="a worked three-bead example of the method; no measured quantity"),
    _fig(5, "Fig:PullAtAngle", "Response below a point force pulled at an angle",
         [f"{FIG}/pull_at_angle.png", "results/pull_at_angle/pull_at_angle.json"],
         "null_stress"),
    _fig(6, "Fig:AddFloor", "A small periodic pack and the same pack with a floor",
         out_of_scope="a drawing of the floor construction; no measured quantity"),
    _fig(7, "Fig:HyperstaticNullVectors", "Hyperstatic null vectors localised at the floor",
         [f"{FIG}/null_space_decay.png", "results/nullspace/null_space_statistics.json"],
         "null_space"),
    _fig(8, "Fig:NumberNullVectors", "Number of null vectors against system size",
         [f"{FIG}/null_space_dimension.png", f"{FIG}/null_space_histogram.png"], "null_space"),
    _fig(9, "Fig:ClusterPull", "Forces applied to a local cluster of beads",
         [f"{FIG}/cluster_pull.png", "results/cluster_pull/cluster_pull.json"], "cluster_pull"),
    _fig(10, "Fig:NoiseFunction", "The noise function c, sequential and isotropic packs",
         [f"{FIG}/noise_function.png", "results/fits/noise_function.json"]),
    _fig(11, "Fig:ModifyFloor", "Floors deformed to remove the null space",
         [f"{FIG}/annealed_floors.png", "results/annealing/annealed_floors.json"], "annealing"),
    _fig(12, "Fig:HardTopDoS", "Density of states before and after a hard ceiling",
         [f"{FIG}/density_of_states.png", "results/spectrum/density_of_states.json"],
         "density_of_states"),
    _fig(13, "Fig:HardTopResponse", "Hard-ceiling response, isostatic and hyperstatic",
         [f"{FIG}/hard_top_response/{{point}}.png", "results/fits/hard_top_response/{point}.json"]),
    _fig(14, "Fig:HardTopContours", "sigma_yy with hard ceilings, isotropic and sequential",
         [f"{FIG}/stress_maps.png", "results/null_stress/stress_maps.zarr"], "null_stress"),
    _fig(15, "Fig:NullStress", "Ratios of the stress components",
         [f"{FIG}/null_stress.png", "results/null_stress/null_stress.json"], "null_stress"),
    _fig(16, "Fig:ModulusDecay", "Bulk and shear moduli against N",
         [f"{FIG}/moduli_power_law.png", "results/fits/moduli_power_law.json"]),
    _fig(17, "Fig:PeakedPofTheta", "Contact angles and P(theta)",
         [f"{FIG}/angles/peaked_p_theta.png", "results/fits/angle_figures.json"],
         "contact_angles"),
    _fig(18, "Fig:VeryBidisperseAngles", "P(theta) for a pack with a large bidispersity",
         [f"{FIG}/angles/very_bidisperse_angles.png", "results/fits/angle_figures.json"],
         "contact_angles"),
    _fig(19, "Fig:IsostaticLattices", "A diagonal lattice and two kagome orientations",
         out_of_scope="a drawing of the lattice geometries (the sweep's lattice family builds "
         "them); no measured quantity"),
    _fig(20, "Fig:KagomeAngles", "Contact angles against light cones, kagome lattices",
         [f"{FIG}/angles/kagome_angles.png", "results/tables/contact_angle_vs_light_cone.csv"],
         "contact_angles"),
    _fig(21, "Fig:FixContactAngles", "Contact angle distribution flattened by contact swaps",
         [f"{FIG}/contact_swaps/fix_contact_angles.png", "results/contact_swaps/summary.json"],
         "contact_swaps"),
    PaperItem("Table", 1, "Table:AnglesVsPeakPositions",
              "Light cone positions phi against the average contact angle",
              ("results/tables/contact_angle_vs_light_cone.csv",)),
)  # fmt: skip


#: The first sentence of each caption (LaTeX made plain), by label.
CAPTIONS: dict[str, str] = {
    "Fig:CompareStressCartoon": (
        "Cartoons of sigma_yy as a function of x, a distance y below the forcing point."
    ),
    "Fig:CompareDensityOfStates": (
        "The density of states for an isostatic pack has a plateau at low frequencies."
    ),
    "Fig:AveragingResponses": (
        "The response, computed using the techniques described in Sec. Background, to a point "
        "force (a) in a single pack with 512 beads and (b) averaged over 2970 different "
        "realizations."
    ),
    "Fig:SampleComputation": (
        "A very small sample pack to illustrate the method of computing the response described "
        "in Sec. Background."
    ),
    "Fig:PullAtAngle": (
        "The response five bead-diameters below a point force in a two-dimensional sequential pack."
    ),
    "Fig:AddFloor": (
        "On the left, a small pack created using the method described in Sec. IsotropicPacks, "
        "with a dashed box indicating the periodic boundaries."
    ),
    "Fig:HyperstaticNullVectors": (
        "On the left, an image of one of the hyperstatic null vectors of the contact matrix M."
    ),
    "Fig:NumberNullVectors": (
        "When a hard floor is added to the system using the method shown in Fig. AddFloor, the "
        "contact matrix M becomes singular."
    ),
    "Fig:ClusterPull": (
        "Instead of supplying a force to a single bead, we can apply forces as shown to a small"
        " cluster of beads."
    ),
    "Fig:NoiseFunction": (
        "The function c of Eqn. Noise for both sequential and isotropic packs, a distance of "
        "five bead-diameters below the location of the applied force."
    ),
    "Fig:ModifyFloor": ("On top, a floor made from a straight horizontal line across a pack."),
    "Fig:HardTopDoS": (
        "The density of states for a 2000 bead pack before and after a hard ceiling has been "
        "added using the method described in Sec. HardTop."
    ),
    "Fig:HardTopResponse": (
        "A comparison of the response five bead-diameters below the forcing point for 5584 "
        "isostatic packs with the same number of hyperstatic (Z ~ 5.6) packs, when hard "
        "ceilings are added."
    ),
    "Fig:HardTopContours": (
        "On the left, a plot of the stress sigma_yy in isotropic packs with hard ceilings, "
        "obtained by averaging over 15254 realizations."
    ),
    "Fig:NullStress": (
        "The relationship between the different components of the stress tensor, computed using"
        " Eqn. StressFromContactForces, with a coarse graining function of width w=4d."
    ),
    "Fig:ModulusDecay": (
        "A log-log plot of the bulk and shear moduli of the isotropic packs with hard ceilings "
        "and floors of Sec. HardTop as a function of the number of beads N which make up the "
        "pack."
    ),
    "Fig:PeakedPofTheta": ("On the left, we show the contact angles for a bead."),
    "Fig:VeryBidisperseAngles": (
        "The probability density function (PDF) of contact angles P(theta) for a pack with a "
        "large bidispersity."
    ),
    "Table:AnglesVsPeakPositions": (
        "A comparison of the light cone positions phi with the average contact contact angle "
        "<theta>, for several different pack types."
    ),
    "Fig:IsostaticLattices": (
        "A diagonal lattice (a) and two different orientations of a kagome lattice (b and c)."
    ),
    "Fig:KagomeAngles": (
        "A comparison of the contact angle distribution with the light cone direction for the "
        "two different orientations of the kagome lattice."
    ),
    "Fig:FixContactAngles": (
        "The original contact angle distribution for a single sequential pack, along with the "
        "target (flat) distribution that we want to achieve by changing contacts according to "
        "the algorithm described in Sec. ContactAngles."
    ),
}


@dataclasses.dataclass(frozen=True)
class PaperValue:
    """A number the paper states: ``value`` +- ``error`` (NaN: no error stated) in ``unit``,
    with the place of the paper that states it."""

    quantity: str
    value: float
    error: float
    unit: str
    source: str


@dataclasses.dataclass(frozen=True)
class Measurement:
    """This run's value of a quantity: ``value`` +- ``error`` (NaN: none) in ``unit``, read from
    ``source``; ``reason`` is a measured reason the results give for a difference (e.g. a fit
    flagged as dominated by a few realisations), empty when they give none."""

    value: float
    error: float
    unit: str
    source: str
    reason: str = ""


@dataclasses.dataclass(frozen=True)
class Comparison:
    """One paper value against this run's (``measured`` None: the run has no value)."""

    label: str
    paper: PaperValue
    measured: Measurement | None
    status: str
    sigma: float
    notes: str


def _finite(x: Any) -> float:
    try:
        v = float(x)
    except (TypeError, ValueError):
        return math.nan
    return v


def compare(label: str, paper: PaperValue, measured: Measurement | None) -> Comparison:
    """Compare a paper value with a run's value.

    ``sigma`` is ``|run - paper|`` over the quadrature sum of the finite errors. Status: ``"within
    error"`` at most :data:`SIGMA_LIMIT` sigma; ``"differs (n sigma)"`` beyond; with no finite
    error at all, ``"within error"`` only for equal values, else ``"differs (no error)"``;
    ``"not measured"`` without a finite run value. Notes: the measurement's reason when it differs
    and has one, else ``"differs: see the row's notes"`` pointing at the source file.
    """
    if measured is None or not math.isfinite(_finite(measured.value)):
        return Comparison(label, paper, measured, NOT_MEASURED, math.nan, "no value in this run")
    errors = [e for e in (_finite(paper.error), _finite(measured.error)) if math.isfinite(e)]
    scale = math.sqrt(sum(e * e for e in errors))
    diff = abs(measured.value - paper.value)
    if scale > 0:
        sigma = diff / scale
        status = WITHIN if sigma <= SIGMA_LIMIT else f"differs ({sigma:.1f} sigma)"
    else:
        sigma = 0.0 if diff == 0 else math.inf
        status = WITHIN if diff == 0 else "differs (no error)"
    notes = ""
    if status != WITHIN:
        notes = measured.reason or f"differs: see the row's notes in {measured.source}"
    return Comparison(label, paper, measured, status, sigma, notes)


# --------------------------------------------------------------------------- value builders
TABLE_SOURCE = "results/tables/contact_angle_vs_light_cone.csv"
#: The relation study's JSON: its rows hold the readings of <theta> quoted in the reasons.
RELATION_SOURCE = "results/fits/relation_phi_theta.json"
TABLE_CITE = "paper Table AnglesVsPeakPositions"


def _row_reason(row: Mapping[str, Any], prefix: str) -> str:
    """A measured reason from an angle-table row for a phi that differs: a phi fit status other
    than a cone, a mean dominated by a few realisations (with the tail exponent), and what the
    headline rule reads on the same realisations."""
    reasons = []
    status = str(row.get(f"{prefix}_status", "") or "")
    if status and status not in ("ok", "two_peaks"):
        reasons.append(f"phi fit status: {status}")
    tail = _finite(row.get("tail_alpha"))
    if str(row.get("mean_dominated", "")).lower() in ("true", "1"):
        reasons.append(
            f"the mean profile is dominated by a few realisations (tail exponent {tail:.2g})"
        )
    elif math.isfinite(tail) and tail < 2:
        reasons.append(f"tail exponent {tail:.2g} < 2: a few realisations rule the mean profile")
    headline, err = _finite(row.get("phi_headline_deg")), _finite(row.get("phi_headline_err_deg"))
    if math.isfinite(headline):
        flag = (
            ""
            if str(row.get("phi_headline_resolved", "")).lower() in ("true", "1")
            else (", unresolved")
        )
        reasons.append(
            f"the headline rule reads {headline:.1f} +- {err:.1f} deg "
            f"({row.get('phi_headline_estimator', '')}{flag})"
        )
    return "; ".join(reasons)


#: The readings of <theta> (isostatic.experiments.contact_angle_readings) quoted in a reason.
READINGS_QUOTED = ("large_downward", "all_contacts", "force_weighted", "force_carrying")


def _theta_reason(reading_row: Mapping[str, Any] | None, paper: float, paper_err: float) -> str:
    """A measured reason for a <theta> that differs: every reading of <theta> on the same packs
    (the relation table's row) and which lies nearest the paper's value."""
    if not reading_row:
        return (
            "the paper's exact rule for <theta> is not stated; the package reads contacts going "
            "down from large beads (study relation measures the other readings)"
        )
    parts, best = [], None
    for name in READINGS_QUOTED:
        v = _finite(reading_row.get(f"theta_{name}_deg"))
        e = _finite(reading_row.get(f"theta_{name}_error_deg"))
        if not math.isfinite(v):
            continue
        z = (v - paper) / math.hypot(e if math.isfinite(e) else 0.0, paper_err)
        parts.append(f"{name} {v:.1f} +- {e:.1f} (z {z:+.1f})")
        if best is None or abs(z) < abs(best[1]):
            best = (name, z)
    if not parts:
        return "no reading of <theta> measured for this row"
    nearest = f"; nearest: {best[0]}" if best else ""
    return (
        "the paper's exact rule for <theta> is not stated; readings on the same packs: "
        + ", ".join(parts)
        + nearest
    )


def _table_pair(
    row: Mapping[str, Any],
    paper: tuple[float, float, float, float],
    cite: str,
    source: str,
    reading_row: Mapping[str, Any] | None = None,
) -> list[Comparison]:
    theta, theta_err, phi, phi_err = paper
    point = str(row.get("point", ""))
    theta_m = Measurement(_finite(row.get("theta_mean_deg")), _finite(row.get("theta_err_deg")),
                          "deg", source, _theta_reason(reading_row, theta, theta_err))  # fmt: skip
    phi_m = Measurement(_finite(row.get("phi_deg")), _finite(row.get("phi_err_deg")), "deg",
                        source, _row_reason(row, "phi"))  # fmt: skip
    return [
        compare(f"{point}: <theta>", PaperValue("<theta>", theta, theta_err, "deg", cite), theta_m),
        compare(f"{point}: phi", PaperValue("phi", phi, phi_err, "deg", cite), phi_m),
    ]


def table_comparisons(
    rows: Iterable[Mapping[str, Any]],
    paper_values: Mapping[tuple[str, str, float], tuple],
    readings: Mapping[str, Mapping[str, Any]] | None = None,
) -> list[Comparison]:
    """<theta> and phi of each sequential row of the angle table that the paper's Table lists
    (keyed by family, type and alpha as :data:`~isostatic.experiments.angle_table.PAPER_VALUES`),
    against the paper's values. ``readings`` maps point ids to the relation table's rows (the
    readings of <theta> on the same packs), quoted as the reason where <theta> differs."""
    out = []
    for row in rows:
        key = (str(row.get("family")), str(row.get("type")), _finite(row.get("value")))
        if key[0] != "sequential" or key not in paper_values:
            continue
        reading_row = (readings or {}).get(str(row.get("point", "")))
        out += _table_pair(row, paper_values[key], TABLE_CITE, TABLE_SOURCE, reading_row)
    return out


#: Fig. KagomeAngles caption: peaks and light cones at ~30 deg (horizontal-bond orientation,
#: Fig. IsostaticLattices (b)) and ~60 deg (vertical struts, (c)); the paper states no error.
KAGOME_PAPER = {"kagome_horizontal": 30.0, "kagome_horizontal_open": 30.0, "kagome_vertical": 60.0}
KAGOME_CITE = "paper Fig. KagomeAngles caption (~30 and ~60 deg, no error stated)"


def kagome_comparisons(rows: Iterable[Mapping[str, Any]]) -> list[Comparison]:
    """<theta> and phi of the kagome rows of the angle table against the caption's angles."""
    out = []
    for row in rows:
        kind = str(row.get("type"))
        if row.get("family") != "lattice" or kind not in KAGOME_PAPER:
            continue
        angle = KAGOME_PAPER[kind]
        out += _table_pair(row, (angle, math.nan, angle, math.nan), KAGOME_CITE, TABLE_SOURCE)
    return out


MODULI_SOURCE = "results/fits/moduli_power_law.json"


def moduli_comparisons(fit: Mapping[str, Any]) -> list[Comparison]:
    """Exponents B_K and B_G of ``fits_nonrattler`` (the paper's N; ``fits`` when absent) of the
    moduli fit JSON against its ``paper`` record (the library's PAPER_EXPONENTS)."""
    paper = fit.get("paper", {})
    fits = fit.get("fits_nonrattler") or fit.get("fits", {})
    out = []
    for key in ("K", "G"):
        if key not in paper:
            continue
        pv = PaperValue(f"B_{key}", float(paper[key]["B"]), _finite(paper[key].get("B_err")), "",
                        str(paper.get("source", "paper Sec. V.A, Fig. ModulusDecay")))  # fmt: skip
        f = fits.get(key, {})
        reason = "" if f.get("status") == "ok" else str(f.get("reason", "fit failed"))
        if f.get("error_reason"):
            reason = str(f["error_reason"])
        m = Measurement(_finite(f.get("B")), _finite(f.get("B_err")), "", MODULI_SOURCE, reason)
        out.append(compare(f"B_{key} (moduli ~ N^-B)", pv, m))
    return out


def poisson_comparisons(fit: Mapping[str, Any]) -> list[Comparison]:
    """The mean Poisson ratio of the moduli fit JSON at N = 500 (``poisson_ratio`` per size)
    against the paper's nu = 0.9 for isotropic packs of that size (its ``paper`` record,
    ``nu_at_N500``; Fig. NullStress caption); none when the run has no N = 500 point."""
    paper = fit.get("paper", {})
    if "nu_at_N500" not in paper:
        return []
    pv = PaperValue("Poisson ratio nu at N = 500", float(paper["nu_at_N500"]), math.nan, "",
                    "paper Fig. NullStress caption (nu = 0.9 estimated for N = 500)")  # fmt: skip
    out = []
    for entry in fit.get("poisson_ratio", []):
        if int(entry.get("n_beads", -1)) != 500:
            continue
        m = Measurement(_finite(entry.get("mean")), _finite(entry.get("sem")), "",
                        MODULI_SOURCE)  # fmt: skip
        out.append(compare("nu at N = 500 (mean over packs)", pv, m))
    return out


NOISE_SOURCE = "results/fits/noise_function.json"
#: Fig. NoiseFunction caption: "For sequential packs, c decreases as 1/sqrt(R). For isotropic
#: packs, it shows no sign of decreasing": log-log slopes -1/2 and 0.
NOISE_PAPER = {
    "sequential": PaperValue("slope of log c against log R", -0.5, math.nan, "",
                             "paper Fig. NoiseFunction caption (c ~ 1/sqrt(R))"),
    "isotropic": PaperValue("slope of log c against log R", 0.0, math.nan, "",
                            "paper Fig. NoiseFunction caption (no sign of decreasing)"),
}  # fmt: skip


def noise_comparisons(noise: Mapping[str, Any]) -> list[Comparison]:
    """The log-log slope of each curve of the noise-function JSON against the caption's slope
    of its family (the curve label's first word)."""
    out = []
    for curve in noise.get("curves", []):
        label = str(curve.get("label", ""))
        family = label.split(" ", 1)[0]
        if family not in NOISE_PAPER:
            continue
        reason = str(curve.get("skipped") or "")
        m = None
        if "log_log_slope" in curve:
            slope, err = _finite(curve["log_log_slope"]), _finite(curve.get("log_log_slope_err"))
            m = Measurement(slope, err, "", NOISE_SOURCE, reason)
        out.append(compare(f"{label}: slope", NOISE_PAPER[family], m))
    return out


# --------------------------------------------------------------------------- item status
@dataclasses.dataclass(frozen=True)
class ItemResult:
    """One item of the page: its outputs found in this run, its comparisons and its status."""

    item: PaperItem
    outputs: tuple[str, ...]
    comparisons: tuple[Comparison, ...]
    status: str
    notes: str


def item_status(
    item: PaperItem,
    *,
    studies: Sequence[str],
    outputs_present: Sequence[str],
    comparisons: Sequence[Comparison] = (),
    unmatched: str = "",
) -> ItemResult:
    """The status of a paper item in a run.

    Out of scope first. Then, without a measured comparison: ``"not in this run (study off)"``
    when its study is not in ``studies``, ``"not in this run (output missing)"`` when none of its
    outputs is present, else ``"figure only"``. With measured comparisons (values of the core
    run, e.g. the kagome rows of the angle table, count even when the item's study is off):
    ``"within error"`` when every one is, else the largest ``"differs (n sigma)"`` with the
    differing comparisons' notes. ``unmatched`` is the note of an item whose paper values no
    value of the run matched (e.g. no sweep point at an alpha of the paper's table); a table
    without a comparison is ``"table only"``.
    """

    def result(status: str, notes: str = "") -> ItemResult:
        return ItemResult(item, tuple(outputs_present), tuple(comparisons), status, notes)

    if item.out_of_scope:
        return result(f"out of scope ({item.out_of_scope})")
    study_off = item.study is not None and item.study not in studies
    off_note = f"add {item.study!r} to the config's studies for its figure" if study_off else ""
    measured = [c for c in comparisons if c.status != NOT_MEASURED]
    if not measured:
        if study_off:
            return result(STUDY_OFF, off_note)
        if not outputs_present:
            return result(MISSING)
        return result(FIGURE_ONLY if item.kind == "Fig." else "table only", unmatched)
    differing = [c for c in measured if c.status != WITHIN]
    if not differing:
        return result(WITHIN, off_note)
    worst = max(differing, key=lambda c: c.sigma)
    notes = [off_note] if off_note else []
    notes += dict.fromkeys(f"{c.label}: {c.notes}" for c in differing)
    return result(worst.status, "; ".join(notes))


# --------------------------------------------------------------------------- the page
def _num(x: float, err: float = math.nan, unit: str = "") -> str:
    if not math.isfinite(x):
        return "-"
    text = f"{x:.3g}"
    if math.isfinite(err):
        text += f" +- {err:.2g}"
    return f"{text} {unit}".strip()


def _row(*cells: str) -> str:
    """A Markdown table row (a ``|`` inside a cell would split it: written as ``/``)."""
    return "| " + " | ".join(str(c).replace("|", "/").replace("\n", " ") for c in cells) + " |"


def _summary(results: ItemResult) -> tuple[str, str]:
    comps = results.comparisons
    if len(comps) == 1:
        c = comps[0]
        m = c.measured
        run = _num(m.value, m.error, m.unit) if m is not None else "-"
        return _num(c.paper.value, c.paper.error, c.paper.unit), run
    if comps:
        return f"{len(comps)} values (below)", f"{len(comps)} values (below)"
    return "-", "-"


def reproduction_markdown(results: Sequence[ItemResult], *, header: str = "") -> str:
    """The page: one row per paper item, then one row per compared value."""
    lines = ["# Reproduction of the paper's figures and tables", ""]
    if header:
        lines += [header, ""]
    lines += [
        f"Status: within error (at most {SIGMA_LIMIT:g} sigma, the paper's and this run's "
        "errors in quadrature), differs (n sigma), figure or table only (the paper states no "
        "number that this run measures), not in this run, out of scope.",
        "",
        _row("Paper", "Output", "Paper value", "This run", "Status", "Notes"),
        "|---|---|---|---|---|---|",
    ]
    for r in results:
        paper, run = _summary(r)
        outs = ", ".join(f"`{o}`" for o in (r.outputs or r.item.outputs)) or "-"
        name = f"{r.item.name}: {CAPTIONS.get(r.item.label, '')}".rstrip(": ")
        lines.append(_row(name, outs, paper, run, r.status, r.notes))
    rows = [(r.item, c) for r in results for c in r.comparisons]
    if rows:
        lines += ["", "## Values", ""]
        lines.append(_row("Paper", "Quantity", "Paper value (source)", "This run (source)",
                          "Status", "Notes"))  # fmt: skip
        lines.append("|---|---|---|---|---|---|")
        for item, c in rows:
            m = c.measured
            run = f"{_num(m.value, m.error, m.unit)} ({m.source})" if m else "-"
            paper = f"{_num(c.paper.value, c.paper.error, c.paper.unit)} ({c.paper.source})"
            lines.append(_row(f"{item.kind} {item.number}", c.label, paper, run, c.status, c.notes))
    return "\n".join(lines) + "\n"


def _clean(x: float) -> float | None:
    return float(x) if math.isfinite(x) else None


def reproduction_record(results: Sequence[ItemResult]) -> dict[str, Any]:
    """The page as a JSON-able record (NaN as None)."""

    def comp(c: Comparison) -> dict[str, Any]:
        m = c.measured
        return {
            "label": c.label, "status": c.status, "sigma": _clean(c.sigma), "notes": c.notes,
            "paper": {**dataclasses.asdict(c.paper), "error": _clean(c.paper.error)},
            "run": None if m is None else {**dataclasses.asdict(m), "value": _clean(m.value),
                                           "error": _clean(m.error)},
        }  # fmt: skip

    return {
        "sigma_limit": SIGMA_LIMIT,
        "items": [
            {"kind": r.item.kind, "number": r.item.number, "label": r.item.label,
             "title": r.item.title, "caption": CAPTIONS.get(r.item.label, ""),
             "name": r.item.name, "study": r.item.study,
             "outputs": list(r.outputs), "status": r.status, "notes": r.notes,
             "comparisons": [comp(c) for c in r.comparisons]}
            for r in results
        ],
    }  # fmt: skip
