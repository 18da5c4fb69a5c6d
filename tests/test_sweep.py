"""Sweeps (advrob.sweep): tidy tables, failures as rows, resuming, files, the CLI and Dask.

Every table is checked against an independent path: the direct API calls for each row, the
serial run for the threaded and the Dask runs, the uninterrupted run for a resumed one.
"""

from __future__ import annotations

import dataclasses
import importlib
import json
import math
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import distributed
import numpy as np
import pandas as pd
import pytest

import advrob
from advrob.cli import main
from advrob.errors import InvalidArgumentError, NotConvergedError

sw = importlib.import_module("advrob.sweep")  # the package, whatever advrob re-exports at top level
# The modules whose globals the tests patch: the design point's rows and the grid's size limit.
backends = importlib.import_module("advrob.sweep.backends")
grid_module = importlib.import_module("advrob.sweep.grid")
ROOT = Path(__file__).resolve().parents[1]

# rho = 0 makes the integrator's first state uncontrollable and marginally stable: no design.
SMALL = dict(params={"setting": ["state_feedback"], "rho": [0.0, 0.5, 1.0]}, eps_design=[0.0, 0.05], eps_eval=[0.05, 0.1])


def small(**kw):
    return sw.sweep("integrator", **{**SMALL, "progress": False, **kw})


def assert_same(a: pd.DataFrame, b: pd.DataFrame) -> None:
    # Exact: same floats to the last bit, same dtypes, same order.
    pd.testing.assert_frame_equal(a, b, check_exact=True)


def test_rows_are_the_direct_api_calls_in_grid_order():
    df = small(workers=1)
    assert list(df.columns) == ["setting", "rho", *sw.RESULT_COLUMNS]
    assert list(zip(df.rho, df.eps_design, df.eps_eval)) == [
        (r, e, v) for r in (0.0, 0.5, 1.0) for e in (0.0, 0.05) for v in (0.05, 0.1)
    ]
    for row in df[df.rho > 0].itertuples():
        plant = advrob.examples.integrator("state_feedback", row.rho)
        design = advrob.robust_controller(plant, row.eps_design)
        ac = advrob.adversarial_cost_details(plant, design.controller, row.eps_eval)
        assert row.status == "ok" and row.message == ""
        assert (row.gamma, row.design_power, row.design_evaluations) == (design.gamma, design.power, design.evaluations)
        assert row.nominal_cost == advrob.nominal_cost(plant, design.controller)
        assert (row.adversarial_cost, row.eval_gamma, row.eval_power) == (ac.cost, ac.gamma, ac.power)
    nominal = df[(df.rho == 0.5) & (df.eps_design == 0.0)]
    assert np.all(np.isinf(nominal.gamma)) and np.allclose(nominal.nominal_cost, 7.0, rtol=1e-12)  # LQR, README value
    robust = df[(df.rho == 0.5) & (df.eps_eval == 0.1)]
    assert robust.adversarial_cost.iloc[1] < robust.adversarial_cost.iloc[0]  # the design budget buys robustness


def test_threads_and_chunking_do_not_change_the_table():
    serial = small(workers=1)
    assert_same(small(workers=2, chunk_size=1), serial)
    assert_same(small(workers=2, chunk_size=4), serial)


def test_failures_are_rows_and_the_rest_is_computed(monkeypatch):
    df = small(workers=2)
    failed = df[df.rho == 0.0]
    assert set(failed.status) == {"design_failed"} and len(failed) == 4
    assert failed.message.str.match(r"(NoSolutionError|NotConvergedError): ").all()
    assert failed[["gamma", "nominal_cost", "adversarial_cost"]].isna().all().all()
    assert failed.design_at_boundary.isna().all() and failed.design_evaluations.isna().all()
    assert (df[df.rho > 0].status == "ok").all()

    # A plant that cannot be built (cartpole with no measurement noise) or a user factory's error.
    bad = sw.sweep("cartpole", {"l0": [0.7], "meas_noise_std": [0.0]}, [0.0], [0.1], progress=False)
    assert list(bad.status) == ["plant_failed"] and "meas_noise_std" in bad.message[0]

    def factory(rho):
        if rho < 0:
            raise ValueError("negative coupling")
        return advrob.examples.integrator("state_feedback", rho)

    mixed = sw.sweep(factory, {"rho": [-1.0, 0.5]}, [0.0], [0.1], progress=False, workers=1)
    assert list(mixed.status) == ["plant_failed", "ok"] and mixed.message[0] == "ValueError: negative coupling"

    # An evaluation that fails keeps the design's columns and the other budgets' rows.
    real = backends.study

    def flaky(plant, eps, eps_eval, *, rel_tol):
        point = real(plant, eps, eps_eval, rel_tol=rel_tol)
        costs = [NotConvergedError("simulated", {}) if e == 0.1 else ac for e, ac in zip(point.eps_eval, point.adversarial)]
        return dataclasses.replace(point, adversarial=costs)

    monkeypatch.setattr(backends, "study", flaky)
    ev = sw.sweep("integrator", {"rho": [0.5]}, [0.05], [0.05, 0.1], progress=False, workers=1)
    assert list(ev.status) == ["ok", "evaluation_failed"] and ev.message[1] == "NotConvergedError: simulated"
    assert ev.nominal_cost[0] == ev.nominal_cost[1] and math.isnan(ev.adversarial_cost[1])
    assert ev.gamma[0] == ev.gamma[1]


def test_an_evaluation_that_fails_as_a_whole_keeps_the_design_columns(monkeypatch):
    real = backends.study

    def unevaluable(plant, eps, eps_eval, *, rel_tol):
        point = real(plant, eps, eps_eval, rel_tol=rel_tol)
        return dataclasses.replace(point, nominal_cost=None, adversarial=[], evaluation_error=NotConvergedError("loop", {}))

    monkeypatch.setattr(backends, "study", unevaluable)
    df = sw.sweep("integrator", {"rho": [0.5]}, [0.05], [0.05, 0.1], progress=False, workers=1)
    design = advrob.robust_controller(advrob.examples.integrator("state_feedback", 0.5), 0.05)
    assert list(df.status) == ["evaluation_failed"] * 2 and (df.message == "NotConvergedError: loop").all()
    assert (df.gamma == design.gamma).all() and (df.design_evaluations == design.evaluations).all()
    assert df[["nominal_cost", "adversarial_cost", "eval_gamma"]].isna().all().all()


@pytest.mark.parametrize(
    "plant, params, eps_design, eps_eval, named",
    [
        ("integrater", None, [0.0], [0.1], "plant"),
        ("integrator", {"rh0": [0.5]}, [0.0], [0.1], "params"),
        ("scalar", {"a": [0.9]}, [0.0], [0.1], "params"),  # c missing
        ("cartpole", {"l0": [0.7], "mass": [1.0]}, [0.0], [0.1], "params"),
        ("integrator", {"rho": [0.5], "gamma": [1.0]}, [0.0], [0.1], "params"),
        ("integrator", {"rho": [[0.5, 1.0]]}, [0.0], [0.1], "params"),
        ("integrator", {"rho": [float("nan")]}, [0.0], [0.1], "params"),
        ("integrator", {"rho": []}, [0.0], [0.1], "params"),
        ("integrator", None, [-0.1], [0.1], "eps_design"),
        ("integrator", None, [0.0], [], "eps_eval"),
        ("integrator", None, [0.0], ["a lot"], "eps_eval"),
        (42, None, [0.0], [0.1], "plant"),
    ],
)
def test_malformed_grids_raise_before_computing(plant, params, eps_design, eps_eval, named):
    with pytest.raises(InvalidArgumentError) as err:
        sw.sweep(plant, params, eps_design, eps_eval, progress=False)
    assert err.value.details["argument"] == named


def test_bad_run_options_raise():
    cases = [({"workers": 0}, "workers"), ({"chunk_size": 0}, "chunk_size"), ({"client": object(), "workers": 2}, "workers")]
    for kw, named in cases:
        with pytest.raises(InvalidArgumentError) as err:
            small(**kw)
        assert err.value.details["argument"] == named


def interrupt_after(k: int):
    seen = []

    def on_chunk(rows):
        seen.extend(rows)
        if len(seen) >= k:
            raise KeyboardInterrupt

    return on_chunk


def checkpoint_points(path: Path) -> int:
    return len(path.read_text().splitlines()) - 1


def test_interrupted_sweep_resumes_to_exactly_the_uninterrupted_table(tmp_path, monkeypatch):
    grid = {**SMALL, "eps_design": list(np.linspace(0.0, 0.1, 8)), "progress": False}
    full = sw.sweep("integrator", **grid, workers=1)
    real, calls, finished = sw.point_rows, [], []

    def slow(plant, point, *args):
        # Slow enough that this thread consumes results as they come: then at most one
        # finished but unconsumed and one running point per thread can exceed what was seen.
        calls.append(1)
        time.sleep(0.1)
        rows = real(plant, point, *args)
        finished.append(point.index)
        return rows

    monkeypatch.setattr(backends, "point_rows", slow)
    path = tmp_path / "run.jsonl"
    with pytest.raises(KeyboardInterrupt):
        sw.sweep("integrator", **grid, workers=2, chunk_size=1, checkpoint=path, on_chunk=interrupt_after(5))
    # Stopped after 6 rows (3 points) were seen; every point finished by then is kept, the
    # running ones too (each takes 0.1 s, well within the stop's grace).
    saved = [json.loads(line)["point"] for line in path.read_text().splitlines()[1:]]
    assert sorted(saved) == sorted(finished) and len(saved) >= 3
    time.sleep(0.3)  # a point still running would finish in the background
    assert sorted(finished) == sorted(saved)  # none was: the threads stopped with the sweep
    assert len(calls) <= 3 + 2 * 2  # what had not started was cancelled (24 points in all)
    monkeypatch.setattr(backends, "point_rows", real)
    computed = []
    resumed = sw.sweep("integrator", **grid, workers=2, checkpoint=path, on_chunk=computed.extend)
    assert len(computed) == len(full) - 2 * len(saved)  # only what was missing
    assert_same(resumed, full)
    again = []
    assert_same(sw.sweep("integrator", **grid, checkpoint=path, on_chunk=again.extend), full)  # nothing left to do
    assert again == []


def test_torn_last_line_is_dropped_and_other_sweeps_refused(tmp_path):
    full = small(workers=1)
    path = tmp_path / "run.jsonl"
    with pytest.raises(KeyboardInterrupt):
        small(workers=1, chunk_size=1, checkpoint=path, on_chunk=interrupt_after(4))
    with path.open("a") as fh:
        fh.write('{"point": 5, "rows": [{"rho"')  # a process killed mid-write
    with pytest.warns(sw.CheckpointWarning, match="cut short"):
        assert_same(small(checkpoint=path), full)
    assert all(json.loads(line) for line in path.read_text().splitlines())

    with pytest.raises(InvalidArgumentError, match="different sweep"):
        small(checkpoint=path, eps_eval=[0.05])
    lines = path.read_text().splitlines()
    path.write_text("\n".join([lines[0], "garbage", *lines[1:]]) + "\n")
    with pytest.raises(InvalidArgumentError, match="line 2 is corrupt"):
        small(checkpoint=path)


def full_checkpoint(path: Path) -> list:
    """A finished checkpoint of SMALL at ``path`` (one thread: points in order); its lines."""
    small(workers=1, checkpoint=path)
    return path.read_bytes().splitlines(keepends=True)


def resumed_with_last_line(path: Path, lines: list, last: bytes):
    """SMALL resumed from ``lines`` without point 5 but with ``last`` at the end: the table
    and the rows it computed."""
    path.write_bytes(b"".join(lines[:-1]) + last)
    computed = []
    return small(workers=1, checkpoint=path, on_chunk=computed.extend), computed


def wrong_budget(line: bytes) -> bytes:
    record = json.loads(line)
    record["rows"][0]["eps_eval"] = 0.07  # valid JSON, right shape, another grid's row
    return (json.dumps(record) + "\n").encode()


@pytest.mark.parametrize(
    "last",
    [
        b"[1, 2]\n",  # valid JSON, not a record
        b'{"point": 5}\n',
        b'{"point": 5, "rows": 5}\n',
        b'\xff\xfe{"point": 5}\n',  # not UTF-8
        b'{"point": 5, "rows": []}\n',  # would shorten the table
        b'{"point": 99, "rows": []}\n',
        b'{"point": true, "rows": []}\n',
        "wrong budget",
        "duplicate",
        '{"point": 5, "rows": [{"rho"',  # cut short
    ],
)
def test_invalid_last_checkpoint_line_is_dropped_with_a_warning_and_repaired(tmp_path, last):
    full, path = small(workers=1), tmp_path / "run.jsonl"
    lines = full_checkpoint(path)
    if last == "wrong budget":
        last = wrong_budget(lines[-1])
    elif last == "duplicate":
        last = lines[3]
    elif isinstance(last, str):
        last = last.encode()
    with pytest.warns(sw.CheckpointWarning, match="dropped its last line 7"):
        table, computed = resumed_with_last_line(path, lines, last)
    assert_same(table, full)
    assert [(r["rho"], r["eps_design"]) for r in computed] == [(1.0, 0.05)] * 2  # point 5 only, computed again
    repaired = [json.loads(line) for line in path.read_text().splitlines()]  # all valid now
    assert sorted(r["point"] for r in repaired[1:]) == list(range(6))


def test_a_complete_last_line_without_its_newline_is_kept(tmp_path):
    full, path = small(workers=1), tmp_path / "run.jsonl"
    lines = full_checkpoint(path)
    path.write_bytes(b"".join(lines)[:-1])  # killed between the record and its newline
    computed = []
    assert_same(small(checkpoint=path, on_chunk=computed.extend), full)
    assert computed == [] and path.read_bytes() == b"".join(lines)


def test_invalid_line_before_the_last_is_refused(tmp_path):
    path = tmp_path / "run.jsonl"
    lines = full_checkpoint(path)
    path.write_bytes(b"".join([lines[0], lines[1], b'{"point": 1, "rows": []}\n', *lines[3:]]))
    with pytest.raises(InvalidArgumentError, match=r"line 3 is corrupt \(point 1 has 0 rows"):
        small(checkpoint=path)


def test_torn_header_is_rewritten_and_the_points_after_it_kept(tmp_path):
    full, path = small(workers=1), tmp_path / "run.jsonl"
    path.write_bytes(b'{"advrob_sweep": 2, "finger')  # killed while writing the header
    with pytest.warns(sw.CheckpointWarning, match="line 1 .cut short.; it held no finished point"):
        with pytest.raises(KeyboardInterrupt):
            small(workers=1, chunk_size=1, checkpoint=path, on_chunk=interrupt_after(2))
    header = json.loads(path.read_text().splitlines()[0])
    assert header["fingerprint"] == sw.make_grid("integrator", **SMALL).fingerprint()
    kept = checkpoint_points(path)
    computed = []
    assert_same(small(checkpoint=path, on_chunk=computed.extend), full)  # resumed, not refused
    assert kept >= 1 and len(computed) == len(full) - 2 * kept


def test_a_file_that_is_not_a_checkpoint_is_not_overwritten(tmp_path):
    path = tmp_path / "notes.txt"
    path.write_text("my notes")
    with pytest.raises(InvalidArgumentError, match="is not a sweep checkpoint"):
        small(checkpoint=path)
    assert path.read_text() == "my notes"


SCALE = {"rho": 1.0}


def scaled_integrator(rho):
    """A user factory whose matrices depend on data outside its arguments."""
    return advrob.examples.integrator("state_feedback", rho * SCALE["rho"])


def save_integrator(path: Path, rho: float) -> None:
    p = advrob.examples.integrator("state_feedback", rho)
    np.savez(path, A=p.A, B0=p.B0, B1=p.B1, B2=p.B2, Q=np.eye(2), R=np.eye(1))


def test_resuming_on_changed_plant_data_is_refused(tmp_path, monkeypatch):
    cfg, out = tmp_path / "file.toml", tmp_path / "file.csv"
    cfg.write_text('plant_file = "plant.npz"\n[budgets]\ndesign = [0.0, 0.05, 0.1]\neval = [0.1]\n')
    save_integrator(tmp_path / "plant.npz", 0.5)
    with pytest.raises(KeyboardInterrupt):
        sw.run_study(sw.load_study(cfg, out), workers=1, chunk_size=1, progress=False, on_chunk=interrupt_after(1))
    before = (tmp_path / "plant.npz").read_bytes()
    p = advrob.examples.integrator("state_feedback", 0.5)  # the same matrices, saved differently
    np.savez(tmp_path / "plant.npz", R=np.eye(1, dtype=int), Q=np.eye(2, dtype=int), B2=p.B2, B1=p.B1, B0=p.B0, A=p.A)
    assert (tmp_path / "plant.npz").read_bytes() != before
    study = sw.load_study(cfg, out)
    record = sw.Checkpoint(study.checkpoint, study.grid)  # accepted
    assert record.done
    record.close()
    save_integrator(tmp_path / "plant.npz", 1.0)  # edited
    study = sw.load_study(cfg, out)
    with pytest.raises(InvalidArgumentError, match="other plant data"):
        sw.run_study(study, progress=False)
    fresh = sw.run_study(study, restart=True, progress=False)  # starting over only when asked
    expect = sw.sweep("integrator", {"rho": [1.0]}, [0.0, 0.05, 0.1], [0.1], progress=False)
    assert_same(fresh, expect.drop(columns=["rho"]))

    # A factory's name is the same after an edit; its matrices are not.
    path = tmp_path / "factory.jsonl"
    with pytest.raises(KeyboardInterrupt):
        sw.sweep(scaled_integrator, {"rho": [0.5, 1.0]}, [0.0], [0.1], checkpoint=path, workers=1, chunk_size=1,
                 progress=False, on_chunk=interrupt_after(1))
    monkeypatch.setitem(SCALE, "rho", 2.0)
    with pytest.raises(InvalidArgumentError, match="other plant data"):
        sw.sweep(scaled_integrator, {"rho": [0.5, 1.0]}, [0.0], [0.1], checkpoint=path, progress=False)


def test_plant_digest_hashes_the_matrices_each_parameter_set_gives(monkeypatch):
    grid = sw.make_grid(scaled_integrator, {"rho": [0.5, 1.0]})
    digest = sw.plant_digest(grid)
    assert sw.plant_digest(sw.make_grid(scaled_integrator, {"rho": [0.5, 1.0]}, eps_design=[0.3])) == digest
    monkeypatch.setitem(SCALE, "rho", 2.0)  # rho 0.5 now gives the plant rho 1.0 gave
    assert sw.plant_digest(grid) != digest
    assert sw.plant_digest(sw.make_grid(scaled_integrator, {"rho": [0.25, 0.5]})) == digest


def test_outputs_are_checked_before_the_sweep_runs(tmp_path):
    cfg = tmp_path / "tiny.toml"
    cfg.write_text(TINY)
    (tmp_path / "taken.csv").mkdir()
    (tmp_path / "afile").write_text("")
    for out, problem in [
        ("out.xlsx", "must end in .csv or .parquet"),
        ("taken.csv", "is a directory"),
        ("afile/out.csv", "afile is not a directory"),
    ]:
        computed = []
        with pytest.raises(InvalidArgumentError, match=problem):
            sw.run_study(sw.Study(sw.load_study(cfg).grid, tmp_path / out), progress=False, on_chunk=computed.extend)
        assert computed == []
    assert sorted(p.name for p in tmp_path.iterdir()) == ["afile", "taken.csv", "tiny.toml"]  # no checkpoint


def test_a_run_in_which_every_row_failed_writes_nothing_and_leaves_no_new_directory(tmp_path):
    grid = sw.make_grid("integrator", {"rho": [0.0]}, [0.0, 0.05], [0.1])  # rho = 0: unstabilizable
    study = sw.Study(grid, tmp_path / "new" / "deeper" / "out.csv")
    with pytest.raises(sw.StudyFailedError, match=r"all 2 rows failed; rho = 0.0: \(A, B2\) is not stabilizable"):
        sw.run_study(study, write_failed=False, progress=False)
    assert list(tmp_path.iterdir()) == []
    table = sw.run_study(study, progress=False)  # the default writes the failures' table
    assert list(table.status) == ["design_failed"] * 2
    assert_same(sw.read_table(study.output), table)


ROTATION, _ = np.linalg.qr(np.random.default_rng(7).standard_normal((2, 2)))  # so A is not diagonal


def controlled(eigs, B2):
    """State feedback on A = T diag(eigs) T' with input matrix T B2."""
    A, B2 = ROTATION @ np.diag(eigs) @ ROTATION.T, ROTATION @ np.array(B2)
    return advrob.Plant.state_feedback(A, np.eye(2), np.eye(2), B2, np.eye(2), np.eye(1))


def measured(eigs, C2):
    """State prediction on A = T diag(eigs) T' measured by C2 T', with measurement noise."""
    A, C2 = ROTATION @ np.diag(eigs) @ ROTATION.T, np.array(C2) @ ROTATION.T
    bw, dy = np.hstack([np.eye(2), np.zeros((2, 1))]), np.array([[0.0, 0.0, 1.0]])
    return advrob.Plant.state_prediction(A, bw, bw, C2, dy, dy)


def test_diagnosis_tells_unstabilizable_from_merely_uncontrollable():
    u_misses_stable_mode = controlled([0.5, 1.2], [[0.0], [1.0]])
    u_misses_unstable_mode = controlled([1.2, 0.5], [[0.0], [1.0]])
    y_sees_unstable_mode = measured([0.5, 1.2], [[0.0, 1.0]])
    y_misses_unstable_mode = measured([0.5, 1.2], [[1.0, 0.0]])
    for fine in (u_misses_stable_mode, y_sees_unstable_mode):
        assert sw.diagnose_plant(fine) is None
        advrob.robust_controller(fine, 0.0)  # and a design exists
    for plant, words in [
        (u_misses_unstable_mode, "(A, B2) is not stabilizable: the mode of A at eigenvalue 1.2 "),
        (y_misses_unstable_mode, "(A, C2) is not detectable: the mode of A at eigenvalue 1.2 "),
    ]:
        assert sw.diagnose_plant(plant).startswith(words)
        with pytest.raises(advrob.errors.NoSolutionError):  # and indeed no design exists
            advrob.robust_controller(plant, 0.0)


def test_grids_larger_than_the_limit_are_refused_before_expanding(monkeypatch):
    monkeypatch.setattr(grid_module, "MAX_ROWS", 100, raising=False)
    with pytest.raises(InvalidArgumentError, match="more than 100") as err:
        sw.make_grid("scalar", {"a": range(20), "c": range(20)}, eps_design=[0.0], eps_eval=[0.1])
    assert err.value.details["argument"] == "params"
    sw.make_grid("scalar", {"a": range(10), "c": range(10)}, eps_design=[0.0], eps_eval=[0.1])  # 100 rows: fine


@pytest.mark.parametrize("suffix", [".csv", ".parquet"])
def test_string_parameters_that_look_missing_round_trip(tmp_path, suffix):
    def factory(tag, rho):
        return advrob.examples.integrator("state_feedback", rho)

    tags = ["None", "NA", "null", "", "nan", "N/A"]
    df = sw.sweep(factory, [{"tag": t, "rho": 0.5} for t in tags], [0.0], [0.1], progress=False, workers=1)
    back = sw.read_table(sw.write_table(df, tmp_path / f"t{suffix}"))
    assert list(back.tag) == tags
    assert_same(back, df)


@pytest.mark.parametrize("suffix", [".csv", ".parquet"])
def test_tables_round_trip_exactly(tmp_path, suffix):
    df = small(workers=1)
    output_feedback = sw.sweep("integrator", {"setting": ["output_feedback"], "rho": [0.5]}, [0.0], [1e6], progress=False)
    df = pd.concat([df, output_feedback])
    df = df.reset_index(drop=True)
    assert df.gamma.isin([math.inf]).any() and df.gamma.isna().any() and df.design_at_boundary.isna().any()
    back = sw.read_table(sw.write_table(df, tmp_path / f"t{suffix}"))
    assert_same(back, df)
    with pytest.raises(InvalidArgumentError):
        sw.write_table(df, tmp_path / "t.xlsx")


TINY = """
example = "integrator"
output = "unused.csv"

[params]
setting = ["state_feedback"]
rho = { linspace = [0.5, 1.0, 2] }

[budgets]
design = { linspace = [0.0, 0.1, 3] }
eval = [0.1]
"""


def test_cli_runs_a_config_and_resumes_after_ctrl_c(tmp_path, monkeypatch, capsys):
    cfg = tmp_path / "tiny.toml"
    cfg.write_text(TINY)
    out = tmp_path / "out.parquet"
    params = {"setting": ["state_feedback"], "rho": [0.5, 1.0]}
    expect = sw.sweep("integrator", params, [0.0, 0.05, 0.1], [0.1], progress=False)

    real, calls = sw.point_rows, []

    def interrupted(*args):
        calls.append(1)
        if len(calls) == 4:
            raise KeyboardInterrupt
        return real(*args)

    monkeypatch.setattr(backends, "point_rows", interrupted)
    assert main(["sweep", str(cfg), "--out", str(out), "--workers", "1", "--chunk-size", "1", "--no-progress"]) == 130
    assert "3 finished design points kept" in capsys.readouterr().err and not out.exists()
    monkeypatch.setattr(backends, "point_rows", real)
    monkeypatch.setattr(sys.stderr, "isatty", lambda: True)  # bars are drawn on a terminal only
    assert main(["sweep", str(cfg), "--out", str(out)]) == 0  # with the progress bar, from 3 of 6
    captured = capsys.readouterr()
    assert "6 rows (6 ok)" in captured.out and "6/6" in captured.err
    assert_same(sw.read_table(out), expect)
    assert not Path(str(out) + ".checkpoint.jsonl").exists()

    cfg.write_text(TINY.replace("[budgets]", "[budget]"))
    assert main(["sweep", str(cfg), "--out", str(out)]) == 2
    assert "unknown keys ['budget']" in capsys.readouterr().err


def test_ctrl_c_on_a_threaded_cli_run_keeps_finished_designs(tmp_path):
    # A real SIGINT to a real process running on two threads.
    cfg = tmp_path / "of.toml"
    cfg.write_text(TINY.replace("state_feedback", "output_feedback").replace("[0.0, 0.1, 3]", "[0.0, 0.1, 12]"))
    out = tmp_path / "of.csv"
    ckpt = Path(str(out) + ".checkpoint.jsonl")
    cmd = [sys.executable, "-m", "advrob.cli", "sweep", str(cfg), "--out", str(out)]
    cmd += ["--workers", "2", "--chunk-size", "1", "--no-progress"]
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    deadline = time.monotonic() + 30
    while not (ckpt.exists() and checkpoint_points(ckpt) >= 2) and time.monotonic() < deadline and proc.poll() is None:
        time.sleep(0.02)
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=30)
    assert proc.returncode == 130, err
    saved = checkpoint_points(ckpt)
    assert 2 <= saved < 24 and f"{saved} finished design points kept" in err
    done = subprocess.run(cmd, capture_output=True, text=True, timeout=60)
    assert done.returncode == 0, done.stderr
    params = {"setting": ["output_feedback"], "rho": [0.5, 1.0]}
    expect = sw.sweep("integrator", params, sw.load_study(cfg).grid.eps_design, [0.1], progress=False)
    assert_same(sw.read_table(out), expect)


SLOW_FACTORY = """
import pathlib, threading, time
import advrob

HERE = pathlib.Path(__file__).parent


def make(rho):
    # A design that takes a minute: in the sweep's threads only (the checkpoint's plant digest
    # builds every plant in the main thread first), and only while the flag file exists.
    if rho in (0.35, 0.75) and threading.current_thread() is not threading.main_thread() and (HERE / "slow").exists():
        (HERE / f"started-{rho}").touch()
        time.sleep(60)
    return advrob.examples.integrator("state_feedback", rho)
"""


def test_ctrl_c_returns_within_a_second_keeping_every_finished_point(tmp_path):
    # Two threads, chunks of 8 points; each chunk's 7th point hangs. Points 0-5 and 8-13 are
    # finished, no chunk is: all 12 must be kept, and the hung points must not hold up the exit.
    (tmp_path / "slowplants.py").write_text(SLOW_FACTORY)
    (tmp_path / "slow").touch()
    rhos = [round(0.05 * k, 2) for k in range(1, 17)]
    cfg = tmp_path / "slow.toml"
    cfg.write_text(f'factory = "slowplants:make"\n[params]\nrho = {rhos}\n[budgets]\ndesign = [0.0]\neval = [0.1]\n')
    out = tmp_path / "slow.csv"
    ckpt = Path(str(out) + ".checkpoint.jsonl")
    cmd = [sys.executable, "-m", "advrob.cli", "sweep", str(cfg), "--out", str(out)]
    cmd += ["--workers", "2", "--chunk-size", "8", "--no-progress"]
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        deadline = time.monotonic() + 30
        started = [tmp_path / "started-0.35", tmp_path / "started-0.75"]
        while not all(f.exists() for f in started) and time.monotonic() < deadline and proc.poll() is None:
            time.sleep(0.02)
        while not (ckpt.exists() and checkpoint_points(ckpt) >= 12) and time.monotonic() < deadline:
            time.sleep(0.02)
        proc.send_signal(signal.SIGINT)
        sent = time.monotonic()
        _, err = proc.communicate(timeout=10)
        waited = time.monotonic() - sent
    finally:
        proc.kill()
    assert proc.returncode == 130, err
    assert waited < 1.0 + 1.5, waited  # STOP_GRACE, then exit; not the hung points' minute
    saved = sorted(json.loads(line)["point"] for line in ckpt.read_text().splitlines()[1:])
    assert saved == [*range(6), *range(8, 14)]
    assert err.count("\n") == 1 and f"12 finished design points kept in {ckpt}" in err
    assert "run the same command again" in err
    (tmp_path / "slow").unlink()
    done = subprocess.run(cmd, capture_output=True, text=True, timeout=60)
    assert done.returncode == 0, done.stderr
    assert_same(sw.read_table(out), sw.sweep("integrator", {"rho": rhos}, [0.0], [0.1], progress=False))


def test_example_config_is_the_integrator_study():
    study = sw.load_study(ROOT / "examples" / "sweep_integrator.toml")
    g = study.grid
    assert g.factory == "integrator" and len(g.points()) == 3 * 18 * 11
    assert g.eps_design[3] == 0.03 and g.plants[1] == {"setting": "state_feedback", "rho": 0.2}
    assert g.eps_eval == (0.05, 0.1, 0.2) and study.output == Path("advrob-out/sweep_integrator.csv")


def test_config_with_a_users_plant_file_or_factory(tmp_path):
    p = advrob.examples.integrator("state_feedback", 0.5)
    np.savez(tmp_path / "plant.npz", A=p.A, B0=p.B0, B1=p.B1, B2=p.B2, Q=np.eye(2), R=np.eye(1))
    (tmp_path / "sweep_test_user_plants.py").write_text(
        "import advrob\n\ndef make(coupling):\n    return advrob.examples.integrator('state_feedback', coupling)\n"
    )
    budgets = "[budgets]\ndesign = [0.0, 0.05]\neval = [0.1]\n"
    (tmp_path / "file.toml").write_text('plant_file = "plant.npz"\n' + budgets)
    (tmp_path / "fac.toml").write_text('factory = "sweep_test_user_plants:make"\n[params]\ncoupling = 0.5\n' + budgets)
    expect = sw.sweep("integrator", {"rho": [0.5]}, [0.0, 0.05], [0.1], progress=False)
    results = ["nominal_cost", "adversarial_cost", "gamma", "status"]
    from_file = sw.run_study(sw.load_study(tmp_path / "file.toml", tmp_path / "file.csv"), progress=False)
    assert_same(from_file[results], expect[results])
    from_factory = sw.run_study(sw.load_study(tmp_path / "fac.toml", tmp_path / "fac.csv"), progress=False)
    assert_same(from_factory[results], expect[results])
    assert list(from_factory.coupling) == [0.5, 0.5]
    (tmp_path / "two.toml").write_text('example = "integrator"\nplant_file = "plant.npz"\n')
    with pytest.raises(InvalidArgumentError, match="exactly one of"):
        sw.load_study(tmp_path / "two.toml")


def test_dask_local_cluster_gives_exactly_the_local_table(tmp_path):
    params = {"setting": ["state_feedback", "output_feedback"], "rho": [0.0, 0.5, 1.0]}
    grid = dict(params=params, eps_design=[0.0, 0.05, 0.1], eps_eval=[0.05, 0.1])
    local = sw.sweep("integrator", **grid, progress=False)
    with distributed.LocalCluster(n_workers=2, processes=True, threads_per_worker=1, dashboard_address=None) as cluster:
        with distributed.Client(cluster) as client:
            assert len(set(client.run(os.getpid).values())) == 2
            assert_same(sw.sweep("integrator", **grid, client=client, progress=False), local)
            cfg, out = tmp_path / "tiny.toml", tmp_path / "tiny.csv"
            cfg.write_text(TINY)
            cli = ["sweep", str(cfg), "--out", str(out), "--scheduler", cluster.scheduler_address, "--no-progress"]
            assert main(cli) == 0
            g = sw.load_study(cfg).grid
            assert_same(sw.read_table(out), sw.sweep("integrator", list(g.plants), g.eps_design, g.eps_eval, progress=False))
            path = tmp_path / "dask.jsonl"
            with pytest.raises(KeyboardInterrupt):
                stop = interrupt_after(2)
                sw.sweep("integrator", **grid, client=client, chunk_size=1, checkpoint=path, on_chunk=stop, progress=False)
    assert checkpoint_points(path) == 1  # one point (2 rows) per task: stopped after the first
    assert_same(sw.sweep("integrator", **grid, checkpoint=path, progress=False), local)  # resumed locally
