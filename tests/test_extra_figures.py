"""The extra figures (not the paper's): `tune-orders` draws what its rows say, says that it is
not a figure of the paper, and is made only when named (never by the default `advrob
reproduce`, which makes the paper's Figures 1-4)."""

from __future__ import annotations

import math
import re
import subprocess
import sys
from pathlib import Path

import pytest

pytest.importorskip("jax")
pytest.importorskip("matplotlib")

import advrob  # noqa: E402
from advrob.paper import figures, tuning_orders  # noqa: E402

EPS = 0.1


@pytest.fixture(scope="module")
def rows():
    # Small settings: the integrator's orders 0 and 1, design starts only, 5 steps a stage.
    return tuning_orders.tuning_orders_data(cases=tuning_orders.CASES[:1], orders=[0, 1], progress=False,
                                            n_random=0, maxiter=5)


@pytest.fixture(scope="module")
def drawn(rows, tmp_path_factory):
    import matplotlib

    matplotlib.use("Agg")
    kept = {}
    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(tuning_orders, "_save", lambda fig, path: kept.setdefault("fig", fig) and Path(path))
        tuning_orders.plot_tuning_orders(rows, tmp_path_factory.mktemp("extra") / "t.png")
    fig = kept["fig"]
    fig.canvas.draw()
    return fig


def test_the_rows_are_the_cores_evaluations(rows):
    plant = advrob.examples.integrator("output_feedback", rho=0.5)
    alg2 = next(r for r in rows if r["controller"] == "Algorithm 2")
    assert alg2["adversarial_cost"] == pytest.approx(
        advrob.adversarial_cost(plant, advrob.robust_controller(plant, EPS).controller, EPS), rel=1e-12)
    by_order = {r["order"]: r for r in rows if r["controller"] == "tune"}
    # u = k y closes [[1, rho], [k, 1]] (trace 2): no static gain stabilizes.
    assert by_order[0]["status"] == tuning_orders.NO_STABILIZING and math.isnan(by_order[0]["adversarial_cost"])
    assert by_order[1]["status"] == "ok" and math.isfinite(by_order[1]["adversarial_cost"])


def test_it_draws_the_rows_and_says_it_is_not_a_figure_of_the_paper(rows, drawn):
    assert "NOT A FIGURE OF THE PAPER" in drawn._suptitle.get_text()
    assert [re.match(r"\((\w)\)", ax.get_title()).group(1) for ax in drawn.axes] == ["a", "b"]
    for ax, key in zip(drawn.axes, ("adversarial_cost", "nominal_cost")):
        ys = sorted({float(y) for line in ax.lines for y in line.get_ydata()})
        for controller in ("Algorithm 2", "LQG"):
            ref = next(r for r in rows if r["controller"] == controller)[key]
            assert any(abs(y - ref) <= 1e-12 * ref for y in ys), (controller, ref, ys)
        tuned = [line for line in ax.lines if line.get_label() == "tune, by order"]
        assert len(tuned) == 1 and list(tuned[0].get_xdata()) == [1]
        marks = [t for t in ax.texts if t.get_text() == "×"]
        assert [t.get_position()[0] for t in marks] == [0]  # order 0 marked: no stabilizing controller
        lo, hi = ax.get_ylim()
        assert all(lo <= y <= hi for y in ys)
    legend_texts = [t.get_text() for legend in drawn.legends for t in legend.get_texts()]
    assert any(tuning_orders.NO_STABILIZING in t for t in legend_texts), legend_texts
    assert min(t.get_fontsize() for legend in drawn.legends for t in legend.get_texts()) >= 9


def test_the_claim_is_labelled_as_no_claim_of_the_paper(rows):
    claim = tuning_orders.tuning_orders_claim(rows)
    assert claim.text.startswith("tune-orders (not a figure of the paper)")
    assert "no stabilizing controller at orders [0]" in claim.text


def test_the_default_reproduce_makes_only_the_papers_figures(tmp_path, monkeypatch):
    made = []

    def fake(spec, out, sizes, progress=True):
        made.append(spec.name or spec.number)
        return figures.FigureResult(spec.number, advrob.paper.experiments.Claim(True, "x", grid="quick"),
                                    out / f"{spec.stem}.png", out / f"{spec.stem}.csv", 0.0, spec.name)

    monkeypatch.setattr(figures, "make_figure", fake)
    lines = []
    figures.reproduce(out=tmp_path, echo=lines.append)
    assert made == [1, 2, 3, 4]
    made.clear()
    figures.reproduce(out=tmp_path, extras=["tune-orders"], echo=lines.append)
    assert made == ["tune-orders"] and lines[-1].startswith("Extra tune-orders (not a figure of the paper)")


def test_the_listing_marks_the_extra(tmp_path):
    out = subprocess.run([sys.executable, "-m", "advrob.cli", "reproduce", "--list"], capture_output=True, text=True,
                         timeout=60, cwd=tmp_path)
    assert out.returncode == 0
    lines = out.stdout.splitlines()
    assert [line.split(":")[0] for line in lines[:4]] == [f"figure {n}" for n in (1, 2, 3, 4)]
    assert lines[4].startswith("--extra tune-orders: NOT A FIGURE OF THE PAPER"), lines
    assert not any(p.suffix == ".png" for p in tmp_path.iterdir())
