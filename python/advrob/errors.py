"""Exceptions raised by advrob.

Every failure is an :class:`AdvrobError`. Input mistakes are also :class:`ValueError`
(``except ValueError`` keeps working); an argument of the wrong type is an
:class:`ArgumentTypeError`, which is a :class:`TypeError` as well. Numerical outcomes that leave
no verified answer are :class:`NoSolutionError`. Each exception carries the measured figures in ``.details``.
"""

from __future__ import annotations

from typing import Any, Mapping


class AdvrobError(Exception):
    """Root of all advrob exceptions.

    Parameters
    ----------
    message : str
        Human-readable description, naming the argument or the measured figures.
    details : mapping, optional
        Machine-readable figures (argument name, residual, spectral radius, ...).
    """

    def __init__(self, message: str, details: Mapping[str, Any] | None = None) -> None:
        super().__init__(message)
        self.details: dict[str, Any] = dict(details or {})


class ShapeError(AdvrobError, ValueError):
    """An argument has the wrong shape; ``details['argument']`` names it."""


class NonFiniteError(AdvrobError, ValueError):
    """An argument contains NaN or infinity; ``details['index']`` is the first such entry.

    Raised by a batch function, ``details['batch_index']`` is the problem's position in the batch.
    """


class NotSymmetricError(AdvrobError, ValueError):
    """A matrix that must be symmetric is not (``details['asymmetry']`` is relative)."""


class InvalidArgumentError(AdvrobError, ValueError):
    """An argument has a value outside its domain; ``details['argument']`` names it."""


class ArgumentTypeError(InvalidArgumentError, TypeError):
    """An argument has the wrong type (a string for a number, a float for a count, ...).

    A :class:`TypeError`, and an :class:`InvalidArgumentError` so that code catching the
    latter (or ``ValueError``) for every input mistake keeps working.
    """


class NoSolutionError(AdvrobError):
    """No answer passed verification; ``details`` holds the diagnostics."""

    @property
    def diagnostics(self) -> dict[str, Any]:
        """The measured figures that show why (alias of ``details``)."""
        return self.details


class NotStableError(NoSolutionError):
    """A matrix must be Schur stable (spectral radius < 1) and is not."""


class NotAdmissibleError(NoSolutionError):
    """A game solution violates the saddle-point conditions (X >= 0, maximizer block < 0)."""


class NotConvergedError(NoSolutionError):
    r"""An iteration hit its bound before meeting its tolerance.

    ``details['iterations']`` is the bound that was hit, ``details['last_change']`` the last
    relative update (for a level search: the relative bracket width), and
    ``details['history']`` the levels :math:`\gamma` evaluated, in order (empty for
    iterations that are not searches over :math:`\gamma`).
    """


class NotDifferentiableError(AdvrobError, ValueError):
    r"""A derivative was asked for where none exists.

    E.g. the adversarial cost at a budget whose optimal level sits at the H-infinity boundary
    (``details['gamma']``, ``details['power']`` below the budget): there the map is not smooth
    and no gradient is returned.
    """


__all__ = [
    "AdvrobError",
    "ShapeError",
    "NonFiniteError",
    "NotSymmetricError",
    "InvalidArgumentError",
    "ArgumentTypeError",
    "NoSolutionError",
    "NotStableError",
    "NotAdmissibleError",
    "NotConvergedError",
    "NotDifferentiableError",
]
