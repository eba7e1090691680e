"""Compare every zarr array and the angle table of two workflow result trees, byte for byte.

    python workflow/checks/compare_results.py RUN_A RUN_B

Arrays whose name says they are timings (``timings/*``, ``*seconds*``, ``*time*``) are skipped:
they measure the machine, not the physics. Exit status 1 when anything differs.
"""

import pathlib
import sys
import warnings

import zarr


def _arrays(group, prefix=""):
    for name, array in group.arrays():
        yield prefix + name, array
    for name, sub in group.groups():
        yield from _arrays(sub, prefix + name + "/")


def main(a: pathlib.Path, b: pathlib.Path) -> int:
    warnings.filterwarnings("ignore", message="Object at .snakemake_timestamp")
    differences = compared = 0
    for store in sorted((a / "results").rglob("*.zarr")):
        rel = store.relative_to(a)
        left = dict(_arrays(zarr.open_group(str(store), mode="r")))
        right = dict(_arrays(zarr.open_group(str(b / rel), mode="r")))
        if set(left) != set(right):
            print("different array names:", rel, sorted(set(left) ^ set(right)))
            differences += 1
            continue
        for name, array in left.items():
            if "time" in name or "seconds" in name:
                continue
            compared += 1
            x, y = array[...], right[name][...]
            if x.dtype != y.dtype or x.shape != y.shape or x.tobytes() != y.tobytes():
                print("different:", rel, name)
                differences += 1
    table = "results/tables/contact_angle_vs_light_cone.csv"
    if (a / table).exists() and (a / table).read_bytes() != (b / table).read_bytes():
        print("different:", table)
        differences += 1
    print(f"compared {compared} arrays: {differences} differences")
    return 1 if differences else 0


if __name__ == "__main__":
    sys.exit(main(pathlib.Path(sys.argv[1]), pathlib.Path(sys.argv[2])))
