r"""What every bound returns -- a :class:`Bound` with its theorem's :class:`Condition`\ s checked --
and the matrix helpers the theorems share."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Dict, Sequence, Tuple

import numpy as np

from ...errors import InvalidArgumentError
from ...plant import Plant

# ------------------------------------------------------------------------------------------
# Result types
# ------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class Condition:
    r"""One hypothesis of a theorem, in the form ``lhs >= rhs`` (e.g. :math:`\gamma^2 \ge \dots`).

    Attributes
    ----------
    name : str
        The inequality in words, as the paper states it.
    lhs, rhs : float
    """

    name: str
    lhs: float
    rhs: float

    @property
    def ok(self) -> bool:
        """Whether ``lhs >= rhs`` (NaN on either side counts as failed)."""
        return bool(self.lhs >= self.rhs)

    def describe(self) -> str:
        """``name: lhs >= rhs`` with the numbers, for messages."""
        verdict = "holds" if self.ok else "fails"
        return f"{self.name} {verdict}: {self.lhs:.6g} vs {self.rhs:.6g}"


@dataclass(frozen=True)
class Bound:
    r"""A theorem's bound at one level :math:`\gamma`, with its conditions checked.

    Attributes
    ----------
    value : float
        The bound; NaN unless every condition holds.
    holds_condition : bool
        All conditions hold, so ``value`` is the theorem's bound.
    reason : str
        Empty when the conditions hold; otherwise the failed conditions with their numbers.
    expression : float
        The bound's formula evaluated whatever the conditions (NaN if it cannot be evaluated);
        a diagnostic, not a bound when ``holds_condition`` is false.
    actual : float
        The true value of the bounded quantity (the excess nominal cost
        :math:`NC(K_\gamma) - NC(K_\star)`, or :math:`|\xi|` for :func:`filter_gain_remainder`).
    gamma : float
    conditions : tuple of Condition
    terms : dict
        Intermediate quantities of the formula (norms, gramian singular values, ...).
    """

    value: float
    holds_condition: bool
    reason: str
    expression: float
    actual: float
    gamma: float
    conditions: Tuple[Condition, ...] = ()
    terms: Dict[str, float] = field(default_factory=dict)


def _bound(expression: float, actual: float, gamma: float, conditions: Sequence[Condition], **terms: float) -> Bound:
    failed = [c for c in conditions if not c.ok]
    return Bound(
        value=float("nan") if failed else float(expression),
        holds_condition=not failed,
        reason="; ".join(c.describe() for c in failed),
        expression=float(expression),
        actual=float(actual),
        gamma=float(gamma),
        conditions=tuple(conditions),
        terms={k: float(v) for k, v in terms.items()},
    )


def _infeasible(gamma: float, err: Exception, actual: float = float("nan")) -> Bound:
    # gamma at or below the smallest admissible level: the robust design does not exist, which
    # is the theorems' first hypothesis (gamma > gamma_inf) failing.
    cond = Condition(f"robust design exists at gamma ({type(err).__name__}: {err})", 0.0, 1.0)
    return _bound(float("nan"), actual, gamma, [cond])


# ------------------------------------------------------------------------------------------
# Matrix helpers
# ------------------------------------------------------------------------------------------


def _norm(M: np.ndarray) -> float:
    return float(np.linalg.norm(M, 2)) if M.size else 0.0


def _smin(M: np.ndarray) -> float:
    return float(np.linalg.svd(M, compute_uv=False).min())


def _spectral_radius(A: np.ndarray) -> float:
    return float(np.max(np.abs(np.linalg.eigvals(A)))) if A.size else 0.0


def _kappa(X: np.ndarray, Y: np.ndarray) -> float:
    r""":math:`\kappa(X, Y) = \max(\sigma_{\max}X, \sigma_{\max}Y) / \min(\sigma_{\min}X, \sigma_{\min}Y)`."""
    low = min(_smin(X), _smin(Y))
    return max(_norm(X), _norm(Y)) / low if low > 0 else float("inf")


def _positive(name: str, value: float) -> Condition:
    # A lower bound of the form (bracket)^2 needs bracket > 0; otherwise it is vacuous (the
    # square of a negative number bounds nothing).
    return Condition(f"{name} > 0 (else the bound is vacuous)", value, np.nextafter(0.0, 1.0))


def _finite(name: str, value: float) -> Condition:
    # "lhs >= rhs" form of "value < inf" (a singular weight makes kappa infinite).
    return Condition(f"{name} finite", 0.0 if np.isfinite(value) else -1.0, 0.0)


def _require_kind(plant: Plant, kind: str, theorem: str) -> None:
    if plant.kind != kind:
        raise InvalidArgumentError(
            f"{theorem} needs a {kind} plant, got kind {plant.kind!r}", {"argument": "plant", "kind": plant.kind}
        )


def _require_close(name: str, M: np.ndarray, target: np.ndarray, theorem: str) -> None:
    if M.shape != target.shape or not np.allclose(M, target, rtol=0, atol=1e-12 * max(1.0, _norm(target))):
        raise InvalidArgumentError(
            f"{theorem} assumes {name}; the plant's matrix differs", {"argument": name}
        )

