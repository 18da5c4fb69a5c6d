"""How `advrob reproduce` draws the figures, read off the matplotlib Figures it saved (the quick
run of conftest.py): one panel letter per panel, axes that hold and fit the plotted data,
legends legible and off the data, tick labels that do not collide."""

from __future__ import annotations

import re

import numpy as np
import pytest

from advrob.paper.figures import FIGURES

PNGS = [f"{spec.stem}.png" for spec in FIGURES.values()]
LETTER = re.compile(r"\(([a-z])\)")
#: Smallest legend font (points) a reader can read in the PNG without zooming.
LEGIBLE = 9.0
#: The data span at least this fraction of each axis (in decades on a log axis).
FITTED = 0.8


@pytest.fixture(scope="module")
def drawn(quick_figures):
    assert sorted(quick_figures) == sorted(PNGS)
    for fig in quick_figures.values():
        fig.canvas.draw()  # positions of legends and tick labels
    return quick_figures


def _texts(fig):
    titles = [ax.get_title(loc) for ax in fig.axes for loc in ("left", "center", "right")]
    return titles + [t.get_text() for t in fig.texts] + ([fig._suptitle.get_text()] if fig._suptitle else [])


@pytest.mark.parametrize("png", PNGS)
def test_each_panel_has_one_letter_and_the_letters_run_once_through_the_figure(drawn, png):
    fig = drawn[png]
    letters = [m for text in _texts(fig) for m in LETTER.findall(text)]
    n = len(fig.axes)
    expected = [chr(ord("a") + i) for i in range(n)] if n > 1 else []
    assert letters == expected, (png, _texts(fig))
    for ax in fig.axes:
        assert len(LETTER.findall(ax.get_title())) == (n > 1), ax.get_title()


def _scaled(values, log):
    return np.log10(values) if log else values


def _data(ax):
    """Every drawn vertex of lines and filled regions, in data coordinates: finite, and
    positive on a log axis (matplotlib draws nothing else)."""
    parts = [np.asarray(line.get_xydata(), dtype=float) for line in ax.lines]
    parts += [np.asarray(p.vertices, dtype=float) for c in ax.collections for p in c.get_paths()]
    xy = np.concatenate([p.reshape(-1, 2) for p in parts])
    keep = np.all(np.isfinite(xy), axis=1)
    for k, scale in enumerate((ax.get_xscale(), ax.get_yscale())):
        if scale == "log":
            keep &= xy[:, k] > 0
    return xy[keep]


@pytest.mark.parametrize("png", PNGS)
def test_axes_hold_the_plotted_data_and_fit_it(drawn, png):
    for ax in drawn[png].axes:
        xy = _data(ax)
        assert len(xy) > 1, ax.get_title()
        for k, (lim, scale) in enumerate(((ax.get_xlim(), ax.get_xscale()), (ax.get_ylim(), ax.get_yscale()))):
            lo, hi = _scaled(np.array(sorted(lim)), scale == "log")
            v = _scaled(xy[:, k], scale == "log")
            slack = 1e-9 * (hi - lo)
            assert lo - slack <= v.min() and v.max() <= hi + slack, (png, ax.get_title(), "xy"[k], (lo, hi), (v.min(), v.max()))
            assert (v.max() - v.min()) >= FITTED * (hi - lo), (png, ax.get_title(), "xy"[k], (lo, hi), (v.min(), v.max()))


def _legends(fig):
    return [ax.get_legend() for ax in fig.axes if ax.get_legend() is not None] + list(fig.legends)


def _display_samples(ax):
    """Display coordinates of the data: vertices of lines and filled regions, and points along
    each line's segments (a legend must not sit on a line between two vertices either)."""
    pts = [_data(ax)]
    for line in ax.lines:
        xy = np.asarray(line.get_xydata(), dtype=float)
        for t in np.linspace(0, 1, 9)[1:-1]:
            pts.append(xy[:-1] + t * (xy[1:] - xy[:-1]))
    xy = np.concatenate(pts)
    return ax.transData.transform(xy[np.all(np.isfinite(xy), axis=1)])


@pytest.mark.parametrize("png", PNGS)
def test_legends_are_legible_and_off_the_data(drawn, png):
    fig = drawn[png]
    assert _legends(fig), png
    for legend in _legends(fig):
        sizes = [t.get_fontsize() for t in legend.get_texts()] + [legend.get_title().get_fontsize()]
        assert min(sizes) >= LEGIBLE, (png, sizes)
    for ax in fig.axes:
        legend = ax.get_legend()
        if legend is None:
            continue
        box = legend.get_window_extent()
        pts = _display_samples(ax)
        inside = (box.x0 < pts[:, 0]) & (pts[:, 0] < box.x1) & (box.y0 < pts[:, 1]) & (pts[:, 1] < box.y1)
        assert not inside.any(), (png, ax.get_title(), pts[inside][:3])


def _extents(labels, axes_box, k):
    # Labels of ticks in view only: matplotlib keeps (undrawn) labels of ticks outside it.
    lo, hi = sorted((axes_box.x0, axes_box.x1) if k == 0 else (axes_box.y0, axes_box.y1))
    boxes = [t.get_window_extent() for t in labels if t.get_visible() and t.get_text()]
    return sorted(((b.x0, b.x1) if k == 0 else (b.y0, b.y1)) for b in boxes
                  if lo - 1 <= ((b.x0 + b.x1) if k == 0 else (b.y0 + b.y1)) / 2 <= hi + 1)


@pytest.mark.parametrize("png", PNGS)
def test_tick_labels_do_not_collide(drawn, png):
    for ax in drawn[png].axes:
        box = ax.get_window_extent()
        for k, axis in enumerate((ax.xaxis, ax.yaxis)):
            spans = _extents(axis.get_ticklabels(which="both"), box, k)
            gaps = [b[0] - a[1] for a, b in zip(spans, spans[1:])]
            assert all(g >= 2 for g in gaps), (png, ax.get_title(), "xy"[k], [t.get_text() for t in axis.get_ticklabels(which="both")], gaps)
