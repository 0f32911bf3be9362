"""StateSpaceModel against independent evaluations (docs/method.md §8.1)."""

from __future__ import annotations

import numpy as np
import pytest
import scipy.signal

from flightid.errors import FlightIdError
from flightid.linear.statespace import StateSpaceModel, select


def _model(delays=(0.0, 0.0), pade=(0.0, 0.0, 0.0)) -> StateSpaceModel:
    n, m, p = 4, 2, 3
    rng = np.random.default_rng(7)
    F = np.array([[-0.5, 0.3, 0.0, -1.0], [-0.2, -1.1, 5.0, 0.0], [0.05, -0.3, -0.8, 0.0],
                  [0.0, 0.0, 1.0, 0.0]])
    M = np.eye(n) + 0.05 * rng.standard_normal((n, n))
    G = rng.standard_normal((n, m))
    H0 = rng.standard_normal((p, n))
    H1 = np.zeros((p, n))
    H1[1, 1] = 1.0
    H1[2, 2] = -2.0
    return StateSpaceModel(M, F, G, H0, H1, ("a", "b", "c", "d"), ("u1", "u2"),
                           ("y1", "y2", "y3"), np.array(delays), np.array(pade))


def test_frequency_response_matches_direct_and_ss2tf() -> None:
    model = _model(delays=(0.03, 0.11), pade=(0.0, 0.05, 0.0))
    w = np.geomspace(0.01, 100.0, 57)
    T = model.frequency_response(w)
    A, B, C, D = model.to_abcd()
    direct = np.empty_like(T)
    for k, wk in enumerate(w):
        s = 1j * wk
        direct[k] = (C @ np.linalg.inv(s * np.eye(4) - A) @ B + D) * np.exp(-s * model.input_delay_s)
        direct[k, 1] *= (-s + 2 / 0.05) / (s + 2 / 0.05)
    err = np.max(np.abs(T - direct) / np.maximum(np.abs(direct), 1e-12))
    num, den = scipy.signal.ss2tf(A, B, C, D, input=0)
    tf = np.array([np.polyval(num[1], 1j * w) / np.polyval(den, 1j * w)]).ravel()
    tf = tf * np.exp(-1j * w * 0.03) * (2 / 0.05 - 1j * w) / (2 / 0.05 + 1j * w)
    err_tf = np.max(np.abs(T[:, 1, 0] - tf) / np.abs(tf))
    print(f"max relative error: direct {err:.2e}, ss2tf {err_tf:.2e}")
    assert err < 1e-10
    assert err_tf < 1e-8  # ss2tf goes through polynomial coefficients
    assert np.allclose(model.frequency_response(w, "y2", "u1"), T[:, 1, 0], rtol=0, atol=0)
    assert model.frequency_response(w, output="y3").shape == (w.size, 2)
    assert model.frequency_response(w, input="u2").shape == (w.size, 3)


def test_augmented_pade_states_match_frequency_response() -> None:
    model = _model(pade=(0.04, 0.0, 0.1))
    w = np.geomspace(0.05, 50.0, 31)
    A, B, C, D = model.augmented_abcd()
    direct = np.array([C @ np.linalg.solve(1j * wk * np.eye(A.shape[0]) - A, B) + D for wk in w])
    assert np.max(np.abs(direct - model.frequency_response(w))) < 1e-10


def test_simulate_matches_lsim_and_cont2discrete() -> None:
    model = _model()
    t = np.arange(0.0, 20.0, 0.02)
    u = np.column_stack([np.sin(0.7 * t) * (t > 1), np.sign(np.sin(0.3 * t))])
    y = model.simulate(t, u)
    A, B, C, D = model.to_abcd()
    Ad, Bd, Cd, Dd, _ = scipy.signal.cont2discrete((A, B, C, D), 0.02, method="zoh")
    _, y_d, _ = scipy.signal.dlsim((Ad, Bd, Cd, Dd, 0.02), u)
    _, y_l, _ = scipy.signal.lsim((A, B, C, D), u, t, interp=False)
    scale = np.max(np.abs(y))
    print(f"max |y - dlsim| / max|y| = {np.max(np.abs(y - y_d)) / scale:.2e}, "
          f"lsim(zoh) {np.max(np.abs(y - y_l)) / scale:.2e}")
    assert np.max(np.abs(y - y_d)) < 1e-10 * scale
    assert np.max(np.abs(y - y_l)) < 1e-8 * scale


def test_input_delay_is_a_sample_shift() -> None:
    dt = 0.02
    t = np.arange(0.0, 10.0, dt)
    u = np.column_stack([np.sin(1.3 * t) * (t > 0.5), np.zeros_like(t)])
    base = _model().simulate(t, u)
    shifted = _model(delays=(5 * dt, 0.0)).simulate(t, u)
    assert np.allclose(shifted[5:], base[:-5], atol=1e-12)
    half = _model(delays=(5.5 * dt, 0.0)).simulate(t, u)
    u_half = np.column_stack([np.interp(t - 5.5 * dt, t, u[:, 0]), u[:, 1]])
    assert np.allclose(half, _model().simulate(t, u_half), atol=1e-12)


def test_eigenvalues_and_select() -> None:
    model = _model()
    A = model.to_abcd()[0]
    ev = model.eigenvalues()
    assert max(np.min(np.abs(ev - e)) for e in np.linalg.eigvals(A)) < 1e-10
    sub = select(model, ["y3", "y1"])
    w = np.array([0.5, 2.0])
    assert np.allclose(sub.frequency_response(w)[:, 0], model.frequency_response(w)[:, 2])


def test_bad_input_raises() -> None:
    with pytest.raises(FlightIdError):
        StateSpaceModel(np.eye(2), np.eye(3), np.zeros((2, 1)), np.zeros((1, 2)),
                        np.zeros((1, 2)), ("a", "b"), ("u",), ("y",))
    model = _model()
    with pytest.raises(FlightIdError):
        model.frequency_response([1.0], output="nope")
    with pytest.raises(FlightIdError):
        model.simulate(np.array([0.0, 0.1, 0.3]), np.zeros((3, 2)))
    with pytest.raises(FlightIdError):
        model.simulate(np.arange(3.0), {"u1": np.zeros(3)})
