"""Strict parsing of config files (issue 28, items 4 and 5), before anything reads them.

PyYAML (and so Snakemake) reads YAML 1.1, where ``seed: 012`` is octal 10, ``0512`` is 330,
``1:30`` is base 60 (90), ``yes``/``off`` are booleans, ``1_000`` is 1000 and ``1e-8`` is a
*string*; YAML 1.2 (the current standard, and what most other tools read) disagrees on each.
A repeated key silently replaces the first, and aliases let 457 bytes expand to gigabytes.
:func:`load_strict` refuses all of these with a :class:`~isostatic.errors.ConfigError` naming
the file, the line and the key, so a config means the same in every reader:

* a plain scalar that YAML 1.1 and 1.2 read differently (the forms above; quote a string, or
  write the number so that both agree: ``12``, ``90``, ``1000``, ``1.0e-8``);
* a key that appears twice in one mapping (both line numbers);
* any anchor (``&a``), alias (``*a``) or merge key (``<<``).

What is accepted is then constructed by PyYAML's safe loader, whose values are the YAML 1.2
ones for every accepted form.
"""

from __future__ import annotations

import re
from pathlib import Path
from typing import Any

import yaml

from isostatic.errors import ConfigError

__all__ = ["load_strict", "loads_strict"]

#: Plain scalars that YAML 1.1 (PyYAML) and YAML 1.2 (core schema) read differently: reason.
_TRAPS = (
    (
        re.compile(r"[-+]?0[0-9_]+"),
        "a leading zero: YAML 1.1 reads octal (012 = 10, 0512 = 330), YAML 1.2 decimal; write "
        "the number without the zero, or quote a string",
    ),
    (
        re.compile(r"[-+]?[0-9][0-9_]*(:[0-5]?[0-9])+(\.[0-9_]*)?"),
        "YAML 1.1 reads base 60 (1:30 = 90), YAML 1.2 a string; write the number, or quote it",
    ),
    (
        re.compile(r"[-+]?[0-9][0-9_]*_[0-9_]*(\.[0-9_]*)?([eE][-+]?[0-9]+)?"),
        "an underscore in a number: YAML 1.1 drops it, YAML 1.2 reads a string",
    ),
    (
        re.compile(r"yes|Yes|YES|no|No|NO|on|On|ON|off|Off|OFF"),
        "YAML 1.1 reads a boolean, YAML 1.2 a string; write true/false, or quote a string",
    ),
    (
        # Exponent forms without a dot or without a signed exponent (PyYAML's float needs both).
        re.compile(r"[-+]?([0-9]+[eE][-+]?[0-9]+|([0-9]+)?\.[0-9]*[eE][0-9]+)"),
        "YAML 1.2 reads a number, PyYAML (YAML 1.1) a string: write a dot and a signed "
        "exponent, e.g. 1.0e-08 or 1.0e+05",
    ),
    (
        re.compile(r"0o[0-7]+|0b[01]+"),
        "YAML 1.1 and 1.2 disagree on 0o / 0b prefixes; write the decimal number",
    ),
)


class _Loader(yaml.SafeLoader):
    """A safe loader that refuses anchors and aliases while composing (so nothing expands)."""

    def compose_node(self, parent, index):
        event = self.peek_event()
        anchor = getattr(event, "anchor", None)
        if anchor is not None:
            kind = "alias *" if isinstance(event, yaml.AliasEvent) else "anchor &"
            raise _Refused(
                event.start_mark,
                f"{kind}{anchor}: anchors and aliases are not accepted in config files (they "
                "can expand without bound); write the values out",
            )
        return super().compose_node(parent, index)


class _Refused(Exception):
    """A refusal at a position (turned into ConfigError with the file name)."""

    def __init__(self, mark, message: str) -> None:
        super().__init__(message)
        self.mark = mark
        self.message = message


def loads_strict(text: str, name: str = "<config>") -> Any:
    """Parse config text strictly (module docstring); ``name`` is used in messages.

    Returns
    -------
    object
        The document (a mapping for a config file), or None for an empty document.

    Raises
    ------
    ConfigError
        Naming ``name``, the line and the key path of the first refused construct.
    """
    loader = _Loader(text)
    try:
        node = loader.get_single_node()
        if node is None:
            return None
        _check(node, ())
        return loader.construct_document(node)
    except _Refused as exc:
        raise ConfigError(f"{name}, line {exc.mark.line + 1}: {exc.message}") from None
    except yaml.YAMLError as exc:
        raise ConfigError(f"{name}: not valid YAML: {exc}") from None
    finally:
        loader.dispose()


def load_strict(path: str | Path) -> Any:
    """:func:`loads_strict` of a file's text."""
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
    except OSError as exc:
        raise ConfigError(f"{path}: cannot be read ({exc.strerror})") from None
    return loads_strict(text, str(path))


def _where(path: tuple) -> str:
    from isostatic.workflow.config_checks import key_path

    return key_path(path)


def _check(node: yaml.Node, path: tuple) -> None:
    if isinstance(node, yaml.MappingNode):
        seen: dict[Any, int] = {}
        for key_node, value_node in node.value:
            if key_node.tag == "tag:yaml.org,2002:merge":
                raise _Refused(
                    key_node.start_mark, "merge keys (<<) are not accepted in config files"
                )
            _check(key_node, path)
            key = key_node.value if isinstance(key_node, yaml.ScalarNode) else repr(key_node)
            line = key_node.start_mark.line + 1
            if key in seen:
                where = f" in {_where(path)}" if path else ""
                raise _Refused(
                    key_node.start_mark,
                    f"duplicate key {key!r}{where} (lines {seen[key]} and {line}): YAML keeps only "
                    "the last one, silently; merge the two",
                )
            seen[key] = line
            _check(value_node, (*path, key))
    elif isinstance(node, yaml.SequenceNode):
        for i, item in enumerate(node.value):
            _check(item, (*path, i))
    elif isinstance(node, yaml.ScalarNode) and node.style is None:
        for pattern, reason in _TRAPS:
            if pattern.fullmatch(node.value):
                raise _Refused(node.start_mark, f"{_where(path)} = {node.value}: {reason}")
