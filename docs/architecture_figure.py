"""Draw docs/architecture.png: the package's layers and the imports between its subpackages.

    python docs/architecture_figure.py

The arrows are the real imports (grimp, the import graph behind import-linter), counted per
pair of subpackages; nothing is drawn by hand.
"""

from __future__ import annotations

import collections
from pathlib import Path

import grimp
import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt

LAYERS = [
    ("workflow", ["isostatic.workflow.jobs", "isostatic.workflow"]),
    ("plotting", ["isostatic.plotting"]),
    (
        "library",
        [
            "isostatic.floors",
            "isostatic.observables",
            "isostatic.forcing",
            "isostatic.packs",
            "isostatic.mechanics",
            "isostatic.statistics",
            "isostatic.network",
            "isostatic.seeding",
            "isostatic.errors",
        ],
    ),
]


def group_of(module: str, groups: list[str]) -> str | None:
    # The most specific group containing the module.
    best = None
    for g in groups:
        if (module == g or module.startswith(g + ".")) and (best is None or len(g) > len(best)):
            best = g
    return best


def main() -> Path:
    graph = grimp.build_graph("isostatic")
    groups = [g for _, members in LAYERS for g in members]
    counts: collections.Counter = collections.Counter()
    for importer in graph.modules:
        a = group_of(importer, groups)
        if a is None:
            continue
        for imported in graph.find_modules_directly_imported_by(importer):
            b = group_of(imported, groups)
            if b is not None and b != a:
                counts[(a, b)] += 1
    pos = {}
    for row, (_, members) in enumerate(LAYERS):
        for col, g in enumerate(members):
            spread = 1.0 if len(members) > 2 else 2.2
            pos[g] = (spread * (col - (len(members) - 1) / 2), -1.6 * row)
    fig, ax = plt.subplots(figsize=(13, 5.5))
    for (a, b), n in counts.items():
        (x0, y0), (x1, y1) = pos[a], pos[b]
        ax.annotate(
            "", xy=(x1, y1 + 0.18), xytext=(x0, y0 - 0.18),
            arrowprops={"arrowstyle": "->", "color": "0.55", "lw": 0.4 + 0.15 * min(n, 12),
                        "shrinkA": 8, "shrinkB": 8},
        )  # fmt: skip
    colours = {"workflow": "#f4c27a", "plotting": "#9fd3a8", "library": "#9ec3e6"}
    for name, members in LAYERS:
        for g in members:
            x, y = pos[g]
            ax.text(x, y, g.replace("isostatic.", ""), ha="center", va="center", fontsize=10,
                    bbox={"boxstyle": "round", "fc": colours[name], "ec": "0.3"})  # fmt: skip
        ax.text(-5.3, pos[members[0]][1], name, ha="left", va="center", fontsize=12,
                weight="bold")  # fmt: skip
    ax.set_xlim(-5.5, 4.8)
    ax.set_ylim(-3.8, 0.6)
    ax.axis("off")
    ax.set_title(
        "isostatic: layers and the imports between subpackages (arrow: importer -> imported)"
    )
    out = Path(__file__).with_name("architecture.png")
    fig.savefig(out, dpi=110, bbox_inches="tight")
    return out


if __name__ == "__main__":
    print(main())
