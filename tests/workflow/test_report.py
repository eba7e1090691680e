"""Every caption of the Snakemake report (workflow/report/*.rst) renders with docutils without a
system message of level >= 2 (warning): ``snakemake --report`` turns such a message into a broken
page. The captions are Jinja templates that Snakemake renders with the ``snakemake`` object
first; here it is rendered with the default config and plain wildcards."""

from __future__ import annotations

import io
import re
import types
from pathlib import Path

import docutils.core
import jinja2
import pytest

ROOT = Path(__file__).resolve().parents[2]
CAPTIONS = sorted((ROOT / "workflow" / "report").glob("*.rst"))


def _snakemake_object():
    from isostatic.workflow.config import validate_config
    from isostatic.workflow.yaml_strict import load_strict

    config = validate_config(load_strict(ROOT / "config.yaml"))
    wildcards = types.SimpleNamespace(point="bidisperse_alpha1.4_N512", family="sequential")
    return types.SimpleNamespace(config=config, wildcards=wildcards)


def system_messages(text: str) -> list[tuple[int, str]]:
    """(level, message) of every docutils system message (INFO/1 ... SEVERE/4) raised while
    rendering a reStructuredText text to HTML, as Snakemake's report does."""
    stream = io.StringIO()
    docutils.core.publish_string(
        text, writer="html",
        settings_overrides={"report_level": 1, "halt_level": 5, "warning_stream": stream},
    )  # fmt: skip
    return [
        (int(m.group(1)), line)
        for line in stream.getvalue().splitlines()
        if (m := re.search(r"\((?:DEBUG|INFO|WARNING|ERROR|SEVERE)/(\d)\)", line))
    ]


def test_the_checker_sees_a_substitution_error():
    levels = [level for level, _ in system_messages("maxima of |G_y| on either side")]
    assert levels and max(levels) >= 2


def test_captions_found():
    names = {p.name for p in CAPTIONS}
    assert {"pull_at_angle.rst", "reproduction.rst", "workflow.rst"} <= names


@pytest.mark.parametrize("path", CAPTIONS, ids=lambda p: p.name)
def test_caption_renders_without_docutils_errors(path):
    text = jinja2.Template(path.read_text(), undefined=jinja2.StrictUndefined).render(
        snakemake=_snakemake_object()
    )
    bad = [(level, msg) for level, msg in system_messages(text) if level >= 2]
    assert not bad, f"{path.name}: {bad}"
