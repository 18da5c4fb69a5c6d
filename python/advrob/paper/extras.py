"""The figures' optional dependencies (the ``figures`` extra): matplotlib, scipy and the
progress bars of tqdm, imported on first use so that the engine runs without them."""

from __future__ import annotations

from types import ModuleType
from typing import Any, Iterable, Sequence

from .. import _optional
from .._progress import bar as _bar


def require(module: str) -> ModuleType:
    """Import an optional dependency of the figures, or fail naming the ``figures`` extra
    (:func:`advrob._optional.require`).

    Parameters
    ----------
    module : str
        ``"tqdm"``, ``"matplotlib"``, ``"scipy.linalg"``, ...

    Returns
    -------
    module

    Raises
    ------
    ImportError
        With the install command ``pip install 'advrob[figures]'``.

    Examples
    --------
    >>> require("scipy.linalg").__name__
    'scipy.linalg'
    >>> require("not_a_module_anywhere")
    Traceback (most recent call last):
    ...
    ImportError: advrob's figures need not_a_module_anywhere, which is not installed: pip install 'advrob[figures]'
    """
    return _optional.require(module, "figures", "advrob's figures")


def _progress(items: Sequence[Any], desc: str, enabled: bool, unit: str = "design") -> Iterable[Any]:
    shown = _bar(enabled, "figures", "advrob's figures", iterable=items, desc=desc, unit=unit)
    return items if shown is None else shown


def _progress_bar(total: int, desc: str, enabled: bool) -> Any:  # a tqdm bar, or None
    return _bar(enabled and total > 0, "figures", "advrob's figures", total=total, desc=desc, unit="design")


__all__ = ["require"]
