"""``python -m isostatic.workflow.stores``: verify stores, compare them with a config."""

from __future__ import annotations

import argparse
import os
from collections.abc import Iterable, Mapping, Sequence
from pathlib import Path
from typing import Any

from isostatic.workflow.identity import StoreIdentityError
from isostatic.workflow.stores._errors import StoreError
from isostatic.workflow.stores._read import read_identity, verify_store
from isostatic.workflow.stores._write import recover_store


def _stores_under(paths: Iterable[str]) -> list[Path]:
    found = []
    for p in map(Path, paths):
        if p.name.endswith(".zarr") or (p / "zarr.json").exists():
            found.append(p)
        elif p.is_dir():
            found.extend(
                q for q in sorted(p.rglob("*.zarr")) if q.is_dir() and not q.name.startswith(".")
            )
        else:
            found.append(p)
    return found


def expected_identity(path: str | os.PathLike, config: Mapping[str, Any]) -> dict[str, Any]:
    """What a store at ``path`` must record, by the sweep of a validated ``config``.

    The store's file stem names its sweep point and its folder the family (a folder may carry a
    suffix, e.g. ``responses/isotropic_floor/<point>.zarr``): such a store must record that
    point's id and parameters and the config's seed. A store that names no sweep point (e.g. the
    null-stress maps) must only record the seed.

    Returns
    -------
    dict
        ``expect`` for :func:`verify_store`.
    """
    from isostatic.workflow.config import sweep_points

    path = Path(path)
    stem = path.name.removesuffix(".zarr")
    folder = path.parent.name
    points = [p for p in sweep_points(config) if p.name == stem and folder.startswith(p.family)]
    expect: dict[str, Any] = {"config_seed": int(config["seed"])}
    if len(points) == 1:
        expect["point_id"] = points[0].id
        expect["parameters"] = dict(points[0].parameters)
    return expect


def _check_one(store: Path, args: argparse.Namespace, config: Mapping[str, Any] | None) -> str:
    """``""`` when the store passes, else the reason."""
    try:
        if args.recover and recover_store(store) is not None:
            print(f"restored {store} from the copy a crashed overwrite left")
        expect = None
        if config is not None:
            expect = expected_identity(store, config)
            if "config_seed" not in read_identity(store):
                expect.pop("config_seed")  # a store of no seeded job
        verify_store(store, data=not args.layout_only, expect=expect)
    except (StoreError, StoreIdentityError, ValueError) as exc:
        return str(exc)
    return ""


def main(argv: Sequence[str] | None = None) -> int:
    """``python -m isostatic.workflow.stores [--layout-only] [--config C] PATH...``: verify stores.

    Each PATH is a store or a folder searched for ``*.zarr`` stores. Prints one line per store
    (``ok`` or the error) and exits with 1 when any store is incomplete, damaged, or (with
    ``--config``) made for another sweep point or seed than the config gives for its path.
    """
    parser = argparse.ArgumentParser(
        prog="python -m isostatic.workflow.stores",
        description="Verify zarr stores against their manifests (docs/store_schema.md).",
    )
    parser.add_argument("paths", nargs="+", help="stores, or folders holding *.zarr stores")
    parser.add_argument(
        "--layout-only", action="store_true", help="check metadata and chunk files, not contents"
    )
    parser.add_argument(
        "--config", help="YAML config: check each store's identity against its sweep point"
    )
    parser.add_argument(
        "--recover",
        action="store_true",
        help="first restore stores that a crashed overwrite left as hidden .old-* folders",
    )
    args = parser.parse_args(argv)
    config = None
    if args.config:
        from isostatic.workflow.config import load_config

        config = load_config(args.config)
    bad = 0
    for store in _stores_under(args.paths):
        error = _check_one(store, args, config)
        if error:
            bad += 1
            print(f"BAD  {store}: {error}")
        else:
            print(f"ok   {store}")
    return 1 if bad else 0
