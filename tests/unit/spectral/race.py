"""Race-like closed-loop records with exact truth: three 90 s pitch sweeps at 64 Hz (issue 22).

A short-period pitch-rate plant with a transport delay, flown by a pitch-rate feedback
``de = dlon - K_Q q_measured`` on exponential sweeps of the pilot input (docs/method.md §12.1), with
an output disturbance (turbulence, first-order filtered) and sensor noise on q and de. The plant is
simulated in discrete time (Tustin form of the continuous model, the delay a whole number of
samples), so its exact response at the sampled data is the discrete transfer function on the unit
circle, :func:`truth_q_de`. Everything is seeded: the records are the same on every machine.
"""

from __future__ import annotations

import numpy as np
from scipy import signal
from synth import DT_S, sweep

T_REC_S, N_REC = 90.0, 3
NUM_Q_DE = [-10.0, -15.0]
"""q/de (deg/s)/deg numerator: Mde (s + 1/T_theta2), Mde = -10 1/s^2, 1/T_theta2 = 1.5 1/s."""
DEN_Q_DE = [1.0, 3.0, 9.0]
"""Short period: omega_sp = 3 rad/s, zeta_sp = 0.5."""
DELAY_SAMPLES = 3
"""Transport delay of the plant, 3 samples = 46.9 ms."""
K_Q = -0.25
"""Pitch-rate feedback gain (deg per deg/s): de = dlon - K_Q q_measured."""
GUST, Q_NOISE, DE_NOISE = 0.15, 0.08, 0.02
"""Output disturbance (deg/s rms), q sensor noise (deg/s rms), de sensor noise (deg rms)."""


def _plant_z() -> tuple[np.ndarray, np.ndarray]:
    b, a = signal.bilinear(NUM_Q_DE, DEN_Q_DE, fs=1.0 / DT_S)
    return np.concatenate([np.zeros(DELAY_SAMPLES), b]), a


def truth_q_de(freq_radps: np.ndarray) -> np.ndarray:
    """Exact q/de of the simulated plant at ``freq_radps`` (rad/s)."""
    b, a = _plant_z()
    _, h = signal.freqz(b, a, worN=np.asarray(freq_radps) * DT_S)
    return h


def _filtered_noise(rng: np.random.Generator, n: int, corner_radps: float) -> np.ndarray:
    b, a = signal.bilinear([corner_radps], [1.0, corner_radps], fs=1.0 / DT_S)
    e = signal.lfilter(b, a, rng.standard_normal(n))
    return e / np.std(e)


def race_records(seed: int = 0) -> list[dict[str, np.ndarray]]:
    """``N_REC`` records {dlon, de, q} (deg, deg, deg/s) of ``T_REC_S`` s each."""
    b, a = _plant_z()
    # closed loop: q = P (r - K (q + n_q)) + d  =>  q (A + K B) = B (r - K n_q) + A d
    n = max(len(a), len(b))
    A, B = np.pad(a, (0, n - len(a))), np.pad(b, (0, n - len(b)))
    den = A + K_Q * B
    assert np.all(np.abs(np.roots(den)) < 1.0), "closed loop unstable"
    out = []
    for k in range(N_REC):
        rng = np.random.default_rng([2200, seed, k])
        r = 2.0 * sweep(T_REC_S, 0.3, 25.0, dwell_periods=1.0, noise_ratio=0.05, seed=100 + 10 * seed + k)
        d = GUST * _filtered_noise(rng, r.size, 2.0)
        n_q = Q_NOISE * rng.standard_normal(r.size)
        q = signal.lfilter(B, den, r - K_Q * n_q) + signal.lfilter(A, den, d)
        de = r - K_Q * (q + n_q)
        out.append({"dlon": r, "de": de + DE_NOISE * rng.standard_normal(r.size), "q": q + n_q})
    return out
