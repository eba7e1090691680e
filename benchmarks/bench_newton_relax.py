"""Second-order relaxation experiment (issue 29, ask 4): Newton on a fixed contact set vs FIRE.

Run as ``python benchmarks/bench_newton_relax.py OUT.json N [N ...] --packs K``. For each pack
``jammed(N, 1.4, SeedSequence([2012, N, k]))`` (rattlers removed, exactly isostatic) the box is
decompressed affinely to halve the pressure on the linear ``P = 0.8 (phi - phi_J)`` (a typical
stage-2 step of the protocol), and the state is relaxed to ``max |F| < force_tol`` twice from
the same start: by the package's FIRE kernel, and by Newton steps ``(H + eps I) du = F`` with the
sparse Hessian of the overlapping pairs (SuperLU, backtracking on the energy), the contact set
re-detected after every step (a change is counted; the next step uses the new set). Records
FIRE steps, Newton steps, contact-set changes and CPU seconds of each. Benchmark only: nothing
in the package uses it.
"""

import argparse
import json
import time

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from isostatic.packs import _fire
from isostatic.packs.jammed import default_tolerances, jammed


def _candidates(x, radii, box, skin):
    """Pairs within R_ij + skin, their minimum-image vectors x_j - x_i and R_ij."""
    pairs = _fire._candidate_pairs(x, radii, box, skin)
    d = x[pairs[:, 1]] - x[pairs[:, 0]]
    d -= box * np.round(d / box)
    return pairs, d, radii[pairs[:, 0]] + radii[pairs[:, 1]]


def _energy_force(n, pairs, d, rij):
    r = np.hypot(d[:, 0], d[:, 1])
    delta = np.clip(1.0 - r / rij, 0.0, None)
    fr = (2.0 * delta / (rij * r))[:, None] * d  # force on j is +fr, on i is -fr
    f = np.zeros((n, 2))
    np.add.at(f, pairs[:, 1], fr)
    np.add.at(f, pairs[:, 0], -fr)
    return float(np.sum(delta**2)), f, delta > 0


def _hessian(n, pairs, d, rij):
    """Sparse 2N x 2N Hessian of sum (1 - r / R)^2 over the listed (overlapping) pairs."""
    r = np.hypot(d[:, 0], d[:, 1])
    nv = d / r[:, None]
    d1 = -2.0 * (1.0 - r / rij) / rij  # dE/dr
    d2 = 2.0 / rij**2  # d2E/dr2
    nn = nv[:, :, None] * nv[:, None, :]
    k = d2[:, None, None] * nn + (d1 / r)[:, None, None] * (np.eye(2)[None] - nn)
    rows, cols, vals = [], [], []
    for a, b, sign in ((0, 0, 1.0), (1, 1, 1.0), (0, 1, -1.0), (1, 0, -1.0)):
        ia, ib = pairs[:, a], pairs[:, b]
        for p in range(2):
            for q in range(2):
                rows.append(2 * ia + p)
                cols.append(2 * ib + q)
                vals.append(sign * k[:, p, q])
    h = sp.coo_matrix(
        (np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))), shape=(2 * n, 2 * n)
    )
    return h.tocsc()


def newton_relax(x, radii, box, ftol, skin=0.1, max_steps=500):
    """Damped Newton (Levenberg-Marquardt) on the overlapping pairs' Hessian until max |F| < ftol.

    Energy and forces over all pairs within the skin (so pairs that close count), the Hessian of
    the overlapping ones; ``(H + mu I) du = F``, mu divided by 3 after a step that lowers the
    energy and multiplied by 10 (same state) after one that does not. Displacements are taken
    from the pair vectors of the last list build. Returns (factorisations, accepted steps,
    contact-set changes, max |F|).
    """
    n = x.shape[0]
    pairs, d_ref, rij = _candidates(x, radii, box, skin)
    u = np.zeros_like(x)
    d = d_ref.copy()
    energy, f, active = _energy_force(n, pairs, d, rij)
    mu = None
    factorisations = accepted = changes = 0
    while factorisations < max_steps:
        fmax = float(np.max(np.hypot(f[:, 0], f[:, 1])))
        if fmax < ftol:
            break
        h = _hessian(n, pairs[active], d[active], rij[active])
        if mu is None:
            mu = 1e-10 * abs(h.diagonal()).max()
        du = spla.splu(h + mu * sp.identity(2 * n, format="csc")).solve(f.ravel()).reshape(n, 2)
        factorisations += 1
        d_new = d_ref + ((u + du)[pairs[:, 1]] - (u + du)[pairs[:, 0]])
        e_new, f_new, act_new = _energy_force(n, pairs, d_new, rij)
        if e_new < energy or (e_new == energy and fmax > ftol and mu > 1.0):
            u += du
            changes += int(not np.array_equal(act_new, active))
            d, energy, f, active = d_new, e_new, f_new, act_new
            accepted += 1
            mu /= 3.0
            if np.max(np.hypot(u[:, 0], u[:, 1])) > 0.5 * skin:
                x += u
                x -= box * np.floor(x / box)
                pairs, d_ref, rij = _candidates(x, radii, box, skin)
                u[:] = 0.0
                d = d_ref.copy()
                energy, f, active = _energy_force(n, pairs, d, rij)
        else:
            mu *= 10.0
    x += u
    x -= box * np.floor(x / box)
    return factorisations, accepted, changes, fmax


def _one(n, k):
    net = jammed(n, 1.4, np.random.SeedSequence([2012, n, k]))
    info = net.info
    box = net.box[0]
    phi = info["phi_backbone"]
    phi_new = phi - 0.5 * info["pressure"] / 0.8
    scale = np.sqrt(phi / phi_new)
    x0 = net.positions * scale
    box_new = box * scale
    tol = default_tolerances(n, 1.4)
    row = dict(n=n, k=k, status=info["status"], pressure=info["pressure"], n_beads=net.n_beads)
    row["affine_contacts"] = int(np.sum(_fire.overlapping_pairs(x0, net.radii, box_new)[1] > 0))
    row["contacts"] = net.n_contacts
    x = x0.copy()
    c0 = time.process_time()
    code, steps, fmax, _, _ = _fire.fire_minimise(
        x, net.radii, box_new, tol["force_tol"], tol["dt0"], tol["dt_max"], 2_000_000, 0.1
    )
    row.update(fire_cpu_s=time.process_time() - c0, fire_steps=int(steps), fire_code=int(code))
    row["fire_contacts"] = int(np.sum(_fire.overlapping_pairs(x, net.radii, box_new)[1] > 0))
    x = x0.copy()
    c0 = time.process_time()
    facts, steps, changes, fmax = newton_relax(x, net.radii, box_new, tol["force_tol"])
    row.update(newton_cpu_s=time.process_time() - c0, newton_factorisations=facts)
    row.update(newton_steps=steps, newton_contact_set_changes=changes, newton_fmax=fmax)
    row["newton_contacts"] = int(np.sum(_fire.overlapping_pairs(x, net.radii, box_new)[1] > 0))
    return row


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__)
    p.add_argument("out")
    p.add_argument("sizes", type=int, nargs="+")
    p.add_argument("--packs", type=int, default=3)
    a = p.parse_args()
    jammed(32, 1.4, 0)  # compile (or load) the kernels outside the timings
    rows = []
    for n in a.sizes:
        for k in range(a.packs):
            rows.append(_one(n, k))
            print(rows[-1], flush=True)
            with open(a.out, "w") as fh:
                json.dump(rows, fh, indent=1)


if __name__ == "__main__":
    main()
