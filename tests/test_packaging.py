"""Packaging: the library installs and imports without the workflow stack, quickly, with one
version, its type marker, and its numba cache outside the source tree."""

from __future__ import annotations

import ast
import os
import re
import subprocess
import sys
import tomllib
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PACKAGE = ROOT / "src" / "isostatic"

#: The README's library example: a small sequential pack and a point load on its highest bead.
EXAMPLE = """\
import numpy as np
from isostatic import sequential, solve_forces
pack = sequential(200, width=14.0, alpha=1.4, seed=1)  # bumpy floor, free top
load = np.zeros((pack.n_beads, 2)); load[np.argmax(pack.positions[:, 1])] = (0.0, -1.0)
sol = solve_forces(pack, load)  # unit downward point force on the highest bead
print(f"{sol.residual:.1e}", sol.forces.shape)
"""

#: Never imported by ``import isostatic``: the workflow stack and the numerics' heavy parts.
HEAVY = ("numpy", "scipy", "numba", "zarr", "dask", "distributed", "matplotlib", "snakemake",
         "xarray", "tqdm", "jsonschema", "yaml")  # fmt: skip
WORKFLOW_ONLY = ("snakemake", "dask", "zarr", "xarray", "matplotlib", "jsonschema", "pyyaml",
                 "tqdm")  # fmt: skip


def _env(**extra: str) -> dict[str, str]:
    """This process's environment with the tree under test first on the path."""
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join([str(ROOT / "src"), env.get("PYTHONPATH", "")])
    env.update(extra)
    return env


def _run(code: str, **env: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          check=True, env=_env(**env), cwd=ROOT)  # fmt: skip


def _pyproject() -> dict:
    return tomllib.loads((ROOT / "pyproject.toml").read_text(encoding="utf-8"))


def _requirement_names(requirements: list[str]) -> set[str]:
    return {re.split(r"[\[<>=!~; ]", r, maxsplit=1)[0].lower() for r in requirements}


def test_import_isostatic_loads_no_heavy_module():
    out = _run(f"import sys, isostatic\nprint([m for m in {HEAVY!r} if m in sys.modules])")
    assert out.stdout.strip() == "[]"


def test_import_isostatic_is_fast():
    # -X importtime: the cumulative microseconds of `import isostatic` (interpreter start-up
    # excluded), on the last line of stderr.
    command = [sys.executable, "-X", "importtime", "-c", "import isostatic"]
    proc = subprocess.run(command, capture_output=True, text=True, check=True, env=_env(), cwd=ROOT)
    last = [line for line in proc.stderr.splitlines() if line.rstrip().endswith("| isostatic")]
    microseconds = int(last[-1].split("|")[1])
    assert microseconds < 500_000, f"import isostatic took {microseconds / 1e6:.2f} s"


def test_every_public_name_loads_and_the_type_checking_block_matches():
    import isostatic

    for name in isostatic.__all__:
        assert getattr(isostatic, name) is not None, name
    assert set(isostatic.__all__) <= set(dir(isostatic))
    with pytest.raises(AttributeError, match="no_such_name"):
        _ = isostatic.no_such_name
    # What type checkers see (the TYPE_CHECKING imports) is what loads at run time.
    tree = ast.parse((PACKAGE / "__init__.py").read_text(encoding="utf-8"))
    block = next(
        n for n in tree.body if isinstance(n, ast.If) and ast.unparse(n.test) == "TYPE_CHECKING"
    )
    seen = {(node.module, a.name) for node in block.body for a in node.names}
    lazy = {(module, name) for module, names in isostatic._LAZY_NAMES.items() for name in names}
    assert seen == lazy
    assert {name for _, name in lazy} | {"__version__"} <= set(isostatic.__all__)
    for module, name in lazy:  # each name is the object of the module it is listed under
        assert getattr(sys.modules[module], name) is getattr(isostatic, name)


def test_one_version_and_the_type_marker_shipped():
    import isostatic

    project = _pyproject()
    assert isostatic.__version__ == project["project"]["version"]
    assert (PACKAGE / "py.typed").is_file()
    assert "py.typed" in project["tool"]["setuptools"]["package-data"]["isostatic"]


def test_core_dependencies_are_the_library_only():
    project = _pyproject()["project"]
    assert _requirement_names(project["dependencies"]) == {"numpy", "scipy", "numba"}
    extras = project["optional-dependencies"]
    assert set(WORKFLOW_ONLY) <= _requirement_names(extras["workflow"])
    assert "matplotlib" in _requirement_names(extras["plot"])
    assert {"isostatic", "pytest", "ruff", "import-linter", "hypothesis"} <= _requirement_names(
        extras["test"]
    )
    assert any(r.startswith("isostatic[workflow]") for r in extras["test"])
    assert "cluster" in extras and "benchmarks" in extras


def test_numba_cache_in_the_user_cache_directory(tmp_path):
    code = (
        "import sys, numba\n"
        "from isostatic.packs import _fire\n"
        "s = sys.modules['isostatic.packs.sequential']\n"
        "print(_fire._fire_minimise._cache.cache_path)\n"
        "print(s._deposit._cache.cache_path)\n"
        "print(repr(numba.config.CACHE_DIR))\n"
    )
    env = {k: v for k, v in os.environ.items() if k != "NUMBA_CACHE_DIR"}
    env["XDG_CACHE_HOME"] = str(tmp_path / "xdg")
    env["PYTHONPATH"] = str(ROOT / "src")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True, env=env, cwd=ROOT).stdout.splitlines()  # fmt: skip
    expected = tmp_path / "xdg" / "isostatic" / "numba"
    assert all(Path(p).is_relative_to(expected) for p in out[:2]), out
    assert out[2] == "''"  # numba's own setting (other numba code) is left alone
    # A user's NUMBA_CACHE_DIR wins.
    env["NUMBA_CACHE_DIR"] = str(tmp_path / "mine")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True, env=env, cwd=ROOT).stdout.splitlines()  # fmt: skip
    assert all(Path(p).is_relative_to(tmp_path / "mine") for p in out[:2]), out


def _kernel_module_env(tmp_path: Path) -> dict[str, str]:
    """Environment of a subprocess that imports a kernel module written to ``tmp_path``, with a
    numba cache of its own under ``tmp_path / "xdg"``."""
    env = _env(XDG_CACHE_HOME=str(tmp_path / "xdg"))
    env.pop("NUMBA_CACHE_DIR", None)
    env["PYTHONPATH"] = os.pathsep.join([str(tmp_path), env["PYTHONPATH"]])
    return env


def test_first_compilation_is_announced_once_then_cached(tmp_path):
    (tmp_path / "tiny_kernel.py").write_text(
        "from isostatic.packs._jit import first_use, njit\n"
        "@njit\ndef twice(x):\n    return 2.0 * x\n"
        "def run():\n"
        "    with first_use(twice, 'the tiny kernel', 1.0):\n        first = twice(1.5)\n"
        "    with first_use(twice, 'the tiny kernel', 1.0):\n        return first + twice(1.0)\n",
        encoding="utf-8",
    )
    env = _kernel_module_env(tmp_path)
    code = "import tiny_kernel\nprint(tiny_kernel.run())"

    def run() -> subprocess.CompletedProcess:
        return subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                              check=True, env=env, cwd=tmp_path)  # fmt: skip

    first = run()
    assert first.stdout.strip() == "5.0"
    lines = first.stderr.splitlines()
    assert [line.split(" (")[0] for line in lines] == [
        "isostatic: compiling the tiny kernel",
        "isostatic: the tiny kernel compiled",
    ]
    assert str(tmp_path / "xdg" / "isostatic" / "numba") in lines[0]
    second = run()  # a new process finds the kernel in the cache: nothing to say
    assert second.stdout.strip() == "5.0" and second.stderr == ""


def test_processes_starting_at_once_compile_a_kernel_once(tmp_path):
    # Two processes meet at a file barrier and first-use the same uncached kernel together; the
    # first compiles it under the kernel's lock (and holds it a moment longer), the other waits
    # and loads it from the cache: one announcement, and a cache hit in the second process.
    (tmp_path / "shared_kernel.py").write_text(
        "import os, sys, time\n"
        "from isostatic.packs._jit import first_use, njit\n"
        "@njit\ndef thrice(x):\n    return 3.0 * x\n"
        "def run(barrier):\n"
        "    open(os.path.join(barrier, str(os.getpid())), 'w').close()\n"
        "    while len(os.listdir(barrier)) < 2:\n        time.sleep(0.001)\n"
        "    with first_use(thrice, 'the shared kernel', 1.0):\n"
        "        value = thrice(2.0)\n        time.sleep(0.5)\n"
        "    print(value, thrice.stats.cache_hits.get(thrice.signatures[0], 0))\n",
        encoding="utf-8",
    )
    env = _kernel_module_env(tmp_path)
    barrier = tmp_path / "barrier"
    barrier.mkdir()
    code = f"import shared_kernel\nshared_kernel.run({str(barrier)!r})"
    procs = [
        subprocess.Popen([sys.executable, "-c", code], stdout=subprocess.PIPE,
                         stderr=subprocess.PIPE, text=True, env=env, cwd=tmp_path)
        for _ in range(2)
    ]  # fmt: skip
    results = [proc.communicate(timeout=120) for proc in procs]
    assert [proc.returncode for proc in procs] == [0, 0], results
    compiled = [err for _, err in results if "compiling the shared kernel" in err]
    assert len(compiled) == 1, results
    hits = sorted(int(out.split()[1]) for out, _ in results)
    assert [float(out.split()[0]) for out, _ in results] == [6.0, 6.0]
    assert hits == [0, 1]  # the waiting process loaded the other's compiled kernel


@pytest.mark.slow
def test_pip_install_without_extras_runs_the_library_example(tmp_path):
    venv = tmp_path / "venv"
    subprocess.run([sys.executable, "-m", "venv", str(venv)], check=True)
    python = venv / "bin" / "python"
    subprocess.run([str(python), "-m", "pip", "install", "-q", str(ROOT)], check=True,
                   capture_output=True, cwd=tmp_path)  # fmt: skip
    env = {k: v for k, v in os.environ.items() if k not in {"PYTHONPATH", "NUMBA_CACHE_DIR"}}
    env["XDG_CACHE_HOME"] = str(tmp_path / "cache")
    check = (
        "import importlib.util, sys, isostatic\n"
        f"print([m for m in {WORKFLOW_ONLY[:-3]!r} if importlib.util.find_spec(m)])\n"
        "print(isostatic.__file__)\n"
    )
    out = subprocess.run([str(python), "-c", check], capture_output=True, text=True,
                         check=True, env=env, cwd=tmp_path).stdout.splitlines()  # fmt: skip
    assert out[0] == "[]"  # no workflow package came with the library
    assert Path(out[1]).is_relative_to(venv)
    got = subprocess.run([str(python), "-c", EXAMPLE], capture_output=True, text=True,
                         check=True, env=env, cwd=tmp_path)  # fmt: skip
    residual, shape = got.stdout.split(maxsplit=1)
    assert float(residual) < 1e-10 and shape.strip() == "(400,)"
    assert "compiling the deposition kernel" in got.stderr
