"""python-control interop: Plant, GeneralizedPlant and Controller to and from ``control.StateSpace``.

The independent references are python-control's own routines (``dlqr``, ``interconnect``,
``feedback``, ``norm``) and numpy block assembly; advrob's routines are only the subject.
"""

from __future__ import annotations

import sys as _sys

import numpy as np
import pytest

import advrob


@pytest.fixture(scope="module")
def control():
    return pytest.importorskip("control", reason="python-control is the optional `control` extra")


def _random_output_feedback(rng, nx=3, nw=2, nd=2, nu=2, ny=2) -> advrob.Plant:
    """A random output-feedback plant with z = [Q^1/2 x; R^1/2 u] and y noisy in every channel."""
    A = rng.standard_normal((nx, nx))
    A *= 1.1 / max(abs(np.linalg.eigvals(A)))
    C1 = np.vstack([rng.standard_normal((nx, nx)), np.zeros((nu, nx))])
    D12 = np.vstack([np.zeros((nx, nu)), np.eye(nu)])
    return advrob.Plant(
        A=A, B0=np.hstack([rng.standard_normal((nx, nw)), np.zeros((nx, ny))]), B1=rng.standard_normal((nx, nd)),
        B2=rng.standard_normal((nx, nu)), C1=C1, D12=D12, C2=rng.standard_normal((ny, nx)),
        D20=np.hstack([np.zeros((ny, nw)), 0.3 * np.eye(ny)]), D21=rng.standard_normal((ny, nd)),
    )


def _plants(rng):
    ex = advrob.examples
    return [ex.integrator(kind, rho) for kind in advrob.plant.KINDS for rho in (0.15, 1.0)] + [_random_output_feedback(rng)]


def _labels(prefix, n):
    return [f"{prefix}[{i}]" for i in range(n)]


def _assert_same_plant(p, q):
    assert q.kind == p.kind
    for name, m in p.matrices().items():
        assert np.array_equal(q.matrices()[name], m), name


# --- Plant <-> StateSpace ------------------------------------------------------------------


def test_plant_to_statespace_has_the_block_matrices_labels_and_dt(control, rng):
    for p in _plants(rng):
        m = p.matrices()
        sys = p.to_statespace(dt=0.05)
        assert isinstance(sys, control.StateSpace) and sys.dt == 0.05 and sys.isdtime(strict=True)
        assert np.array_equal(sys.A, m["A"])
        assert np.array_equal(sys.B, np.concatenate([m["B0"], m["B1"], m["B2"]], axis=1))
        assert np.array_equal(sys.C, np.concatenate([m["C1"], m["C2"]], axis=0))
        D = np.zeros((p.nz + p.ny, p.nw + p.nd + p.nu))
        D[: p.nz, p.nw + p.nd :] = m["D12"]
        D[p.nz :, : p.nw] = m["D20"]
        D[p.nz :, p.nw : p.nw + p.nd] = m["D21"]
        assert np.array_equal(sys.D, D)
        assert sys.input_labels == _labels("w", p.nw) + _labels("d", p.nd) + _labels("u", p.nu)
        assert sys.output_labels == _labels("z", p.nz) + _labels("y", p.ny)
        assert sys.state_labels == _labels("x", p.nx)
        assert p.to_statespace().dt is True


def test_plant_round_trip_by_name_and_by_index(control, rng):
    for p in _plants(rng):
        sys = p.to_statespace()
        by_name = advrob.Plant.from_statespace(sys, w="w", d="d", u="u", z="z", y="y", kind=p.kind)
        _assert_same_plant(p, by_name)
        nw, nd, nu, nz = p.nw, p.nd, p.nu, p.nz
        by_index = advrob.Plant.from_statespace(
            sys, w=list(range(nw)), d=slice(nw, nw + nd), u=range(nw + nd, nw + nd + nu),
            z=np.arange(nz), y=slice(nz, None), kind=p.kind,
        )
        _assert_same_plant(p, by_index)
        # Without `kind`, the kind is inferred as Plant(...) infers it.
        inferred = advrob.Plant.from_statespace(sys, w="w", d="d", u="u", z="z", y="y")
        assert inferred.kind == advrob.Plant(**p.matrices()).kind


def test_partition_of_a_permuted_named_system(control, rng):
    # The plant's signals in a scrambled order under names of the user's: the partition by
    # name (labels, base names, python-control's slices) must undo the permutation.
    p = _random_output_feedback(rng)
    full = p.to_statespace()
    in_perm, out_perm = rng.permutation(full.ninputs), rng.permutation(full.noutputs)
    rename = {"w": "noise", "d": "attack", "u": "act", "z": "perf", "y": "meas"}

    def renamed(label):
        base, _, rest = label.partition("[")
        return f"{rename[base]}[{rest}"

    sys = control.ss(
        full.A, full.B[:, in_perm], full.C[out_perm], full.D[np.ix_(out_perm, in_perm)], True,
        inputs=[renamed(full.input_labels[i]) for i in in_perm], outputs=[renamed(full.output_labels[i]) for i in out_perm],
    )
    q = advrob.Plant.from_statespace(sys, w="noise", d="attack", u=["act[0]", "act[1]"], z="perf", y="meas[0:2]")
    _assert_same_plant(p, q)
    # By index: the positions of each original signal in the permuted system.
    where = {int(j): i for i, j in enumerate(in_perm)}
    out_where = {int(j): i for i, j in enumerate(out_perm)}
    r = advrob.Plant.from_statespace(
        sys, w=[where[j] for j in range(p.nw)], d=[where[p.nw + j] for j in range(p.nd)],
        u=[where[p.nw + p.nd + j] for j in range(p.nu)], z=[out_where[j] for j in range(p.nz)],
        y=[out_where[p.nz + j] for j in range(p.ny)],
    )
    _assert_same_plant(p, r)
    # A different order within a group is a different (permuted) plant, not the same one.
    s = advrob.Plant.from_statespace(sys, w="noise", d="attack", u=["act[1]", "act[0]"], z="perf", y="meas")
    assert np.array_equal(s.B2, p.B2[:, ::-1]) and np.array_equal(s.D12, p.D12[:, ::-1])


def test_nominal_cost_of_a_plant_from_a_statespace_equals_the_direct_one(control, rng):
    # A c2d'd continuous model in python-control, with named signals, against the same
    # matrices handed to Plant(...) by hand.
    Ac = np.array([[0.0, 1.0], [2.0, -0.5]])
    Bc = np.array([[0.0, 0.0, 0.0, 0.0], [1.0, 0.0, 0.2, 1.0]])  # noise, sensor noise, attack, force
    cont = control.ss(Ac, Bc, np.eye(2), np.zeros((2, 4)))
    disc = control.c2d(cont, 0.1)
    Ad, Bd = disc.A, disc.B
    C = np.array([[1.0, 0.0], [0.0, 1.0], [0.0, 0.0], [1.0, 0.0]])
    D = np.zeros((4, 4))
    D[2, 3] = 0.5  # z[2] = 0.5 force
    D[3, 1] = 0.1  # the position sensor's noise is the second noise input
    sys = control.ss(Ad, Bd, C, D, 0.1, inputs=["n0", "n1", "attack", "force"], outputs=["q", "v", "f", "pos"])
    p = advrob.Plant.from_statespace(sys, w=["n0", "n1"], d="attack", u="force", z=["q", "v", "f"], y="pos")
    direct = advrob.Plant(
        A=Ad, B0=Bd[:, :2], B1=Bd[:, 2:3], B2=Bd[:, 3:], C1=C[:3], D12=[[0.0], [0.0], [0.5]],
        C2=C[3:], D20=[[0.0, 0.1]], D21=[[0.0]],
    )
    _assert_same_plant(direct, p)
    for K in (advrob.lqg(direct), advrob.robust_controller(direct, 0.05).controller):
        assert advrob.nominal_cost(p, K) == advrob.nominal_cost(direct, K)


# --- errors -------------------------------------------------------------------------------


@pytest.fixture
def of_sys(control):
    return advrob.examples.integrator("output_feedback", rho=0.5).to_statespace()


def _from(sys, **given):
    groups = dict(w="w", d="d", u="u", z="z", y="y")
    groups.update(given)
    return advrob.Plant.from_statespace(sys, **groups)


@pytest.mark.parametrize("dt, phrase", [(0, "continuous time"), (None, "unspecified timebase")])
def test_continuous_or_unspecified_time_is_refused_naming_sys(control, of_sys, dt, phrase):
    sys = control.ss(of_sys.A, of_sys.B, of_sys.C, of_sys.D, dt, inputs=of_sys.input_labels, outputs=of_sys.output_labels)
    for call in (lambda: _from(sys), lambda: advrob.Controller.from_statespace(sys),
                 lambda: advrob.GeneralizedPlant.from_statespace(sys, w=slice(0, 6), u=6, z=[0, 1, 2], y=3)):
        with pytest.raises(advrob.InvalidArgumentError, match=phrase) as info:
            call()
        assert info.value.details["argument"] == "sys"
    with pytest.raises(advrob.InvalidArgumentError, match="continuous time"):
        advrob.examples.integrator("state_feedback").to_statespace(dt=0)
    with pytest.raises(advrob.InvalidArgumentError, match="positive finite"):
        advrob.examples.integrator("state_feedback").to_statespace(dt=-0.1)
    with pytest.raises(advrob.ArgumentTypeError, match="`dt`"):
        advrob.examples.integrator("state_feedback").to_statespace(dt="0.1")


def test_a_transfer_function_is_refused_naming_sys(control):
    with pytest.raises(advrob.ArgumentTypeError, match=r"control\.StateSpace.*control\.ss") as info:
        advrob.Plant.from_statespace(control.tf([1.0], [1.0, -0.5], True), w=0, d=0, u=0, z=0, y=0)
    assert info.value.details["argument"] == "sys"


def test_missing_and_duplicated_signals_are_named(of_sys):
    with pytest.raises(advrob.InvalidArgumentError, match=r"'d\[2\]' \(input 5\) is selected by none of `w`, `d`, `u`") as info:
        _from(of_sys, d="d[0:2]")
    assert info.value.details["missing"] == ["d[2]"] and info.value.details["duplicated"] == []
    with pytest.raises(advrob.InvalidArgumentError, match=r"'d\[0\]' \(input 3\) is selected 2 times, by `d` and `u`") as info:
        _from(of_sys, u=["u", "d[0]"])
    assert info.value.details["duplicated"] == ["d[0]"] and info.value.details["argument"] == "d"
    with pytest.raises(advrob.InvalidArgumentError, match=r"'y\[0\]' \(output 3\) is selected 2 times, by `y` and `y`"):
        _from(of_sys, y=[3, "y[0]"])
    with pytest.raises(advrob.InvalidArgumentError, match="'z\\[2\\]' \\(output 2\\) is selected by none") as info:
        _from(of_sys, z=[0, 1])
    assert info.value.details["missing"] == ["z[2]"]


def test_unknown_names_bad_indices_empty_groups_and_types_are_named(of_sys):
    with pytest.raises(advrob.InvalidArgumentError, match=r"`u`: 'force' is not the name of an input") as info:
        _from(of_sys, u="force")
    assert info.value.details == {"argument": "u", "unknown": "force"}
    with pytest.raises(advrob.InvalidArgumentError, match=r"`y`: 'u\[0\]' is not the name of an output"):
        _from(of_sys, y="u[0]")
    with pytest.raises(advrob.InvalidArgumentError, match="`z`: index 4 is out of range for the 4 outputs"):
        _from(of_sys, z=[0, 1, 4])
    with pytest.raises(advrob.InvalidArgumentError, match="`d` selects no input"):
        _from(of_sys, d=[])
    with pytest.raises(advrob.ArgumentTypeError, match="`w` must be an int, a slice, a signal name"):
        _from(of_sys, w=0.0)
    with pytest.raises(advrob.ArgumentTypeError, match="`w` must be .*; it holds bool"):
        _from(of_sys, w=[True])


@pytest.mark.parametrize(
    "row, col, phrase",
    [(0, 0, "from input 'w\\[0\\]' to output 'z\\[0\\]'"), (2, 4, "from input 'd\\[1\\]' to output 'z\\[2\\]'"),
     (3, 6, "from input 'u\\[0\\]' to output 'y\\[0\\]'")],
)
def test_feedthrough_the_plant_cannot_represent_is_refused(control, of_sys, row, col, phrase):
    D = np.array(of_sys.D)
    D[row, col] = 1e-12  # exact: the plant would drop any nonzero entry
    sys = control.ss(of_sys.A, of_sys.B, of_sys.C, D, True, inputs=of_sys.input_labels, outputs=of_sys.output_labels)
    with pytest.raises(advrob.InvalidArgumentError, match=phrase) as info:
        _from(sys)
    assert info.value.details["argument"] == "sys" and info.value.details["value"] == 1e-12


def test_the_requested_kind_needs_its_structure(control, of_sys):
    with pytest.raises(advrob.InvalidArgumentError, match="not a state_feedback plant: it needs y = x") as info:
        _from(of_sys, kind="state_feedback")
    assert info.value.details["argument"] == "kind"
    sf = advrob.examples.integrator("state_feedback").to_statespace()
    with pytest.raises(advrob.InvalidArgumentError, match="not a state_prediction plant: it needs B\\[:, u\\] = I"):
        _from(sf, kind="state_prediction")
    with pytest.raises(advrob.InvalidArgumentError, match="must be one of"):
        _from(sf, kind="robust")
    # The structure that is there is honoured: the state-feedback system posed as output feedback.
    assert _from(sf, kind=advrob.PlantKind.OUTPUT_FEEDBACK).kind == "output_feedback"


@pytest.mark.parametrize(
    "call",
    [lambda: advrob.examples.integrator("state_feedback").to_statespace(),
     lambda: advrob.lqr(advrob.examples.integrator("state_feedback")).to_statespace(),
     lambda: advrob.Controller.from_statespace(object()),
     lambda: advrob.Plant.from_statespace(object(), w=0, d=1, u=2, z=0, y=1),
     lambda: advrob.GeneralizedPlant.from_plant(advrob.examples.integrator("output_feedback")).to_statespace()],
)
def test_without_python_control_the_error_is_one_line_naming_the_extra(monkeypatch, call):
    monkeypatch.setitem(_sys.modules, "control", None)  # import control now raises ImportError
    with pytest.raises(ImportError) as info:
        call()
    message = str(info.value)
    assert message.endswith("pip install 'advrob[control]'") and "\n" not in message


# --- Controller and the sign convention ------------------------------------------------------


def _sf_plants(rng):
    A, B, Q, R = rng.standard_normal((3, 3)), rng.standard_normal((3, 2)), np.eye(3), np.diag([1.0, 2.0])
    random = advrob.Plant.state_feedback(A, np.eye(3), rng.standard_normal((3, 1)), B, Q, R)
    return [advrob.examples.integrator("state_feedback", rho) for rho in (0.15, 0.5, 1.0)] + [random]


def test_lqr_gain_is_minus_dlqr_through_from_negative_feedback(control, rng):
    for p in _sf_plants(rng):
        Q, R, N = p.C1.T @ p.C1, p.D12.T @ p.D12, p.C1.T @ p.D12
        K, _, _ = control.dlqr(p.A, p.B2, Q, R, N)
        ours = advrob.lqr(p)
        theirs = advrob.Controller.from_negative_feedback(K)
        assert theirs.order == 0
        np.testing.assert_allclose(theirs.D, ours.D, rtol=1e-8, atol=1e-10 * np.abs(K).max())
        np.testing.assert_allclose(ours.D, -K, rtol=1e-8, atol=1e-10 * np.abs(K).max())
        cl_ours, cl_theirs = advrob.closed_loop(p, ours), advrob.closed_loop(p, theirs)
        for field in ("A", "B0", "B1", "C", "D0", "D1"):
            np.testing.assert_allclose(getattr(cl_theirs, field), getattr(cl_ours, field), rtol=1e-8, atol=1e-10)
        assert advrob.nominal_cost(p, theirs) == pytest.approx(advrob.nominal_cost(p, ours), rel=1e-9)
        # The same K with advrob's own sign is another controller: the convention matters here.
        assert not np.allclose(advrob.closed_loop(p, advrob.Controller.static(K)).A, cl_ours.A)


def test_controller_round_trip_labels_and_statics(control, rng):
    p = _random_output_feedback(rng)
    for K in (advrob.lqg(p), advrob.Controller.static(rng.standard_normal((p.nu, p.ny)))):
        sys = K.to_statespace(dt=0.5)
        assert isinstance(sys, control.StateSpace) and sys.dt == 0.5 and sys.nstates == K.order
        assert sys.input_labels == _labels("y", p.ny) and sys.output_labels == _labels("u", p.nu)
        assert sys.state_labels == _labels("xk", K.order)
        back = advrob.Controller.from_statespace(sys)
        for name in "ABCD":
            assert np.array_equal(getattr(back, name), getattr(K, name))


def _h2_squared(control, cl):
    # Discrete H2 norm by python-control's Lyapunov route: tr(C P C' + D D'), P = A P A' + B B'.
    return control.norm(cl, p=2, method="scipy") ** 2


def test_dynamic_controller_cost_matches_python_control_closed_loop(control, rng):
    # LQG (and Algorithm 2's robust design) from advrob, the loop closed by python-control
    # through the signal names: E|z|^2 under unit white w is the closed loop's squared H2 norm.
    for p in (advrob.examples.integrator("output_feedback", rho=0.5), _random_output_feedback(rng)):
        P = p.to_statespace()
        for K in (advrob.lqg(p), advrob.robust_controller(p, 0.05).controller):
            cl = control.interconnect(
                [P, K.to_statespace()], inplist=_labels("w", p.nw), outlist=_labels("z", p.nz),
                ignore_inputs=_labels("d", p.nd),
            )
            assert cl.nstates == p.nx + K.order
            assert advrob.nominal_cost(p, K) == pytest.approx(_h2_squared(control, cl), rel=1e-9)


def test_feedback_signs_of_the_controller_as_a_system(control, rng):
    # advrob's controller is positive feedback: control.feedback(P_uy, K, sign=1) is advrob's
    # closed loop; python-control's default (negative) feedback needs the negated system, and
    # Controller.from_statespace(-Kneg) reads such a controller back.
    p = _random_output_feedback(rng)
    K = advrob.lqg(p)
    P_yu = p.to_statespace()[_labels("y", p.ny), _labels("u", p.nu)]
    ours = np.sort_complex(np.linalg.eigvals(advrob.closed_loop(p, K).A))
    positive = control.feedback(P_yu, K.to_statespace(), sign=1)
    np.testing.assert_allclose(np.sort_complex(np.linalg.eigvals(positive.A)), ours, rtol=1e-9, atol=1e-12)
    Kneg = -K.to_statespace()  # u = -Kneg(y): the controller in python-control's convention
    negative = control.feedback(P_yu, Kneg)
    np.testing.assert_allclose(np.sort_complex(np.linalg.eigvals(negative.A)), ours, rtol=1e-9, atol=1e-12)
    assert np.array_equal(advrob.Controller.from_statespace(-Kneg).D, K.D)
    wrong = control.feedback(P_yu, K.to_statespace())  # the default sign with advrob's system
    assert not np.allclose(np.sort_complex(np.linalg.eigvals(wrong.A)), ours)


# --- GeneralizedPlant <-> StateSpace ------------------------------------------------------------


def _generalized(rng):
    of = advrob.examples.integrator("output_feedback", rho=0.5)
    g = advrob.GeneralizedPlant.from_plant(of, "noise_and_adversary")
    D11, D22 = 0.1 * rng.standard_normal((g.nz, g.nw)), 0.2 * rng.standard_normal((g.ny, g.nu))
    others = {name: getattr(g, name) for name in ("A", "B1", "B2", "C1", "C2", "D12", "D21")}
    return [
        g,
        advrob.GeneralizedPlant.from_plant(_random_output_feedback(rng), "noise_and_adversary"),
        advrob.GeneralizedPlant(D11=D11, D22=np.zeros_like(D22), **others),
        advrob.GeneralizedPlant(D11=D11, D22=D22, **others),
    ]


def test_generalized_plant_round_trip(control, rng):
    for g in _generalized(rng):
        sys = g.to_statespace(dt=0.2)
        assert sys.dt == 0.2
        assert np.array_equal(sys.B, np.concatenate([g.B1, g.B2], axis=1))
        assert np.array_equal(sys.C, np.concatenate([g.C1, g.C2], axis=0))
        assert np.array_equal(sys.D, np.block([[g.D11, g.D12], [g.D21, g.D22]]))
        assert sys.input_labels == _labels("w", g.nw) + _labels("u", g.nu)
        assert sys.output_labels == _labels("z", g.nz) + _labels("y", g.ny)
        for back in (advrob.GeneralizedPlant.from_statespace(sys, w="w", u="u", z="z", y="y"),
                     advrob.GeneralizedPlant.from_statespace(sys, w=slice(0, g.nw), u=slice(g.nw, None),
                                                             z=list(range(g.nz)), y=slice(g.nz, None))):
            for name, m in g.matrices().items():
                assert np.array_equal(back.matrices()[name], m), name


def test_generalized_plant_rank_conditions_are_told_in_signals(control, rng):
    g = _generalized(rng)[0]
    sys = g.to_statespace()
    D = np.array(sys.D)
    D[: g.nz, g.nw :] = 0.0  # no feedthrough from u to z: D12 = 0
    bad = control.ss(sys.A, sys.B, sys.C, D, True, inputs=sys.input_labels, outputs=sys.output_labels)
    with pytest.raises(advrob.InvalidArgumentError, match="feedthrough from u to z \\(D12\\) must have full column rank") as info:
        advrob.GeneralizedPlant.from_statespace(bad, w="w", u="u", z="z", y="y")
    assert info.value.details == {"argument": "sys", "matrix": "D12"}
    with pytest.raises(advrob.InvalidArgumentError, match="selected by none of `w`, `u`"):
        advrob.GeneralizedPlant.from_statespace(sys, w="w[0:2]", u="u", z="z", y="y")


def test_hinf_norm_of_a_design_on_a_statespace_plant_matches_python_control(control, rng):
    pytest.importorskip("slycot", reason="python-control's H-infinity norm of a discrete system uses SLICOT")
    g = _generalized(rng)[2]  # D11 != 0; D22 = 0, or interconnect meets an algebraic loop
    sys = g.to_statespace()
    design = advrob.hinf_synthesis(advrob.GeneralizedPlant.from_statespace(sys, w="w", u="u", z="z", y="y"), rel_tol=1e-6)
    cl = control.interconnect([sys, design.controller.to_statespace()], inplist=_labels("w", g.nw), outlist=_labels("z", g.nz))
    assert control.norm(cl, p="inf", tol=1e-10) == pytest.approx(design.closed_loop_norm, rel=1e-6)
