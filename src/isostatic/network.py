"""The one data type every part of the package exchanges: a contact network.

Lengths are in units of the mean bead diameter unless a name says otherwise.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping
from types import MappingProxyType
from typing import Any

import numpy as np

from isostatic.errors import NetworkValidationError

__all__ = ["ContactNetwork", "minimum_image"]


def minimum_image(
    displacement: np.ndarray, box: tuple[float, float] | None, periodic: tuple[bool, bool]
) -> np.ndarray:
    """Wrap displacement vectors to their nearest periodic image.

    Parameters
    ----------
    displacement : ndarray, shape (..., 2)
        Raw displacements (mean diameters).
    box : (Lx, Ly) or None
        Box lengths; only the periodic axes are used.
    periodic : (bool, bool)
        Which axes wrap.

    Returns
    -------
    ndarray, shape (..., 2)
        Displacements with each periodic component in [-L/2, L/2).
    """
    d = np.array(displacement, dtype=np.float64, copy=True)
    if box is None:
        return d
    for axis in (0, 1):
        if periodic[axis]:
            length = box[axis]
            d[..., axis] -= length * np.floor(d[..., axis] / length + 0.5)
    return d


def _readonly(array: np.ndarray) -> np.ndarray:
    array = np.ascontiguousarray(array)
    array.setflags(write=False)
    return array


def _float_array(name: str, value) -> np.ndarray:
    """``value`` as a float64 array; anything that is not numeric names the field."""
    try:
        array = np.array(value, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise NetworkValidationError(
            f"{name} must be a numeric array; got {type(value).__name__} ({exc})"
        ) from exc
    return array


def _bool_array(name: str, value) -> np.ndarray:
    """``value`` as a bool array: booleans, or integers that are all 0 or 1."""
    try:
        raw = np.asarray(value)
    except (TypeError, ValueError) as exc:
        raise NetworkValidationError(f"{name} must be a boolean array ({exc})") from exc
    if raw.dtype == bool:
        return np.array(raw, dtype=bool)
    if raw.size == 0 and raw.dtype.kind in "iuf":
        return np.zeros(raw.shape, dtype=bool)  # an empty list arrives as float64
    if raw.dtype.kind in "iu" and np.all((raw == 0) | (raw == 1)):
        return raw.astype(bool)
    raise NetworkValidationError(
        f"{name} must be a boolean array (or integers 0/1); got dtype {raw.dtype}"
    )


def _index_pairs(value) -> np.ndarray:
    """Contacts as an (n, 2) int64 array; strings, ragged lists and fractions are refused."""
    try:
        raw = np.asarray(value)
    except (TypeError, ValueError) as exc:
        raise NetworkValidationError(
            f"contacts must be an (n, 2) array of bead indices ({exc})"
        ) from exc
    if raw.size == 0:
        raw = raw.reshape(0, 2)
    if raw.ndim != 2 or raw.shape[1] != 2:
        raise NetworkValidationError(f"contacts must have shape (n, 2); got {raw.shape}")
    if raw.size == 0:
        return np.zeros((0, 2), dtype=np.int64)
    if raw.dtype.kind in "iu":
        return raw.astype(np.int64)
    if raw.dtype.kind != "f":
        raise NetworkValidationError(
            f"contacts must hold integer bead indices; got dtype {raw.dtype}"
        )
    if not (np.all(np.isfinite(raw)) and np.all(np.equal(np.mod(raw, 1), 0))):
        raise NetworkValidationError("contacts must hold integer bead indices")
    if np.abs(raw).max() >= 2.0**62:
        raise NetworkValidationError("contacts hold bead indices beyond the int64 range")
    return raw.astype(np.int64)


def _periodic(value) -> tuple[bool, bool]:
    """``periodic`` as two bools; a string ("no") or a wrong length is an error, not a truth."""
    if isinstance(value, str | bytes) or not hasattr(value, "__len__") or len(value) != 2:
        raise NetworkValidationError(
            f"periodic must be a pair of bools (x, y); got periodic={value!r}"
        )
    if not all(isinstance(v, bool | np.bool_) for v in value):
        raise NetworkValidationError(
            f"periodic must be a pair of bools (x, y); got periodic={value!r}"
        )
    return (bool(value[0]), bool(value[1]))


def _box(value) -> tuple[float, float] | None:
    """``box`` as two finite positive floats (or None)."""
    if value is None:
        return None
    if isinstance(value, str | bytes) or not hasattr(value, "__len__") or len(value) != 2:
        raise NetworkValidationError(
            f"box must be None or a pair (Lx, Ly) of positive lengths; got box={value!r}"
        )
    out = []
    for v in value:
        if isinstance(v, bool | np.bool_ | str | bytes):
            raise NetworkValidationError(f"box lengths must be numbers; got box={value!r}")
        try:
            out.append(float(v))
        except (TypeError, ValueError) as exc:
            raise NetworkValidationError(f"box lengths must be numbers; got box={value!r}") from exc
    if not all(np.isfinite(v) and v > 0 for v in out):
        raise NetworkValidationError(f"box lengths must be finite and positive: {tuple(out)}")
    return (out[0], out[1])


@dataclasses.dataclass(frozen=True, eq=False)
class ContactNetwork:
    """Beads, their contacts and the boundary information that fixes the force-balance equations.

    Parameters
    ----------
    positions : ndarray, shape (N, 2), float64
        Bead centres (mean diameters).
    radii : ndarray, shape (N,), float64
        Bead radii (mean diameters); must be positive.
    contacts : ndarray, shape (n, 2), int64
        Pairs ``(i, j)`` of bead indices. Each unordered pair appears at most once.
    box : (Lx, Ly) or None
        Box lengths; required when any axis is periodic.
    periodic : (bool, bool)
        Periodic axes. Contact vectors use the minimum image along them.
    fixed : ndarray, shape (N,), bool, optional
        Beads with no force-balance rows: they absorb any force (floor beads, hard ceilings).
        Default: no bead is fixed.
    end_active : ndarray, shape (n, 2), bool, optional
        ``end_active[c, k]`` says whether contact ``c`` enters the force balance of bead
        ``contacts[c, k]``. A ``False`` end is the floor cut of the paper's Fig. AddFloor: the
        boundary bead ignores the contact while the other bead still sees it as floor.
        Default: every end active.
    info : mapping, optional
        Metadata (builder, parameters, seeds, status). Stored read-only.

    Notes
    -----
    Arrays are copied, converted to float64/int64/bool and made read-only, then validated;
    a :class:`~isostatic.errors.NetworkValidationError` names the offending field.
    """

    positions: np.ndarray
    radii: np.ndarray
    contacts: np.ndarray
    box: tuple[float, float] | None = None
    periodic: tuple[bool, bool] = (False, False)
    fixed: np.ndarray | None = None
    end_active: np.ndarray | None = None
    info: Mapping[str, Any] = dataclasses.field(default_factory=dict)

    def __post_init__(self) -> None:
        set_ = object.__setattr__
        positions = _float_array("positions", self.positions)
        if positions.ndim != 2 or positions.shape[1] != 2:
            raise NetworkValidationError(f"positions must have shape (N, 2); got {positions.shape}")
        n_beads = positions.shape[0]
        radii = _float_array("radii", self.radii)
        if radii.shape != (n_beads,):
            raise NetworkValidationError(
                f"radii must have shape ({n_beads},) to match positions; got {radii.shape}"
            )
        contacts = _index_pairs(self.contacts)
        periodic = _periodic(self.periodic)
        box = _box(self.box)
        fixed = (
            np.zeros(n_beads, dtype=bool)
            if self.fixed is None
            else _bool_array("fixed", self.fixed)
        )
        end_active = (
            np.ones((contacts.shape[0], 2), dtype=bool)
            if self.end_active is None
            else _bool_array("end_active", self.end_active)
        )
        set_(self, "positions", _readonly(positions))
        set_(self, "radii", _readonly(radii))
        set_(self, "contacts", _readonly(contacts))
        set_(self, "periodic", periodic)
        set_(self, "box", box)
        set_(self, "fixed", _readonly(fixed))
        set_(self, "end_active", _readonly(end_active))
        if not isinstance(self.info, Mapping):
            raise NetworkValidationError(f"info must be a mapping; got {type(self.info).__name__}")
        set_(self, "info", MappingProxyType(dict(self.info)))
        self._validate()

    # ------------------------------------------------------------------ validation
    def _validate(self) -> None:
        n_beads = self.n_beads
        if not np.all(np.isfinite(self.positions)):
            bad = np.flatnonzero(~np.all(np.isfinite(self.positions), axis=1))
            raise NetworkValidationError(
                f"positions contain non-finite values (beads {bad[:10].tolist()})"
            )
        if not np.all(np.isfinite(self.radii)) or np.any(self.radii <= 0):
            bad = np.flatnonzero(~(np.isfinite(self.radii) & (self.radii > 0)))
            raise NetworkValidationError(
                f"radii must be finite and positive (beads {bad[:10].tolist()})"
            )
        if self.fixed.shape != (n_beads,):
            raise NetworkValidationError(
                f"fixed must have shape ({n_beads},); got {self.fixed.shape}"
            )
        if self.end_active.shape != self.contacts.shape:
            raise NetworkValidationError(
                f"end_active must have shape {self.contacts.shape}; got {self.end_active.shape}"
            )
        if any(self.periodic):
            if self.box is None:
                raise NetworkValidationError("box is required when an axis is periodic")
        if self.box is not None:
            if not all(np.isfinite(v) and v > 0 for v in self.box):
                raise NetworkValidationError(f"box lengths must be finite and positive: {self.box}")
        c = self.contacts
        if c.shape[0] == 0:
            return
        if c.min() < 0 or c.max() >= n_beads:
            bad = np.flatnonzero((c < 0).any(axis=1) | (c >= n_beads).any(axis=1))
            raise NetworkValidationError(
                f"contacts refer to beads outside 0..{n_beads - 1} "
                f"(contact {int(bad[0])}: {c[bad[0]].tolist()})"
            )
        self_contacts = np.flatnonzero(c[:, 0] == c[:, 1])
        if self_contacts.size:
            k = int(self_contacts[0])
            raise NetworkValidationError(
                f"contacts contain a self-contact: contact {k} joins bead {int(c[k, 0])} to itself"
            )
        key = np.sort(c, axis=1)
        key = key[:, 0] * n_beads + key[:, 1]
        order = np.argsort(key, kind="stable")
        dup = np.flatnonzero(np.diff(key[order]) == 0)
        if dup.size:
            a, b = int(order[dup[0]]), int(order[dup[0] + 1])
            raise NetworkValidationError(
                f"contacts contain a duplicate pair: contacts {a} and {b} both join beads "
                f"{sorted(c[a].tolist())}"
            )
        with np.errstate(over="ignore", invalid="ignore"):  # refused below, with a reason
            vectors = self.contact_vectors()
            lengths = np.linalg.norm(vectors, axis=1)
        if not (np.all(np.isfinite(vectors)) and np.all(np.isfinite(lengths))):
            # Positions near 1e154 and beyond overflow |R|^2: the normals become 0 and M loses
            # its columns, which would be reported as floppy modes (issue 28).
            k = int(np.flatnonzero(~(np.isfinite(lengths) & np.isfinite(vectors).all(axis=1)))[0])
            raise NetworkValidationError(
                f"contact {k} between beads {c[k].tolist()} has a non-finite length or vector "
                f"(positions up to {float(np.max(np.abs(self.positions))):.3g} overflow float64 "
                "in |R|^2): rescale the positions"
            )
        scale = 1e-12 * max(1.0, float(np.max(self.radii)))
        short = np.flatnonzero(lengths <= scale)
        if short.size:
            k = int(short[0])
            raise NetworkValidationError(
                f"contact {k} between beads {c[k].tolist()} has zero length "
                "(coincident bead centres): its direction is undefined"
            )
        self._check_periodic_box(vectors, lengths)

    def _check_periodic_box(self, vectors: np.ndarray, lengths: np.ndarray) -> None:
        """Refuse contacts whose periodic image is ambiguous in a box shorter than twice them.

        A contact's vector is its minimum image. Along a periodic axis shorter than twice the
        contact's touching length ``t = r_i + r_j`` the true vector of a touching pair may
        reach past half the box, and then the minimum image is another pair of points (a 3-bead
        arch in a 0.6 x 0.6 box gave forces 0.534 instead of 0.577). Such a contact is refused
        when its next image along that axis has a length at least as close to ``t`` as the
        minimum image's. Boxes at least ``2 t`` long are never refused. ``vectors`` and
        ``lengths`` are the minimum-image contact vectors and their norms.
        """
        if self.box is None or not any(self.periodic):
            return
        touch = self.radii[self.contacts[:, 0]] + self.radii[self.contacts[:, 1]]
        for axis, name in ((0, "x"), (1, "y")):
            length = self.box[axis]
            near = np.flatnonzero(length < 2.0 * touch) if self.periodic[axis] else []
            if len(near) == 0:
                continue
            other = vectors[near].copy()
            other[:, axis] -= np.where(other[:, axis] >= 0.0, length, -length)
            other_len = np.hypot(other[:, 0], other[:, 1])
            gain = np.abs(lengths[near] - touch[near]) - np.abs(other_len - touch[near])
            if np.any(gain >= 0.0):
                j = int(np.argmax(gain))
                k = int(near[j])
                raise NetworkValidationError(
                    f"the periodic box length L{name} = {length:.6g} is shorter than twice the "
                    f"touching length r_i + r_j = {touch[k]:.6g} of contact {k} (beads "
                    f"{self.contacts[k].tolist()}), and its next image (length "
                    f"{other_len[j]:.6g}) fits that length as well as the minimum image "
                    f"(length {lengths[k]:.6g}): contacts would wrap to other periodic images"
                )

    # ------------------------------------------------------------------ geometry
    @property
    def n_beads(self) -> int:
        """Number of beads N."""
        return int(self.positions.shape[0])

    @property
    def n_contacts(self) -> int:
        """Number of contacts n."""
        return int(self.contacts.shape[0])

    @property
    def mean_diameter(self) -> float:
        """Mean bead diameter, ``2 * mean(radii)`` (1 for every builder of this package)."""
        return float(2.0 * np.mean(self.radii)) if self.n_beads else 1.0

    def contact_vectors(self) -> np.ndarray:
        """Vectors ``R_ij = x_j - x_i`` (minimum image), shape (n, 2), mean diameters."""
        d = self.positions[self.contacts[:, 1]] - self.positions[self.contacts[:, 0]]
        return minimum_image(d, self.box, self.periodic)

    def contact_lengths(self) -> np.ndarray:
        """Centre-to-centre distances ``|R_ij|``, shape (n,), mean diameters."""
        return np.linalg.norm(self.contact_vectors(), axis=1)

    def contact_normals(self) -> np.ndarray:
        """Unit vectors ``n_ij`` from bead i to bead j, shape (n, 2)."""
        v = self.contact_vectors()
        return v / np.linalg.norm(v, axis=1)[:, None]

    def contact_points(self) -> np.ndarray:
        """Contact points, shape (n, 2), mean diameters, not wrapped into the box.

        The point divides ``x_i -> x_j`` in the ratio ``r_i : r_j``: the touching point for
        touching disks, and a consistent choice for the overlapping beads of perturbed lattices.
        """
        i = self.contacts[:, 0]
        r_i = self.radii[i]
        r_j = self.radii[self.contacts[:, 1]]
        frac = r_i / (r_i + r_j)
        return self.positions[i] + frac[:, None] * self.contact_vectors()

    def coordination(self) -> np.ndarray:
        """Number of contacts of each bead, shape (N,), int."""
        return np.bincount(self.contacts.ravel(), minlength=self.n_beads)

    def free_beads(self) -> np.ndarray:
        """Indices of beads that have force-balance rows (not ``fixed``), ascending."""
        return np.flatnonzero(~self.fixed)

    def replace(self, **changes: Any) -> ContactNetwork:
        """A copy with some fields replaced (validated again)."""
        return dataclasses.replace(self, **changes)

    def with_info(self, **entries: Any) -> ContactNetwork:
        """A copy whose ``info`` has extra or updated entries."""
        info = dict(self.info)
        info.update(entries)
        return dataclasses.replace(self, info=info)

    def __repr__(self) -> str:
        per = "".join(a for a, p in zip("xy", self.periodic, strict=True) if p) or "none"
        return (
            f"ContactNetwork(N={self.n_beads}, n={self.n_contacts}, "
            f"fixed={int(self.fixed.sum())}, cut_ends={int((~self.end_active).sum())}, "
            f"periodic={per}, box={self.box})"
        )
