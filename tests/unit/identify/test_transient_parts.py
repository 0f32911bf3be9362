"""Parts of the transient path against exact answers: finite Fourier transforms (T1), the
colored-residual bounds (T5), method choice (T8), delays at their bound, reduced structures,
T3 on an unstable airframe and T4's filter-error form on exact model data."""

from __future__ import annotations

import numpy as np
import pytest

from flightid.errors import FlightIdError
from flightid.flightsim.maneuvers import doublet, multistep
from flightid.identify import bounds
from flightid.identify.derivid import fit_point_model, model_responses
from flightid.identify.fourier import TransientRecord, fourier_transform, frequency_grid, transient_record
from flightid.identify.method import choose_method
from flightid.identify.output_error import fourier_output_error, output_error
from flightid.identify.structures import (
    TABLE2_LONGITUDINAL,
    TABLE2_TRIM,
    longitudinal_structure,
    parameter_set,
    reduced_structure,
)


# ------------------------------------------------------------------ T1
def test_fourier_transform_of_a_decay_matches_the_integral() -> None:
    dt, a = 1 / 64, 0.8
    t = np.arange(0, 20, dt)
    w = np.linspace(0.6, 12.0, 40)
    exact = (1 - np.exp(-(a + 1j * w) * t.size * dt)) / (a + 1j * w)
    # the plain sum is the rectangle rule: error dt/2 x(0) plus O((w dt)^2)
    got = fourier_transform(np.exp(-a * t), dt, w) - dt / 2
    assert np.all(np.abs(got - exact) / np.abs(exact) <= (w**2 + a**2) * dt**2 / 6)


def test_grid_and_record_rules() -> None:
    t = np.arange(0, 20, 1 / 64)
    u = multistep(20.0 - 1 / 64, 1.0, 0.5)[: t.size]
    rec = TransientRecord("r", t, {"de": u}, {"q": u})
    w = frequency_grid([rec], ["de"])
    assert np.isclose(w[0], 2 * np.pi * 0.1) and w[-1] <= 2 * np.pi * 2.0 + 1e-9
    assert np.allclose(np.diff(w), 2 * np.pi * 0.02)
    r = transient_record("r", t, {"de": u + 3.0, "q": 0 * t + 1.0}, ["de"], ["q"])
    assert r.trim == {"de": 3.0, "q": 1.0} and np.allclose(r.outputs["q"], 0.0)
    with pytest.raises(FlightIdError) as e:
        transient_record("short", t[:100], {"de": u[:100], "q": u[:100]}, ["de"], ["q"])
    assert e.value.code == "record_too_short"
    d = doublet(10.0, 2.0, 1.0)
    assert np.isclose(d.max(), 2.0) and np.isclose(d.min(), -2.0) and d[-1] == 0.0


# ------------------------------------------------------------------ T5
def test_colored_covariance_equals_the_toeplitz_sum_and_white_limit() -> None:
    rng = np.random.default_rng(0)
    N, q, n = 60, 2, 3
    r = rng.standard_normal((N, q))
    S = rng.standard_normal((N, q, n))
    A_inv = np.linalg.inv(bounds.information([(r, S)]))
    R = {k: r[: N - k].T @ r[k:] / N for k in range(N)}   # R(k) = E[r_i r_(i+k)^T]
    middle = np.zeros((n, n))
    for i in range(N):
        for j in range(N):
            Rij = R[j - i] if j >= i else R[i - j].T
            middle += S[i].T @ Rij @ S[j]
    assert np.allclose(bounds.colored_covariance([(r, S)]), A_inv @ middle @ A_inv)
    # white residuals of unit variance: the corrected bound is the ordinary one, on average
    big = rng.standard_normal((20000, 1))
    Sb = rng.standard_normal((20000, 1, 2))
    ratio = np.diag(bounds.colored_covariance([(big, Sb)])) / np.diag(
        bounds.ordinary_covariance([(big, Sb)]))
    assert np.all(np.abs(ratio - 1) < 0.05)


# ------------------------------------------------------------------ T8
def test_choose_method() -> None:
    assert choose_method([150.0, 150.0], ["sweep", "sweep"]).method == "frequency_response"
    c = choose_method([12.0, 19.9], ["doublet", "3211"])
    assert c.method == "fourier_output_error" and "3211" in c.reason
    assert choose_method([15.0], ["sweep"]).method == "fourier_output_error"
    assert choose_method([2.0], ["pulse"]).warnings
    assert choose_method([150.0], ["sweep"], "output_error").method == "output_error"
    with pytest.raises(FlightIdError):
        choose_method([10.0], ["lss"])
    with pytest.raises(FlightIdError):
        choose_method([10.0], ["doublet"], "fancy")


# ------------------------------------------------------------------ delays at 0
def test_delay_at_zero_is_fixed_at_its_bound_not_reported_with_a_huge_cr() -> None:
    structure = longitudinal_structure(TABLE2_TRIM, inputs=("de", "df"),
                                       outputs=("q", "alpha", "az"))
    truth = {**TABLE2_LONGITUDINAL, "tau_alpha": 0.0}
    model = structure.build(truth)
    w = np.geomspace(0.3, 15.0, 80)
    pairs = [(o, i) for o in structure.outputs for i in structure.inputs]
    ps = parameter_set(structure, {**truth, "tau_alpha": 0.03},
                       {"free": ["Zw", "Mq", "Zde", "Mde", "tau_alpha"]})
    r = fit_point_model(structure, model_responses(model, w, pairs, 0.95), ps, n_starts=1)
    est = r.estimate("tau_alpha")
    assert est.status == "at_bound" and est.value == 0.0 and est.cr_percent is None
    assert "tau_alpha" not in r.free
    assert max(p.cr_percent for p in r.parameters if p.status == "free") < 20.0
    assert abs(r.estimate("Mq").value / truth["Mq"] - 1) < 2e-3


# ------------------------------------------------------------------ reduced, unstable
def _continuous(model, t, u, over: int = 16):
    """Outputs of ``model`` at ``t`` for inputs continuous between the samples (linear): the
    zero-order-hold simulation on a grid ``over`` times finer, as a flight's continuous
    response is sampled."""
    tf = np.arange((t.size - 1) * over + 1) * (t[1] / over)
    uf = {k: np.interp(tf, t, v) for k, v in u.items()}
    return model.simulate(tf, uf)[::over]


def _records(model, inputs, outputs, seed: int, n_records: int = 2, noise: float = 0.0):
    t = np.arange(0, 16, 1 / 64)
    rng = np.random.default_rng(seed)
    out = []
    for k in range(n_records):
        u = {i: multistep(16.0, 1.0 + 0.5 * j, 0.4 + 0.2 * ((j + k) % 3), start_s=1.0 + j)
             [: t.size] for j, i in enumerate(inputs)}
        y = _continuous(model, t, u)
        ys = {o: y[:, model.output_index(o)] + noise * rng.standard_normal(t.size)
              for o in outputs}
        out.append(TransientRecord(f"r{k}", t, u, ys))
    return out


def test_short_period_structure_with_one_surface_by_t3_and_t4() -> None:
    full = longitudinal_structure(TABLE2_TRIM, inputs=("de",), outputs=("q", "az"))
    sp = reduced_structure(full, ("w", "q"))
    assert sp.states == ("w", "q") and "Xu" not in sp.parameters and "Zw" in sp.parameters
    truth = {k: v for k, v in {**TABLE2_LONGITUDINAL, "Mw": -0.004}.items() if k in sp.parameters}
    model = sp.build(truth)
    recs = _records(model, ("de",), ("q", "az"), 1, noise=0.01)
    free = ["Zw", "Mw", "Mq", "Zde", "Mde"]
    start = {**truth, **{k: truth[k] * 1.3 + 1e-4 for k in free}}
    ps = parameter_set(sp, start, {"free": free})
    for fit in (fourier_output_error, output_error):
        r = fit(sp, recs, ps)
        for k in ("Zw", "Mq", "Zde", "Mde"):
            assert abs(r.estimate(k).value / truth[k] - 1) < 0.02, (fit.__name__, k)
        assert [m.name for m in r.modes] == ["short period"]


def test_unstable_airframe_t3_and_filter_error_t4() -> None:
    """A statically unstable short period (Mw > 0, real root +1.1 1/s: e^17 over 16 s) from
    exact data: T3 never integrates the model; T4 switches to the filter-error predictor."""
    s = longitudinal_structure(TABLE2_TRIM, inputs=("de", "df"), outputs=("q", "alpha", "az"))
    truth = {**TABLE2_LONGITUDINAL, "Mw": 0.004, "tau_alpha": 0.0}
    model = s.build(truth)
    assert np.max(model.eigenvalues().real) > 1.0
    # the surfaces of a closed loop are what is measured: here, fly the open-loop model with
    # a stabilizing pitch feedback folded into the inputs
    t = np.arange(0, 16, 1 / 64)
    A, B, C, D = model.to_abcd()
    K = np.zeros((2, 4))
    K[0, 1], K[0, 2] = 0.08, 4.0   # de = cmd + 0.08 w + 4 q (deg per ft/s, per rad/s)
    Acl = A + B @ K
    assert np.max(np.linalg.eigvals(Acl).real) < 0

    def f(xx: np.ndarray, uu: np.ndarray) -> np.ndarray:
        return Acl @ xx + B @ uu

    recs = []
    for k in range(2):
        cmd = np.column_stack([multistep(16.0, 1.0, 0.5 + 0.2 * k)[: t.size],
                               multistep(16.0, 2.0, 0.6, start_s=6.0 + k)[: t.size]])
        x = np.zeros((t.size, 4))
        dt = t[1]
        for i in range(t.size - 1):  # RK4 of the closed loop
            k1 = f(x[i], cmd[i])
            k2 = f(x[i] + dt / 2 * k1, 0.5 * (cmd[i] + cmd[i + 1]))
            k3 = f(x[i] + dt / 2 * k2, 0.5 * (cmd[i] + cmd[i + 1]))
            k4 = f(x[i] + dt * k3, cmd[i + 1])
            x[i + 1] = x[i] + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
        u = cmd + x @ K.T
        y = x @ C.T + u @ D.T
        recs.append(TransientRecord(f"cl{k}", t, {"de": u[:, 0], "df": u[:, 1]},
                                    {o: y[:, j] for j, o in enumerate(s.outputs)}))
    free = ["Zw", "Mw", "Mq", "Zde", "Mde", "Zdf", "Mdf"]
    start = {**truth, **{k: truth[k] * 1.2 for k in free}}
    ps = parameter_set(s, start, {"free": free})
    r3 = fourier_output_error(s, recs, ps)
    for k in free:
        assert abs(r3.estimate(k).value / truth[k] - 1) < 0.01, k
    assert any(not m.stable for m in r3.modes)
    r4 = output_error(s, recs, ps)
    assert r4.method == "output_error (filter error)"
    for k in ("Zw", "Mw", "Mq", "Zde", "Mde"):
        assert abs(r4.estimate(k).value / truth[k] - 1) < 0.02, k
