"""Input-correlation report and kinematic consistency checks on signals with known truth."""

from __future__ import annotations

import json

import numpy as np
import pytest
from scipy import signal

from flightid.checks.consistency import kinematic_checks
from flightid.checks.correlation import input_correlation, input_correlation_per_record
from flightid.conventions import DEG, G_FTPS2
from flightid.errors import FlightIdError

DT = 1.0 / 64.0
T_REC = 120.0
BAND = (0.3, 10.0)  # inside the sweeps (0.3-12 rad/s): above, noise-free leakage is coherent but meaningless


def _phase(t: np.ndarray, seed: int) -> tuple[np.ndarray, np.ndarray]:
    """Analytic exponential sweep 0.3 -> 12 rad/s: (phase, d phase / dt)."""
    a = 0.3 + 0.02 * seed
    k = np.log(12.0 / a) / T_REC
    return a * (np.exp(k * t) - 1.0) / k, a * np.exp(k * t)


def _band_noise(n: int, seed: int, corner: float = 15.0) -> np.ndarray:
    b, a = signal.bilinear([corner], [1.0, corner], fs=1.0 / DT)
    x = signal.lfilter(b, a, np.random.default_rng(seed).standard_normal(n))
    return x / np.std(x)


def test_correlation_report_recommendations_and_to_dict() -> None:
    n = int(T_REC / DT)
    t = np.arange(n) * DT
    a = np.sin(_phase(t, 0)[0]) + 0.05 * _band_noise(n, 1)
    ganged = 0.3 * a + 0.02 * _band_noise(n, 2)          # a fixed share, like dh with da
    partial = signal.lfilter(*signal.bilinear([1.0], [0.5, 1.0], fs=1 / DT), a) + 1.2 * _band_noise(n, 3)
    free = _band_noise(n, 4)
    rec = {"a": a, "g": ganged, "p": partial, "f": free}
    r = input_correlation([rec], DT, ["a", "g", "f"], references=["ref"], band_radps=BAND)
    print({f"{k[0]}/{k[1]}": round(v, 3) for k, v in r.average_coherence.items()})
    # independent inputs: the estimate is biased up by about 1/n_d (n_d ~ 6 in the longest window of
    # one 120 s record), so their average is ~0.13, not 0
    assert r.average_coherence[("a", "g")] > 0.95 and r.average_coherence[("a", "f")] < 0.2
    assert (r.recommendation, r.reliable, r.primary) == ("jio", True, "a")
    assert r.autospectrum_ratio_db["g"] == pytest.approx(20 * np.log10(0.3), abs=0.5)
    no_ref = input_correlation([rec], DT, ["a", "g"], band_radps=BAND)
    assert (no_ref.recommendation, no_ref.reliable) == ("conditioned", False)
    mid = input_correlation([rec], DT, ["a", "p"], band_radps=BAND)
    print(f"partially correlated pair: average coherence {mid.max_average_coherence:.2f}")
    assert 0.1 < mid.max_average_coherence <= 0.5 and mid.recommendation == "conditioned"
    indep = input_correlation([rec], DT, ["a", "f"], band_radps=BAND)
    assert indep.recommendation in ("direct", "conditioned") and indep.reliable
    long = {k: np.tile(v, 4) for k, v in rec.items()}  # 4 x longer: the bias falls below 0.1
    assert input_correlation([long] * 2, DT, ["a", "f"], band_radps=BAND).recommendation == "direct"
    d = json.loads(json.dumps(r.to_dict()))
    assert d["recommendation"] == "jio" and len(d["coherence"]["a/g"]) == r.freq_radps.size
    per = input_correlation_per_record([rec, rec], DT, ["a", "f"], band_radps=BAND)
    assert len(per) == 2 and per[0].records == ("record 0",)
    with pytest.raises(FlightIdError):
        input_correlation([rec], DT, ["a"])


def _kinematic_record(seed: int, U0: float, th0: float, *, q_skew: float, q_scale: float,
                      alpha_delay: float, alpha_scale: float) -> dict[str, np.ndarray]:
    """Exact kinematics (record units) from analytic sweeps, one sensor skewed and scaled each.

    theta = A sin(phase), q = d theta/dt measured late by q_skew and scaled; alpha = B sin(phase2)
    with wdot = U0 d alpha/dt and az = wdot - U0 q + g sin(th0) theta (the true q); the vane
    reads alpha late by alpha_delay, scaled by alpha_scale."""
    n = int(T_REC / DT)
    t = np.arange(n) * DT
    ph, dph = _phase(t, seed)
    ph_q, dph_q = _phase(t - q_skew, seed)
    theta = 2.0 * np.sin(ph)
    q_true = 2.0 * dph * np.cos(ph)
    q_meas = q_scale * 2.0 * dph_q * np.cos(ph_q)
    ph2, dph2 = _phase(t, seed + 3)
    ph2_d, _ = _phase(t - alpha_delay, seed + 3)
    wdot = U0 * DEG * 1.5 * dph2 * np.cos(ph2)
    az = wdot - U0 * DEG * q_true + G_FTPS2 * np.sin(th0) * DEG * theta
    rng = np.random.default_rng(100 + seed)
    return {"theta": theta + 0.02 * rng.standard_normal(n), "q": q_meas + 0.05 * rng.standard_normal(n),
            "alpha": alpha_scale * 1.5 * np.sin(ph2_d) + 0.02 * rng.standard_normal(n),
            "az": az + 0.05 * rng.standard_normal(n),
            "ax": 0.05 * rng.standard_normal(n)}  # W0 = 0 in these tests: the u term drops out


def test_kinematic_checks_recover_scale_and_delay() -> None:
    """q 3 % high and 20 ms late; alpha vane 2 % high and 45 ms late (relative to the exact
    reconstruction): the checks find K and tau within 0.5 % and 2 ms; to_dict is JSON."""
    U0, th0 = 673.5, 4.2
    recs = [_kinematic_record(s, U0, th0 * DEG, q_skew=0.020, q_scale=1.03, alpha_delay=0.045,
                              alpha_scale=1.02) for s in range(2)]
    rep = kinematic_checks(recs, DT, U0_ftps=U0, Theta0_deg=th0, W0_ftps=0.0, band_radps=BAND, checks=["pitch"])
    p = rep["pitch"]
    # alpha check needs wdot_kin with the TRUE q: give it a record set where q is exact
    exact_q = [_kinematic_record(s, U0, th0 * DEG, q_skew=0.0, q_scale=1.0, alpha_delay=0.045,
                                 alpha_scale=1.02) for s in range(2)]
    a = kinematic_checks(exact_q, DT, U0_ftps=U0, Theta0_deg=th0, W0_ftps=0.0, band_radps=BAND, checks=["alpha"])["alpha"]
    for r in (p, a):
        print(f"{r.check}: K {r.K:.4f} +- {r.K_cr:.4f}, tau {r.tau_ms:.1f} +- {r.tau_cr_ms:.1f} ms, "
              f"J {r.cost:.2f}, band {r.band_radps[0]:.2f}-{r.band_radps[1]:.2f} rad/s")
    assert p.K == pytest.approx(1.03, rel=0.005) and p.tau_ms == pytest.approx(20.0, abs=2.0)
    assert a.K == pytest.approx(1.02, rel=0.005) and a.tau_ms == pytest.approx(45.0, abs=2.0)
    assert p.acceptable and a.acceptable
    d = json.loads(json.dumps(rep.to_dict()))
    assert d["checks"]["pitch"]["K"] == p.K and "fit_response" in d["checks"]["pitch"]
    # the correction of docs/method.md §6: advancing q by the pitch check's tau before the alpha check
    # (q late by 20 ms, scale exact: a q scale error would go straight into wdot_kin)
    late_q = [_kinematic_record(s, U0, th0 * DEG, q_skew=0.020, q_scale=1.0, alpha_delay=0.045,
                                alpha_scale=1.02) for s in range(2)]
    raw = kinematic_checks(late_q, DT, U0_ftps=U0, Theta0_deg=th0, W0_ftps=0.0, band_radps=BAND, checks=["alpha"])
    both = kinematic_checks(late_q, DT, U0_ftps=U0, Theta0_deg=th0, W0_ftps=0.0, band_radps=BAND,
                            checks=["pitch", "alpha"], correct_rate_skews=True)
    print(f"q 20 ms late: alpha tau {raw['alpha'].tau_ms:.1f} ms as is")
    print(f"with q advanced by {both.rate_shifts_ms['q']:.1f} ms: alpha tau {both['alpha'].tau_ms:.1f} ms")
    assert both["alpha"].tau_ms == pytest.approx(45.0, abs=3.0)
    with pytest.raises(FlightIdError) as e:
        kinematic_checks(recs, DT, U0_ftps=U0, Theta0_deg=th0, W0_ftps=0.0, checks=["beta"])
    assert e.value.problems[0].channel == "beta"
