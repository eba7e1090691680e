"""The user documents: links that resolve, and nothing a user of a fresh clone cannot follow.

Checked on README.md, docs/*.md and benchmarks/README.md (the user documents; CHANGELOG.md for its
links only): every relative link resolves to a file or folder of the repository; no document
contains a commit hash, a reference to an issue tracker the user cannot see (``issue 12``,
``#12``) or a path that leaves the repository (``../shared/...``); the README stays short.
"""

from __future__ import annotations

import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
USER_DOCS = sorted(
    [ROOT / "README.md", ROOT / "benchmarks" / "README.md", *(ROOT / "docs").glob("*.md")]
)
LINKED_DOCS = sorted({*USER_DOCS, ROOT / "CHANGELOG.md"})
README_MAX_LINES = 200

#: Markdown links and images, ``[text](target)`` / ``![alt](target "title")``.
_LINK = re.compile(r"!?\[[^\]]*\]\(\s*<?([^)\s>]+)>?(?:\s+\"[^\"]*\")?\s*\)")
#: 7-40 lower-case hex digits as a word. A commit hash has digits and letters (a plain number, or
#: an English word spelled with a-f such as "defaced", is not one).
_HEX = re.compile(r"(?<![\w.])[0-9a-f]{7,40}(?![\w])")
_ISSUE = re.compile(r"\bissues?\s+#?\d+|(?<![\w&/#])#\d+\b", re.IGNORECASE)
#: A path that climbs: ``../x``, ``../../x``.
_CLIMB = re.compile(r"(?:\.\./)+[\w.\-/]*")


def _doc_id(path: Path) -> str:
    return path.relative_to(ROOT).as_posix()


#: Code that Markdown does not read as links: fenced blocks, indented blocks, inline code.
_CODE = re.compile(r"^```.*?^```|^(?: {4}|\t)[^\n]*|`[^`\n]*`", re.MULTILINE | re.DOTALL)


def relative_links(text: str, *, anchors: bool = False) -> list[str]:
    """The relative link targets of a Markdown text (code left out).

    Without their ``#anchor`` unless ``anchors``; links to a place in the same page are skipped.
    """
    targets = []
    for target in _LINK.findall(_CODE.sub("", text)):
        if re.match(r"^[a-z][a-z0-9+.\-]*:", target, re.IGNORECASE) or target.startswith("#"):
            continue  # http:, https:, mailto:, ... or an anchor in the same page
        targets.append(target if anchors else target.split("#", 1)[0])
    return targets


def heading_anchors(text: str) -> set[str]:
    """GitHub's anchors of a Markdown text's headings: lower case, punctuation dropped, spaces
    to hyphens."""
    headings = re.findall(r"^#{1,6}\s+(.+?)\s*#*$", _CODE.sub("", text), re.MULTILINE)
    return {re.sub(r"[^\w\- ]", "", h.lower()).replace(" ", "-") for h in headings}


def commit_hashes(text: str) -> list[str]:
    """Words of 7-40 hex digits that mix digits and letters."""
    return [
        word
        for word in _HEX.findall(text)
        if re.search(r"[0-9]", word) and re.search(r"[a-f]", word)
    ]


def issue_references(text: str) -> list[str]:
    """``issue N``, ``issues N``, ``#N``."""
    return _ISSUE.findall(text)


def escaping_paths(text: str, where: Path, root: Path = ROOT) -> list[str]:
    """Paths with ``../`` that, read from the folder ``where``, leave ``root`` or name nothing."""
    bad = []
    for path in _CLIMB.findall(text):
        resolved = (where / path).resolve()
        if not resolved.is_relative_to(root) or not resolved.exists():
            bad.append(path)
    return bad


def _resolves(target: str, where: Path) -> bool:
    resolved = (where / target).resolve()
    return resolved.is_relative_to(ROOT) and resolved.exists()


# --------------------------------------------------------------------------- the documents
@pytest.mark.parametrize("doc", LINKED_DOCS, ids=_doc_id)
def test_every_relative_link_resolves_to_a_file_of_the_repository(doc):
    assert doc.is_file(), f"{_doc_id(doc)} is missing"
    links = relative_links(doc.read_text())
    broken = [t for t in links if not _resolves(t, doc.parent)]
    assert not broken, f"{_doc_id(doc)}: links that resolve to nothing in the repository: {broken}"


@pytest.mark.parametrize("doc", LINKED_DOCS, ids=_doc_id)
def test_every_anchor_of_a_link_to_a_markdown_file_is_one_of_its_headings(doc):
    bad = []
    for target in relative_links(doc.read_text(), anchors=True):
        path, _, anchor = target.partition("#")
        page = (doc.parent / path).resolve()
        if anchor and page.suffix == ".md" and page.is_file():
            if anchor not in heading_anchors(page.read_text()):
                bad.append(target)
    assert not bad, f"{_doc_id(doc)}: anchors that name no heading: {bad}"


@pytest.mark.parametrize("doc", USER_DOCS, ids=_doc_id)
def test_no_commit_hash_issue_reference_or_outside_path(doc):
    text = doc.read_text()
    found = {
        "commit hashes": commit_hashes(text),
        "issue references": issue_references(text),
        "paths outside the repository": escaping_paths(text, doc.parent),
    }
    found = {kind: hits for kind, hits in found.items() if hits}
    assert not found, f"{_doc_id(doc)}: {found}"


def test_readme_is_short():
    lines = (ROOT / "README.md").read_text().splitlines()
    assert len(lines) <= README_MAX_LINES, f"README.md has {len(lines)} lines"


def test_readme_cites_the_paper_and_links_the_docs():
    text = (ROOT / "README.md").read_text()
    assert "Force propagation in isostatic granular packs" in " ".join(text.split())
    assert "https://arxiv.org/abs/1205.4660" in text
    assert "docs/index.md" in relative_links(text)


# --------------------------------------------------------------------------- the detectors
def test_link_detector_keeps_relative_targets_and_drops_urls_anchors_and_code():
    text = (
        "[a](docs/x.md) ![b](img.png) [c](https://arxiv.org/abs/1205.4660) [d](#top) "
        '[e](../y.md#sec) [f](z.md "title") `[g](inline.md)`\n'
        "    [U](0) = [V](0)\n```\n[h](fenced.md)\n```\n[i](after.md)\n"
    )
    assert relative_links(text) == ["docs/x.md", "img.png", "../y.md", "z.md", "after.md"]


def test_heading_anchors_follow_github():
    text = "# Top\n## Default run: cost per rule\n```\n# not a heading\n```\n### Peer: jax-md's x\n"
    assert heading_anchors(text) == {"top", "default-run-cost-per-rule", "peer-jax-mds-x"}


def test_a_broken_link_is_reported():
    assert not _resolves("no/such/file.md", ROOT)
    assert _resolves("docs/index.md", ROOT)
    assert not _resolves("../../etc/passwd", ROOT / "docs")  # outside the repository


def test_hash_detector_finds_hashes_and_spares_numbers_and_words():
    text = "since d6c82e5, at 2aa0d3c5e1f; 1234567 beads, 3,079 moves, defaced, 1.5e10, crc32c"
    assert commit_hashes(text) == ["d6c82e5", "2aa0d3c5e1f"]


def test_issue_detector_finds_tracker_references_only():
    text = "issue 12, Issues 27 and #14; see [x](#randomness), `&#123;`, 1 # comment"
    assert issue_references(text) == ["issue 12", "Issues 27", "#14"]


def test_escaping_path_detector(tmp_path):
    root = tmp_path / "repo"
    (root / "docs").mkdir(parents=True)
    (root / "README.md").write_text("x")
    text = "`../README.md` and ../shared/paper/ and ../../outside.md"
    assert escaping_paths(text, root / "docs", root) == ["../shared/paper/", "../../outside.md"]


# --------------------------------------------------------------------------- the smoke run
def test_the_smoke_config_the_readme_names_is_a_tiny_valid_sweep_without_studies():
    pytest.importorskip("snakemake")
    from snakemake.utils import update_config

    from isostatic.workflow.config import sweep_points, validate_config
    from isostatic.workflow.cost import estimate_cost
    from isostatic.workflow.yaml_strict import load_strict

    assert "--configfile workflow/configs/smoke.yaml" in (ROOT / "README.md").read_text()
    merged = load_strict(ROOT / "config.yaml")  # merged as Snakemake merges a --configfile
    update_config(merged, load_strict(ROOT / "workflow" / "configs" / "smoke.yaml"))
    config = validate_config(merged)
    assert config["studies"] == []
    points = sweep_points(config)
    assert sorted(p.id.split("/")[0] for p in points) == ["isotropic", "lattice", "sequential"]
    assert estimate_cost(config).core_hours < 0.05  # minutes, not hours
