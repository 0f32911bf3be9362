"""VERIFY: known input biases and output shifts are recovered; the true model has J_rms ~ 0."""

from __future__ import annotations

import numpy as np
import pytest

from flightid.errors import FlightIdError
from flightid.identify.structures import TABLE2_LONGITUDINAL, TABLE2_TRIM, longitudinal_structure
from flightid.identify.verify import verify

T = np.arange(0.0, 30.0, 1 / 64)  # 64 Hz, as the flight data


def _model():
    s = longitudinal_structure(TABLE2_TRIM, inputs=("de", "df"))
    vals = {k: TABLE2_LONGITUDINAL.get(k, 0.0) for k in s.parameter_names}
    vals.update(tau_de=0.02, tau_alpha=0.045)  # exercise the delay and the Pade state
    return s.build(vals)


def _doublet(t0: float, width: float, amp: float) -> np.ndarray:
    return amp * (((T >= t0) & (T < t0 + width)).astype(float)
                  - ((T >= t0 + width) & (T < t0 + 2 * width)))


def test_true_model_has_zero_jrms() -> None:
    model = _model()
    u = {"de": _doublet(1.0, 1.5, 2.0), "df": _doublet(8.0, 1.0, 1.0)}
    y = model.simulate(T, u)
    res = verify(model, T, u, dict(zip(model.outputs, y.T)))
    print(f"J_rms = {res.jrms:.2e}")
    assert res.jrms < 1e-9
    assert max(abs(b) for b in res.input_bias.values()) < 1e-9


def test_bias_and_shift_recovered() -> None:
    model = _model()
    u = {"de": _doublet(1.0, 1.5, 2.0), "df": _doublet(8.0, 1.0, 1.0)}
    bias = {"de": 0.1, "df": -0.05}
    shift = {"q": 0.3, "alpha": -0.2, "ax": 0.05, "az": 0.4, "udot": 0.0, "wdot": -0.1,
             "theta": 0.25}
    y = model.simulate(T, {k: v + bias[k] for k, v in u.items()})
    z = {o: y[:, j] + shift[o] for j, o in enumerate(model.outputs)}
    res = verify(model, T, u, z)
    print("bias", res.input_bias, "\nshift", res.output_shift, f"\nJ_rms {res.jrms:.2e}")
    for k, v in bias.items():
        assert res.input_bias[k] == pytest.approx(v, abs=1e-6)
    for k, v in shift.items():
        assert res.output_shift[k] == pytest.approx(v, abs=1e-6)
    assert res.jrms < 1e-6
    plain = verify(model, T, u, z, estimate_bias=False)
    assert plain.jrms > 0.1 and plain.input_bias == {"de": 0.0, "df": 0.0}
    # a subset of outputs and a noisy record: J_rms equals the noise level
    rng = np.random.default_rng(0)
    noisy = {o: z[o] + 0.2 * rng.standard_normal(T.size) for o in ("q", "az", "theta")}
    res = verify(model, T, u, noisy)
    print("noisy", res.rms_per_output, res.jrms)
    assert set(res.rms_per_output) == {"q", "az", "theta"}
    assert res.jrms == pytest.approx(0.2, rel=0.05)


def test_verify_errors() -> None:
    model = _model()
    with pytest.raises(FlightIdError, match="missing_input"):
        verify(model, T, {"de": np.zeros(T.size)}, {"q": np.zeros(T.size)})
    with pytest.raises(FlightIdError, match="verify_no_outputs"):
        verify(model, T, {"de": np.zeros(T.size), "df": np.zeros(T.size)}, {"p": np.zeros(T.size)})
