"""No function in ``src/`` is longer than 100 lines (the developers' guide's ~100; issue 25's
acceptance asked for 120).

A function's length is the span of its code lines, from ``def`` to its last line, minus its
docstring: the numpydoc docstrings of the public API are documentation, and a long one is not a
long function. Nested functions count in their own right and inside their parent.

One parameter per subpackage of ``src/isostatic`` (plus the top-level modules), so that a failure
names the layer.
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

MAX_LINES = 100
SRC = Path(__file__).resolve().parents[1] / "src" / "isostatic"

_XFAIL: dict[str, str] = {}


def _docstring_lines(node: ast.FunctionDef | ast.AsyncFunctionDef) -> int:
    first = node.body[0] if node.body else None
    if (
        isinstance(first, ast.Expr)
        and isinstance(first.value, ast.Constant)
        and isinstance(first.value.value, str)
    ):
        return first.end_lineno - first.lineno + 1
    return 0


def function_lengths(path: Path) -> list[tuple[str, int, int]]:
    """``(qualified name, first line, length)`` of every function of one source file."""
    tree = ast.parse(path.read_text(encoding="utf-8"), filename=str(path))
    out: list[tuple[str, int, int]] = []

    def visit(node: ast.AST, prefix: str) -> None:
        for child in ast.iter_child_nodes(node):
            if isinstance(child, (ast.FunctionDef, ast.AsyncFunctionDef)):
                length = child.end_lineno - child.lineno + 1 - _docstring_lines(child)
                out.append((prefix + child.name, child.lineno, length))
                visit(child, prefix + child.name + ".")
            elif isinstance(child, ast.ClassDef):
                visit(child, prefix + child.name + ".")
            else:
                visit(child, prefix)

    visit(tree, "")
    return out


def _subpackages() -> list[str]:
    return sorted(p.name for p in SRC.iterdir() if p.is_dir() and (p / "__init__.py").exists())


def _files(part: str) -> list[Path]:
    if part == "<top level>":
        return sorted(SRC.glob("*.py"))
    return sorted((SRC / part).rglob("*.py"))


def _params():
    for part in ["<top level>", *_subpackages()]:
        marks = [pytest.mark.xfail(reason=_XFAIL[part], strict=False)] if part in _XFAIL else []
        yield pytest.param(part, marks=marks, id=part)


@pytest.mark.parametrize("part", _params())
def test_no_function_longer_than_the_limit(part):
    files = _files(part)
    assert files, f"no source files under {part}"
    long = [
        f"{path.relative_to(SRC.parent)}:{line} {name} ({length} lines)"
        for path in files
        for name, line, length in function_lengths(path)
        if length > MAX_LINES
    ]
    assert not long, f"functions longer than {MAX_LINES} lines:\n" + "\n".join(long)


def test_the_measure_counts_code_and_not_the_docstring(tmp_path):
    body = "\n".join(f"    x{i} = {i}" for i in range(MAX_LINES))
    source = f'def f():\n    """One\n\n    two.\n    """\n{body}\n\n\ndef g():\n    pass\n'
    path = tmp_path / "m.py"
    path.write_text(source, encoding="utf-8")
    lengths = {name: length for name, _, length in function_lengths(path)}
    assert lengths == {"f": MAX_LINES + 1, "g": 2}
