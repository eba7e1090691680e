"""docs/tables.md, the data dictionary, lists exactly the columns of every CSV table the workflow
writes, in order: the angle table as its writer writes it, the relation table as its writer's
TABLE_COLUMNS (and its eta table as ETA_TABLE_COLUMNS); and it documents every
``results/tables/*.csv`` that a rule names."""

from __future__ import annotations

import csv
import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
DOC = ROOT / "docs" / "tables.md"


def documented() -> dict[str, list[str]]:
    """Table path -> the backticked names of the first column of its section's table."""
    tables: dict[str, list[str]] = {}
    current = None
    for line in DOC.read_text().splitlines():
        heading = re.match(r"^## (results/tables/\S+\.csv)\s*$", line)
        if heading:
            current = tables.setdefault(heading.group(1), [])
            continue
        cell = re.match(r"^\| `([^`]+)` \|", line)
        if current is not None and cell:
            current.append(cell.group(1))
    return tables


def rule_tables() -> set[str]:
    text = "".join(p.read_text() for p in (ROOT / "workflow" / "rules").rglob("*.smk"))
    return set(re.findall(r"results/tables/[A-Za-z0-9_]+\.csv", text))


def test_parser_reads_the_sections():
    tables = documented()
    assert all(cols for cols in tables.values())


def test_every_table_of_the_rules_is_documented():
    assert rule_tables()
    assert set(documented()) == rule_tables()


def test_angle_table_columns_as_written(tmp_path):
    from isostatic.workflow.jobs.analyse import write_angle_table

    write_angle_table([], tmp_path / "t.csv", tmp_path / "t.md")
    with open(tmp_path / "t.csv", newline="") as fh:
        header = next(csv.reader(fh))
    assert documented()["results/tables/contact_angle_vs_light_cone.csv"] == header


def test_relation_table_columns():
    from isostatic.experiments.relation_tables import TABLE_COLUMNS

    assert documented()["results/tables/relation_phi_theta.csv"] == list(TABLE_COLUMNS)


@pytest.mark.parametrize("table", sorted(documented()))
def test_every_row_has_unit_meaning_and_estimator(table):
    lines = DOC.read_text().split(f"## {table}", 1)[1].split("\n## ", 1)[0].splitlines()
    rows = [line for line in lines if line.startswith("| `")]
    for row in rows:
        cells = [c.strip() for c in row.strip("|").split("|")]
        assert len(cells) == 4 and all(cells), row


def test_relation_eta_table_columns():
    from isostatic.experiments.relation_tables import ETA_TABLE_COLUMNS

    assert documented()["results/tables/relation_eta_phi.csv"] == list(ETA_TABLE_COLUMNS)
