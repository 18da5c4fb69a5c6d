"""Shared measurements for the pytest suite, computed with numpy independently of advrob."""

from __future__ import annotations

from pathlib import Path

import mpmath
import numpy as np
import pytest


def dare_residual(A, B, Q, R, X, S=None):
    """Relative DARE residual, the same normalization advrob reports (numpy, independent)."""
    A, B, Q, R, X = (np.atleast_2d(np.asarray(m, dtype=float)) for m in (A, B, Q, R, X))
    S = np.zeros_like(B) if S is None else np.asarray(S, dtype=float)
    K = np.linalg.solve(B.T @ X @ B + R, B.T @ X @ A + S.T)
    axa = A.T @ X @ A
    corr = (A.T @ X @ B + S) @ K
    res = Q + axa - corr - X
    scale = sum(np.linalg.norm(m) for m in (X, Q, axa, corr))
    return np.linalg.norm(res) / scale


def mp_dare_residual(A, B, Q, R, X, dps=60):
    """Relative DARE residual of the float matrix ``X`` at ``dps`` digits (advrob's normalization).

    The exact value of the figure ``dare_residual`` rounds: on ill-conditioned data the latter's
    own rounding error reaches 1e-8 (it put one ``X`` at 1.2e-8 whose 50-digit value is 4.6e-9).
    """
    with mpmath.workdps(dps):
        A, B, Q, R, X = (mpmath.matrix(np.atleast_2d(np.asarray(m, dtype=float)).tolist()) for m in (A, B, Q, R, X))
        axb = A.T * X * B
        corr = axb * mpmath.inverse(B.T * X * B + R) * axb.T
        axa = A.T * X * A
        res = Q + axa - corr - X
        return float(mpmath.mnorm(res, "f") / sum(mpmath.mnorm(m, "f") for m in (X, Q, axa, corr)))


def spectral_radius(M):
    """Largest eigenvalue modulus."""
    return float(max(abs(np.linalg.eigvals(M))))


def random_system(rng, n, m, radius=1.2):
    """Random ``(A, B, Q, R)`` with ``rho(A) = radius``, ``Q, R`` positive definite."""
    A = rng.standard_normal((n, n))
    A *= radius / spectral_radius(A)
    B = rng.standard_normal((n, m))
    C = rng.standard_normal((n, n))
    D = rng.standard_normal((m, m))
    return A, B, C.T @ C + 1e-2 * np.eye(n), D.T @ D + 1e-2 * np.eye(m)


@pytest.fixture
def rng():
    """A seeded generator: every test sees the same systems on every run."""
    return np.random.default_rng(20261213)


#: The matplotlib Figures `quick_run` drew, by PNG file name (closed, still inspectable).
_DRAWN: dict = {}


@pytest.fixture(scope="session")
def quick_run(tmp_path_factory):
    """`advrob reproduce --quick` once for the session: (output directory, stdout).

    Each figure module's ``_save`` is wrapped so that the Figure it saves is kept for
    :func:`quick_figures`; what is written is unchanged."""
    import contextlib
    import io

    from advrob.cli import main
    from advrob.paper import figure1, figure2, figure3, figure4

    out_dir = tmp_path_factory.mktemp("reproduce")
    buf = io.StringIO()
    with pytest.MonkeyPatch.context() as mp, contextlib.redirect_stdout(buf):
        for module in (figure1, figure2, figure3, figure4):
            def keep(fig, path, _save=module._save):
                _DRAWN[Path(path).name] = fig
                return _save(fig, path)
            mp.setattr(module, "_save", keep)
        assert main(["reproduce", "--quick", "--out", str(out_dir), "--no-progress"]) == 0
    return out_dir, buf.getvalue()


@pytest.fixture(scope="session")
def quick_figures(quick_run):
    """The matplotlib Figures of `quick_run`, by PNG file name."""
    return dict(_DRAWN)
