"""Figure data regenerated in quick mode, the paper's qualitative trends checked on it, and the
CLI end to end (PNG and CSV files).

A verdict is a statement about the grid it was computed on: the tests assert what holds on the
grid they run (the quick grid, or the full grid's Figure 2 envelope, where the output feedback
tradeoff is not monotone) and that quick-grid verdicts are labelled as such."""

from __future__ import annotations

import csv
import dataclasses
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import advrob
import advrob.paper.designs as design_cache
import advrob.paper.experiments as ex
from advrob.cli import _with_default_command, main
from advrob.examples import SETTINGS, cartpole, cartpole_matrices
from advrob.paper import figure1, figure2, figure3, figure4
from advrob.paper.figures import FIGURES, FigureResult, tally

PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"


def _nonincreasing(values, rtol=1e-6):
    v = np.asarray(values, dtype=float)
    return bool(np.all(np.isfinite(v)) and np.all(np.diff(v) <= rtol * np.abs(v[:-1])))


def _widths(rows, by):
    """NC at the largest design budget minus NC at 0, per curve, sorted by `by`."""
    out = {}
    for r in rows:
        out.setdefault(r[by], []).append(r)
    return [(k, max(g, key=lambda r: r["eps_design"])["nominal_cost"] - min(g, key=lambda r: r["eps_design"])["nominal_cost"])
            for k, g in sorted(out.items())]


@pytest.fixture(scope="module")
def fig1():
    return figure1.figure1_data(ex.QUICK, progress=False)


@pytest.fixture(scope="module")
def fig2():
    return figure2.figure2_data(ex.QUICK, progress=False)


@pytest.fixture(scope="module")
def fig3():
    return figure3.figure3_data(ex.QUICK, progress=False)


# ------------------------------------------------------------------------------------------
# Figure data and the paper's trends
# ------------------------------------------------------------------------------------------


def test_figure1_trends(fig1):
    rows = sorted(fig1, key=lambda r: r["c"])
    assert len(rows) == ex.QUICK.scalar_c
    gaps = [r["true_gap"] for r in rows]
    assert _nonincreasing(gaps, 0) and gaps[0] > 100 * gaps[-1]  # poorer observability, larger gap
    for r in rows:
        assert r["lower_valid"] == np.isfinite(r["lower"]) and r["upper_valid"] == np.isfinite(r["upper"])
        if r["lower_valid"]:
            assert r["lower"] <= r["true_gap"] * (1 + 1e-6)
        if r["upper_valid"]:
            assert r["upper"] >= 10 * r["true_gap"]  # inflated by orders of magnitude
    upper = [r["upper"] for r in rows if r["upper_valid"]]
    assert len(upper) >= 2 and _nonincreasing(upper, 0)
    assert sum(r["lower_valid"] for r in rows) >= 3
    claim = figure1.figure1_claim(fig1)
    assert claim.text.startswith("Figure 1: excess filtering cost grows as c decreases: yes")
    # On this grid the lower bound is within a factor 2 of the true gap at 2 of its 5 valid c
    # (ratio 0.023 at c = 0.61): it does not track, and the figure does not support the paper.
    ratios = [r["lower"] / r["true_gap"] for r in rows if r["lower_valid"]]
    assert min(ratios) < figure1.FIG1_TRACK_RATIO <= max(ratios)
    assert "lower bound tracks the true gap (lower/true >= 0.5 wherever it is non-vacuous): no" in claim.text
    assert f"lower/true >= 0.5 at {sum(x >= 0.5 for x in ratios)}/{len(ratios)} of them" in claim.text
    assert "upper bound orders of magnitude above the true gap (upper/true >= 100 wherever its condition holds): yes" in claim.text
    assert not claim.holds


def _fig1_rows(lower_over_true, upper_over_true=1e5):
    """A Figure 1 table with a decreasing true gap and both bounds at the given ratios to it."""
    cs = np.geomspace(0.5, 2.0, len(lower_over_true))
    gaps = 1.0 / cs**3
    return [{"c": c, "true_gap": g, "lower": k * g, "lower_valid": True, "upper": upper_over_true * g, "upper_valid": True}
            for c, g, k in zip(cs, gaps, lower_over_true)]


def test_figure1_claim_tracking_is_a_ratio_not_monotonicity():
    close = figure1.figure1_claim(_fig1_rows([0.6, 0.7, 0.8, 0.9]))
    assert close.holds and "lower bound tracks the true gap (lower/true >= 0.5 wherever it is non-vacuous): yes" in close.text
    # Monotone in c like the true gap, but a thousand times below it: grows, does not track.
    far = figure1.figure1_claim(_fig1_rows([1e-3] * 4))
    assert "lower bound grows as c decreases: yes" in far.text
    assert "tracks the true gap (lower/true >= 0.5 wherever it is non-vacuous): no" in far.text and not far.holds
    assert "smallest lower/true 0.001" in far.text
    # An upper bound only 3 times the true gap is not orders of magnitude above it.
    near = figure1.figure1_claim(_fig1_rows([0.6, 0.7, 0.8, 0.9], upper_over_true=3.0))
    assert not near.holds and "(upper/true >= 100 wherever its condition holds): no" in near.text


def test_figure2_tradeoffs_widen_on_the_quick_grid(fig2):
    # True of the quick grid's envelope (rho = 0.15, 0.43, 0.72, 1), not of the full grid's
    # (test_figure2_full_envelope_output_feedback_is_not_monotone); hence the label.
    for setting in SETTINGS:
        for panel in ("curve", "envelope"):
            rows = [r for r in fig2 if r["setting"] == setting and r["panel"] == panel]
            assert all(r["status"] == "ok" for r in rows), setting
            widths = _widths(rows, "rho")
            assert [w for _, w in widths] == sorted((w for _, w in widths), reverse=True), (setting, panel, widths)
            assert widths[0][1] > 2 * widths[-1][1]
    claim = ex.on_grid(figure2.figure2_claim(fig2), ex.QUICK)
    assert claim.holds and claim.grid == "quick" and not claim.is_paper_verdict
    assert claim.text.startswith("Figure 2 [quick grid: a check of this grid's data, not the paper's verdict")


def test_figure2_full_envelope_output_feedback_is_not_monotone():
    # The full grid's 18 envelope values of rho (the curves cut to one rho, two designs, which
    # the envelope's verdict does not read): output feedback's width has its minimum at 0.95.
    sizes = dataclasses.replace(ex.FULL, curve_rhos=(1.0,), designs_per_curve=2)
    rows = figure2.figure2_data(sizes, progress=False)
    env = [r for r in rows if r["panel"] == "envelope" and r["setting"] == "output_feedback"]
    widths = dict(_widths(env, "rho"))
    assert len(widths) == ex.FULL.envelope_rhos
    at = min(widths, key=widths.get)
    assert at == pytest.approx(0.95) and widths[at] == pytest.approx(0.7723, abs=5e-5) and widths[at] < widths[1.0]
    claim = figure2.figure2_claim(rows)
    assert not claim.holds
    assert "output feedback: no" in claim.text and "(not monotone: minimum 0.7723 at rho = 0.95)" in claim.text
    assert "state feedback: yes" in claim.text and "state prediction: yes" in claim.text
    # A copy of FULL with fields changed is not FULL: its verdict is labelled.
    assert ex.on_grid(claim, sizes).grid == "custom" and "[custom grid:" in ex.on_grid(claim, sizes).text


def test_figure2_curves_trade_nominal_for_adversarial_cost(fig2):
    curves = [r for r in fig2 if r["panel"] == "curve"]
    for setting in SETTINGS:
        for rho in ex.QUICK.curve_rhos:
            g = sorted((r for r in curves if r["setting"] == setting and r["rho"] == rho), key=lambda r: r["eps_design"])
            assert len(g) == ex.QUICK.designs_per_curve
            assert _nonincreasing([-r["nominal_cost"] for r in g]) and _nonincreasing([r["adversarial_cost"] for r in g])
            assert all(r["adversarial_cost"] >= r["nominal_cost"] for r in g)


def test_figure2_endpoints_are_the_nominal_and_robust_designs(fig2):
    rho = 0.5
    for setting in SETTINGS:
        plant = advrob.examples.integrator(setting, rho)
        nominal = {"state_feedback": advrob.lqr, "state_prediction": advrob.kalman_predictor}.get(setting, advrob.lqg)(plant)
        robust = advrob.robust_controller(plant, figure2.FIG2_EPS).controller
        mine = [r for r in fig2 if r["setting"] == setting and r["rho"] == rho and r["panel"] == "curve"]
        g = sorted(mine, key=lambda r: r["eps_design"])
        assert g[0]["nominal_cost"] == pytest.approx(advrob.nominal_cost(plant, nominal), rel=1e-9)
        assert g[-1]["adversarial_cost"] == pytest.approx(advrob.adversarial_cost(plant, robust, figure2.FIG2_EPS), rel=1e-9)
    sf = [r for r in fig2 if r["setting"] == "state_feedback" and r["rho"] == 0.5 and r["eps_design"] == 0.0]
    assert sf[0]["nominal_cost"] == pytest.approx(7.0, rel=1e-6)  # the theory page's reference value
    assert sf[0]["adversarial_cost"] == pytest.approx(13.194689, rel=1e-6)


def test_figure3_tradeoff_widens_as_fixation_point_decreases(fig3):
    assert all(r["status"] == "ok" for r in fig3)
    widths = _widths(fig3, "l0")
    assert [w for _, w in widths] == sorted((w for _, w in widths), reverse=True), widths
    assert ex.curves_monotone(fig3, "l0") and figure3.figure3_claim(fig3).holds


def _designs_computed(monkeypatch):
    """The design budgets the figures hand to the study engine, recorded as they are handed."""
    calls = []
    real = design_cache._study_jobs

    def counting(plants, eps, eps_eval, **kw):
        calls.extend(eps)
        return real(plants, eps, eps_eval, **kw)

    # Patched where DesignCache looks it up.
    monkeypatch.setattr(design_cache, "_study_jobs", counting)
    return calls


def test_each_design_is_computed_once(monkeypatch):
    calls = _designs_computed(monkeypatch)
    sizes = ex.GridSizes(2, 3, 3, (0.15, 1.0), (0.9,))
    rows = figure2.figure2_data(sizes, progress=False)
    # curves: 3 settings x 2 rho x 3 budgets; envelope rho = 0.15, 0.575, 1.0 x {0, 0.1}, of
    # which rho = 0.15 and 1.0 with both budgets are curve points already.
    assert len(calls) == 3 * (2 * 3 + 2)
    assert len(rows) == 3 * (2 * 3 + 3 * 2)


def test_curves_of_several_budgets_share_their_designs(monkeypatch):
    """A design on two curves (eps = 0 and eps = 0.1 lie on the curves of 0.1 and 0.2) is
    computed once and evaluated at both budgets, with the one-at-a-time functions' numbers."""
    calls = _designs_computed(monkeypatch)
    plant = advrob.examples.integrator("output_feedback", 0.5)
    rows = ex.tradeoff_data(plant, (0.1, 0.2), designs=3, progress=False)
    assert sorted(calls) == [0.0, 0.05, 0.1, 0.2]
    assert [(r["eps_eval"], r["eps_design"]) for r in rows] == [(0.1, 0.0), (0.1, 0.05), (0.1, 0.1), (0.2, 0.0), (0.2, 0.1), (0.2, 0.2)]
    for r in rows:
        design = advrob.robust_controller(plant, r["eps_design"])
        assert r["status"] == "ok" and r["gamma"] == design.gamma
        assert r["nominal_cost"] == advrob.nominal_cost(plant, design.controller)
        assert r["adversarial_cost"] == advrob.adversarial_cost(plant, design.controller, r["eps_eval"])


# ------------------------------------------------------------------------------------------
# Examples
# ------------------------------------------------------------------------------------------


def _cartpole_accel(state, force, M=1.0, m=0.1, l=1.0, g=10.0, d_h=0.2, d_t=0.2):
    """The paper's nonlinear cart-pole, solved for (h'', theta'') (gravity magnitude g > 0)."""
    _, hd, th, thd = state
    mass = np.array([[M + m, m * l * np.cos(th)], [np.cos(th), l]])
    rhs = np.array([force - (M + m) * d_h * hd - m * l * d_t * thd * np.cos(th) + m * l * thd**2 * np.sin(th),
                    -d_h * hd * np.cos(th) - l * d_t * thd + g * np.sin(th)])
    return np.linalg.solve(mass, rhs)


def test_cartpole_is_the_euler_discretized_linearization():
    dt, h = 0.04, 1e-6
    f = lambda x, u: np.array([x[1], *_cartpole_accel(x, u)[:1], x[3], *_cartpole_accel(x, u)[1:]])  # noqa: E731
    Ac = np.column_stack([(f(h * e, 0.0) - f(-h * e, 0.0)) / (2 * h) for e in np.eye(4)])
    Bc = (f(np.zeros(4), h) - f(np.zeros(4), -h)) / (2 * h)
    A, B = cartpole_matrices()
    assert np.allclose(A, np.eye(4) + dt * Ac, atol=1e-8) and np.allclose(B[:, 0], dt * Bc, atol=1e-8)
    assert spectral_radius(A) > 1  # upright: unstable
    p = cartpole(0.8, meas_noise_std=0.3)
    assert np.allclose(p.C2, [[1, 0, 0.8, 0]]) and np.allclose(p.D20, [[0, 0.3]]) and np.allclose(p.B1, B)
    full = cartpole(0.8, adversary="all")
    assert np.allclose(full.B1, np.hstack([np.eye(4), np.zeros((4, 1))])) and np.allclose(full.D21, [[0, 0, 0, 0, 1]])
    with pytest.raises(advrob.InvalidArgumentError):
        cartpole(0.8, adversary="measurement")


def spectral_radius(M):
    return float(max(abs(np.linalg.eigvals(M))))


def test_scalar_example():
    p = advrob.examples.scalar(0.9, 0.5)
    assert p.kind == "state_prediction"
    assert np.allclose(p.B0, [[1, 0]]) and np.allclose(p.B1, [[1, 0]]) and np.allclose(p.D21, [[0, 1]]) and p.C2[0, 0] == 0.5


# ------------------------------------------------------------------------------------------
# The command line
# ------------------------------------------------------------------------------------------


def _read_csv(path):
    with open(path, newline="") as fh:
        return list(csv.DictReader(fh))


def _assert_png(path):
    data = path.read_bytes()
    assert data[:8] == PNG_SIGNATURE
    image = __import__("matplotlib.image", fromlist=["imread"]).imread(str(path))
    assert image.ndim == 3 and image.shape[0] > 300 and image.shape[1] > 300
    assert float(image[..., :3].std()) > 0.01  # not blank


# quick_run: `advrob reproduce --quick` once for the session (conftest.py).


def test_cli_reproduce_quick_writes_pngs_and_csvs(quick_run):
    tmp_path, out = quick_run
    for n, stem in [(1, "figure1_scalar_bounds"), (2, "figure2_integrator_tradeoffs"), (3, "figure3_cartpole_tradeoffs")]:
        _assert_png(tmp_path / f"{stem}.png")
        rows = _read_csv(tmp_path / f"{stem}.csv")
        assert rows and all(float(r["nominal_cost" if n > 1 else "true_gap"]) > 0 for r in rows)
        assert f"Figure {n} [quick grid]: check " in out
    summary = (tmp_path / "summary.txt").read_text().splitlines()
    assert len(summary) == len(FIGURES) == 4
    fig3_rows = _read_csv(tmp_path / "figure3_cartpole_tradeoffs.csv")
    assert len(fig3_rows) == len(ex.QUICK.fixation_points) * ex.QUICK.designs_per_curve


def test_cli_reproduce_quick_labels_every_verdict(quick_run):
    _, out = quick_run
    summary = (quick_run[0] / "summary.txt").read_text().splitlines()
    label = ex.grid_label("quick")
    assert label.startswith("[quick grid: a check of this grid's data, not the paper's verdict")
    for n, line in enumerate(summary, start=1):
        assert line.startswith(f"Figure {n}") and label in line
        assert label not in out  # the long label is in summary.txt, not on the terminal
    # What holds on the quick grid: Figures 2 and 3 trend as claimed; Figure 1's lower bound
    # does not track; Figure 4's gap cannot grow over a single fixation point.
    verdicts = {n: line for n, line in enumerate(summary, start=1)}
    assert ": no (" in verdicts[1].split("lower bound tracks the true gap")[1]
    assert "state feedback: yes" in verdicts[2] and "output feedback: yes" in verdicts[2]
    assert "gap nom - adv grows as l0 decreases: not checked (1 fixation point), so no" in verdicts[4]


SHORT = 120  # characters: a terminal line


def test_cli_reproduce_prints_short_lines_and_writes_the_details(quick_run):
    out_dir, out = quick_run
    lines = out.splitlines()
    assert len(lines) == len(FIGURES) + 2  # one per figure, the tally, where the details are
    assert all(len(line.replace(str(out_dir), "DIR")) <= SHORT for line in lines), [len(x) for x in lines]
    summary = (out_dir / "summary.txt").read_text().splitlines()
    held = 0
    for n, (short, detail) in enumerate(zip(lines, summary), start=1):
        verdict = re.fullmatch(rf"Figure {n} \[quick grid\]: check (holds|does not hold); (\S+\.png) and \.csv \(\d+\.\d s\)", short)
        assert verdict, short
        held += verdict[1] == "holds"
        png = out_dir / verdict[2]
        assert png.is_file() and png.with_suffix(".csv").is_file()
        # The details are the claim's full text: every sub-claim's yes/no with its numbers.
        assert detail.startswith(f"Figure {n}") and ex.grid_label("quick") in detail, detail
        assert re.search(r": (yes|no)\b.*\d", detail), detail
        assert detail.endswith(f"[{verdict[2]}, {short.rsplit('(', 1)[1][:-1]}]")
    assert lines[-2].startswith(f"{held}/{len(FIGURES)} figures' checks hold on the quick grid")
    assert lines[-1].startswith(f"files and details (summary.txt) in {out_dir}/ (")


def _result(n, holds, grid):
    claim = dataclasses.replace(ex.Claim(holds, f"Figure {n}: x"), grid=grid)
    return FigureResult(n, claim, Path("x.png"), Path("x.csv"), 0.0)


def test_tally_says_whether_it_is_the_papers_verdict():
    full = [_result(1, True, "full"), _result(2, False, "full")]
    assert tally(full) == "1/2 figures support the paper's claim"
    quick = [_result(1, True, "quick"), _result(2, True, "quick")]
    line = tally(quick)
    assert line.startswith("2/2 figures' checks hold on the quick grid; not a verdict on the paper's claims")
    assert "support the paper" not in line
    assert "support the paper" not in tally([_result(1, True, "full"), _result(2, True, "custom")])


def test_figure4_quick_simulation_and_designs(quick_run):
    tmp_path, out = quick_run
    _assert_png(tmp_path / "figure4_cartpole_simulation.png")
    rows = _read_csv(tmp_path / "figure4_cartpole_simulation.csv")
    (l0,) = ex.QUICK.sim_fixation_points
    designs = {r["controller"]: r for r in rows if r["panel"] == "design"}
    assert sorted(designs) == ["adv", "mixed", "nom"]
    plant = cartpole(l0, adversary="all")
    lqg = advrob.lqg(plant)
    assert float(designs["nom"]["nominal_cost"]) == pytest.approx(advrob.nominal_cost(plant, lqg), rel=1e-12)
    assert float(designs["nom"]["hinf_norm"]) == pytest.approx(advrob.hinf_norm(plant, lqg), rel=1e-9)
    mixed = designs["mixed"]
    # The paper's bound 20 is far below what any controller achieves on this discrete plant.
    assert float(mixed["hinf_optimum"]) > figure4.FIG4_HINF_BOUND
    assert float(mixed["hinf_optimum"]) <= float(mixed["hinf_norm"]) <= float(mixed["hinf_bound"]) * (1 + 1e-4)
    assert float(designs["adv"]["hinf_norm"]) >= float(mixed["hinf_optimum"]) * (1 - 1e-6)
    for name in figure4.FIG4_CONTROLLERS:
        finals = [float(r["final_running_average"]) for r in rows if r["panel"] == "final" and r["controller"] == name]
        assert len(finals) == ex.QUICK.sim_seeds and all(np.isfinite(finals) & (np.array(finals) > 0))
        series = [r for r in rows if r["panel"] == "running_average" and r["controller"] == name]
        last = max(series, key=lambda r: float(r["time"]))
        assert float(last["time"]) == pytest.approx(ex.QUICK.sim_seconds - 0.04)
        assert float(last["mean"]) == pytest.approx(np.mean(finals), rel=1e-12)
        assert float(last["min"]) <= min(finals) * (1 + 1e-12) and float(last["max"]) >= max(finals) * (1 - 1e-12)
    line = next(x for x in (tmp_path / "summary.txt").read_text().splitlines() if x.startswith("Figure 4"))
    assert f"l0 = {l0:g}: adv beats nom: " in line and "mixed H2/H-inf bound 20 infeasible" in line
    nom, adv, mix = ([float(r["final_running_average"]) for r in rows if r["panel"] == "final" and r["controller"] == n]
                     for n in figure4.FIG4_CONTROLLERS)
    ratio = np.mean(adv) / np.mean(mix)
    like = 1 / (1 + figure4.FIG4_LIKE_MIXED_RTOL) <= ratio <= 1 + figure4.FIG4_LIKE_MIXED_RTOL
    assert f"adv like mixed: {'yes' if like else 'no'} (adv/mixed {ratio:.3f})" in line
    assert line.startswith("Figure 4 (nonlinear cart-pole, eps = 0.015) [quick grid:")


def test_reproduce_is_the_default_command():
    assert _with_default_command([]) == ["reproduce"]
    assert _with_default_command(["--quick", "--out", "x"]) == ["reproduce", "--quick", "--out", "x"]
    assert _with_default_command(["demo"]) == ["demo"]
    assert _with_default_command(["--help"]) == ["--help"]


def test_cli_tradeoff_on_a_user_plant(tmp_path, capsys):
    A = np.array([[1.0, 0.5], [0.0, 1.0]])
    path = tmp_path / "plant.npz"
    np.savez(path, A=A, B0=np.eye(2), B1=np.eye(2), B2=[[0.0], [1.0]], Q=np.eye(2), R=[[1.0]])
    out = tmp_path / "out"
    assert main(["tradeoff", str(path), "--eps-eval", "0.05", "0.1", "--designs", "3", "--out", str(out), "--no-progress"]) == 0
    assert "tradeoff:" in capsys.readouterr().out
    _assert_png(out / "tradeoff.png")
    rows = _read_csv(out / "tradeoff.csv")
    assert len(rows) == 6
    nominal = [r for r in rows if float(r["eps_design"]) == 0.0 and float(r["eps_eval"]) == 0.1][0]
    assert float(nominal["nominal_cost"]) == pytest.approx(7.0, rel=1e-6)
    assert float(nominal["adversarial_cost"]) == pytest.approx(13.194689, rel=1e-6)


def test_load_plant_forms(tmp_path):
    full = advrob.examples.integrator("output_feedback", 0.5)
    np.savez(tmp_path / "full.npz", **full.matrices())
    assert ex.load_plant(str(tmp_path / "full.npz")).kind == "output_feedback"
    sp = advrob.examples.integrator("state_prediction", 0.5)
    np.savez(tmp_path / "sp.npz", **{k: getattr(sp, k) for k in ("A", "B0", "B1", "C2", "D20", "D21")})
    assert ex.load_plant(str(tmp_path / "sp.npz")).kind == "state_prediction"
    np.savez(tmp_path / "bad.npz", A=np.eye(2))
    with pytest.raises(advrob.InvalidArgumentError, match="match no plant form"):
        ex.load_plant(str(tmp_path / "bad.npz"))


def test_demo_still_works(capsys):
    assert main(["demo"]) == 0
    assert "verified solution" in capsys.readouterr().out


def test_import_advrob_needs_no_plotting_stack():
    code = "import sys, advrob, advrob.paper.bounds, advrob.paper.experiments, advrob.paper.figures; print('matplotlib' in sys.modules, 'tqdm' in sys.modules)"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert out.split() == ["False", "False"]
    with pytest.raises(ImportError, match=r"advrob\[figures\]"):
        ex.require("a_module_that_is_not_installed")


def _fig4_rows(finals, bound=1300.0, optimum=1000.0):
    """A Figure 4 table holding only what the claim reads: final rows and the mixed design row."""
    rows = [{"panel": "design", "l0": l0, "controller": "mixed", "hinf_bound": bound, "hinf_bound_requested": 20.0,
             "hinf_optimum": optimum, "hinf_norm": bound * 0.95} for l0 in finals]
    for l0, by_name in finals.items():
        for name, values in by_name.items():
            rows += [{"panel": "final", "l0": l0, "controller": name, "seed": s, "final_running_average": v}
                     for s, v in enumerate(values)]
    return rows


GOOD_FIG4 = {0.85: {"nom": [3.0, 4.0], "adv": [1.0, 1.2], "mixed": [1.0, 1.1]},   # adv/mixed 1.048
             0.95: {"nom": [2.0, 2.5], "adv": [1.0, 1.1], "mixed": [1.0, 1.0]}}   # adv/mixed 1.050


def test_figure4_claim_holds_only_when_all_three_sub_claims_do():
    claim = figure4.figure4_claim(_fig4_rows(GOOD_FIG4))
    assert claim.holds and "l0 = 0.85: adv beats nom: yes" in claim.text and "adv < nom in 2/2 seeds" in claim.text
    assert "adv like mixed: yes (adv/mixed 1.048)" in claim.text and "gap nom - adv grows as l0 decreases: yes" in claim.text
    assert "bound 20 infeasible (below the H-infinity optimum" in claim.text
    # Beats nom at both l0 and the gap grows, but 50% above mixed at l0 = 0.85: not "like".
    unlike = {**GOOD_FIG4, 0.85: {"nom": [3.0, 4.0], "adv": [1.5, 1.65], "mixed": [1.0, 1.1]}}
    claim = figure4.figure4_claim(_fig4_rows(unlike))
    assert not claim.holds and "adv like mixed: no (adv/mixed 1.500)" in claim.text
    assert "adv performs like mixed (adv/mixed within 10%) at every l0: no" in claim.text
    # "Like" is both ways: half of mixed's cost is not like it either.
    better = {**GOOD_FIG4, 0.85: {"nom": [3.0, 4.0], "adv": [0.5, 0.55], "mixed": [1.0, 1.1]}}
    assert not figure4.figure4_claim(_fig4_rows(better)).holds
    # Beats nom and like mixed everywhere, but the gap shrinks as l0 decreases.
    shrinks = {**GOOD_FIG4, 0.85: {"nom": [1.2, 1.3], "adv": [1.0, 1.2], "mixed": [1.0, 1.1]}}
    claim = figure4.figure4_claim(_fig4_rows(shrinks))
    assert not claim.holds and "gap nom - adv grows as l0 decreases: no" in claim.text
    # One fixation point: the gap's growth is not checked, so the claim is not supported.
    claim = figure4.figure4_claim(_fig4_rows({0.95: GOOD_FIG4[0.95]}))
    assert not claim.holds and "grows as l0 decreases: not checked (1 fixation point), so no" in claim.text


def test_figure4_claim_says_no_when_adv_does_not_beat_nom():
    bad = {**GOOD_FIG4, 0.95: {"nom": [1.0, 1.1], "adv": [1.5, 0.9], "mixed": [1.0, 1.0]}}
    claim = figure4.figure4_claim(_fig4_rows(bad))
    assert not claim.holds and "l0 = 0.95: adv beats nom: no" in claim.text and "adv < nom in 1/2 seeds" in claim.text
    # A run whose pole fell (NaN) counts as infinite cost: an infinite gap at the smaller l0 grows.
    nom_fell = {0.85: {"nom": [float("nan"), 1.0], "adv": [0.5, 0.5], "mixed": [0.5, 0.5]},
                0.95: {"nom": [1.0, 1.0], "adv": [0.5, 0.5], "mixed": [0.5, 0.5]}}
    assert figure4.figure4_claim(_fig4_rows(nom_fell)).holds
    adv_fell = {**nom_fell, 0.95: {"nom": [1.0, 1.0], "adv": [float("nan"), 0.5], "mixed": [0.5, 0.5]}}
    claim = figure4.figure4_claim(_fig4_rows(adv_fell))
    assert not claim.holds and "adv < nom in 1/2 seeds" in claim.text
