"""The reproduction page job: compares this run's angle table, moduli fit, noise function and
relation study (its readings of <theta>; each when present) with the paper
(:mod:`isostatic.experiments.reproduction`), finds which outputs of every paper item exist, and
writes ``results/reproduction.md`` and ``.json``.
"""

from __future__ import annotations

import glob
import os
from collections.abc import Sequence
from pathlib import Path

from isostatic.experiments import reproduction as rp
from isostatic.experiments.angle_table import PAPER_VALUES
from isostatic.workflow.jsonfile import (
    read_csv_rows,
    read_json,
    write_json_atomic,
    write_text_atomic,
)

__all__ = ["present_outputs", "reproduction_job"]


def present_outputs(outputs: Sequence[str], root: str | os.PathLike = ".") -> list[str]:
    """The outputs found under ``root`` (a ``{point}`` output expands to every match)."""
    root = Path(root)
    found = []
    for out in outputs:
        if "{point}" in out:
            pattern = str(root / out.replace("{point}", "*"))
            found += sorted(str(Path(p).relative_to(root)) for p in glob.glob(pattern))
        elif (root / out).exists():
            found.append(out)
    return found


def _comparisons(root: Path) -> dict[str, list[rp.Comparison]]:
    """Comparisons per paper label, from the result files present under ``root``."""
    rows = read_csv_rows(root / rp.TABLE_SOURCE) or []
    moduli, noise, relation = (read_json(root / p) if (root / p).exists() else None
                               for p in (rp.MODULI_SOURCE, rp.NOISE_SOURCE,
                                         rp.RELATION_SOURCE))  # fmt: skip
    readings = {r["label"]: r for r in (relation or {}).get("rows", [])}
    return {
        "Table:AnglesVsPeakPositions": rp.table_comparisons(rows, PAPER_VALUES, readings),
        "Fig:KagomeAngles": rp.kagome_comparisons(rows),
        "Fig:ModulusDecay": rp.moduli_comparisons(moduli) if moduli else [],
        "Fig:NoiseFunction": rp.noise_comparisons(noise) if noise else [],
        "Fig:NullStress": rp.poisson_comparisons(moduli) if moduli else [],
    }


#: Why an item that compares values has none in a run whose outputs exist.
UNMATCHED = {
    "Table:AnglesVsPeakPositions": "no sweep point of this run has the type and alpha of a row "
    "of the paper's table",
    "Fig:KagomeAngles": "no kagome lattice point in this run's angle table",
    "Fig:ModulusDecay": "the moduli fit has no exponent (see its status and reason)",
    "Fig:NoiseFunction": "no curve of the noise function has a slope",
}


def reproduction_job(
    studies: Sequence[str], md_path: str | os.PathLike, json_path: str | os.PathLike, *,
    root: str | os.PathLike = ".", header: str = "",
) -> list[rp.ItemResult]:  # fmt: skip
    """Write the reproduction page (Markdown) and its record (JSON) of the run under ``root``:
    every paper item's outputs, comparisons and status."""
    root = Path(root)
    comparisons = _comparisons(root)
    results = [
        rp.item_status(
            item, studies=studies, outputs_present=present_outputs(item.outputs, root),
            comparisons=comparisons.get(item.label, []), unmatched=UNMATCHED.get(item.label, ""),
        )
        for item in rp.PAPER_ITEMS
    ]  # fmt: skip
    write_text_atomic(md_path, rp.reproduction_markdown(results, header=header))
    record = {"studies": list(studies), **rp.reproduction_record(results)}
    write_json_atomic(json_path, record, indent=1, allow_nan=False)
    return results
