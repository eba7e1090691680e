"""Exceptions raised when input is bad or a numerical method cannot give a trustworthy answer.

Every error names what is wrong; none is raised in place of a result that merely looks odd.
"""

from __future__ import annotations

__all__ = [
    "ConfigError",
    "ConvergenceError",
    "ForceBalanceError",
    "InconsistentLoadError",
    "InsufficientDataError",
    "InvalidArgumentError",
    "IsostaticError",
    "NetworkValidationError",
    "RankDeterminationError",
    "SingularMatrixError",
]


class IsostaticError(Exception):
    """Base class of the package's errors."""


class NetworkValidationError(IsostaticError, ValueError):
    """A ContactNetwork (or an array meant for one) is malformed; the message names the field."""


class InvalidArgumentError(IsostaticError, ValueError):
    """A library function's argument is outside its domain; the message names it and its value."""


class InconsistentLoadError(IsostaticError):
    """The applied load is not in the image of the contact matrix M.

    No set of contact forces balances it: the network has floppy modes that the load excites.
    ``projection`` is the relative size of the load's component along the floppy modes.
    """

    def __init__(self, message: str, projection: float | None = None):
        super().__init__(message)
        self.projection = projection


class ForceBalanceError(IsostaticError):
    """A solve finished but its force-balance residual exceeds the bound: the result is not used."""

    def __init__(self, message: str, residual: float | None = None):
        super().__init__(message)
        self.residual = residual


class SingularMatrixError(IsostaticError):
    """A direct factorisation was asked of a matrix that is singular (structurally or numerically).

    Raised by the ``lu`` and ``normal`` force solvers instead of SciPy's ``RuntimeError`` ("Factor
    is exactly singular"); the ``deflated`` and ``dense`` methods handle such matrices.
    """


class RankDeterminationError(IsostaticError):
    """The rank of M could not be decided: a singular value lies too close to the tolerance."""


class ConvergenceError(IsostaticError):
    """An iterative method (minimiser, iterative solver, eigen-solver) did not converge."""


class ConfigError(IsostaticError, ValueError):
    """A configuration key or value is invalid; the message names the key."""


class InsufficientDataError(IsostaticError, ValueError):
    """Too few independent units (packs, sizes) for the asked statistic or error bar.

    Raised instead of returning an error bar of zero (one pack has no spread to resample).
    """
