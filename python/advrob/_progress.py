"""Progress bars: drawn only on a terminal.

A tqdm bar redraws itself with carriage returns; on a pipe or in a log file these are junk
lines. Every progress bar of the package (the figures, the cart-pole simulation, the sweeps)
asks :func:`wanted` first, so a bar appears only when it was asked for *and* stderr is a
terminal, and tqdm (an optional dependency) is imported only then.
"""

from __future__ import annotations

import sys
from typing import Any, Optional, TextIO

from ._optional import require


def wanted(requested: bool, stream: Optional[TextIO] = None) -> bool:
    """Whether to draw a progress bar: it was requested and ``stream`` is a terminal.

    Parameters
    ----------
    requested : bool
        The caller's ``progress`` argument.
    stream : file-like, optional
        Where the bar would be drawn; default :data:`sys.stderr` (looked up at call time, so
        a redirected stderr counts). An object without ``isatty`` is not a terminal.

    Returns
    -------
    bool

    Raises
    ------
    None
        A stream whose ``isatty`` fails (a closed file) is not a terminal.

    Examples
    --------
    >>> import io
    >>> wanted(True, io.StringIO()), wanted(False, io.StringIO())
    (False, False)
    """
    if not requested:
        return False
    stream = sys.stderr if stream is None else stream
    try:
        return bool(stream.isatty())
    except (AttributeError, ValueError, OSError):  # no isatty, or a closed stream
        return False


def bar(requested: bool, extra: str, user: str, **options: Any) -> Any:
    """A tqdm progress bar on stderr if :func:`wanted`, else ``None``.

    Parameters
    ----------
    requested : bool
        The caller's ``progress`` argument.
    extra : str
        The package extra that installs tqdm, for the message of a missing tqdm
        (:func:`advrob._optional.require`).
    user : str
        Who needs it, for that message.
    **options
        Passed to ``tqdm.tqdm`` (``iterable``, ``total``, ``desc``, ``unit``, ...); the bar
        is transient (``leave=False``) and fits the terminal (``dynamic_ncols=True``) unless
        ``options`` say otherwise.

    Returns
    -------
    tqdm.tqdm or None
        ``None`` when no bar is wanted: the caller then iterates or counts without one.

    Raises
    ------
    ImportError
        A bar is wanted and tqdm is not installed; the message names ``extra``.

    Examples
    --------
    Under doctest stderr is not a terminal, so there is no bar and tqdm is not imported:

    >>> bar(True, "figures", "advrob's figures", total=10) is None
    True
    """
    if not wanted(requested):
        return None
    tqdm = require("tqdm", extra, user).tqdm
    return tqdm(**{"leave": False, "dynamic_ncols": True, **options})


__all__ = ["wanted", "bar"]
