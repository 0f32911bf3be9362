"""The composite's promise on race-like closed-loop records with exact truth (issue 22 item 2;
docs/method.md §4.1-4.2): three 90 s pitch sweeps at 64 Hz through a known q/de under pitch-rate
feedback with gusts and sensor noise (:mod:`race`).

Two claims, kept apart because only one of them can be guaranteed from the data:

* the composite's RANDOM error is no worse than the best valid window's at every frequency
  (guaranteed by construction, eps_c = min_i eps_i over the windows valid there);
* its ACTUAL error against the truth, averaged over independent seeds (one seed's rms over a
  band is mostly luck: a factor 2 in error variance between seeds), no worse than the best
  window's. This is what issue 22 asks; measured it does not hold at 0.5-2 rad/s, where the
  31.8 s window alone is better than the composite (docs/method.md §4.2 gives the numbers and
  the weighting rules tried), so the test is an expected failure and says by how much.
"""

from __future__ import annotations

import functools

import numpy as np
import pytest
from race import race_records, truth_q_de
from synth import DT_S

from flightid.spectral import frequency_responses

SEEDS = range(4)
BANDS = ((0.5, 2.0), (2.0, 15.0))


class _Sweep:
    """A race record as the engine sees a sweep record (ends at trim, so padded windows)."""

    def __init__(self, channels: dict[str, np.ndarray]) -> None:
        self.channels, self.dt_s, self.name = channels, DT_S, "race"
        self.metadata = {"maneuver": "sweep"}


@functools.cache  # seed 0 serves both tests
def _responses(seed: int, method: str):
    refs = ["dlon"] if method == "jio" else None
    recs = [_Sweep(c) for c in race_records(seed)]
    return frequency_responses(recs, None, ["de"], ["q"], references=refs, method=method,
                               keep_windows=True)[("q", "de")]


def _rms_rel_error(freq_radps: np.ndarray, h: np.ndarray, band: tuple[float, float]) -> float:
    """rms of |H / H_true - 1| over ``band``: magnitude and phase error in one number."""
    m = (freq_radps >= band[0]) & (freq_radps <= band[1])
    return float(np.sqrt(np.mean(np.abs(h[m] / truth_q_de(freq_radps[m]) - 1.0) ** 2)))


@pytest.mark.parametrize("method", ["direct", "jio"])
def test_composite_random_error_no_worse_than_best_valid_window_at_every_frequency(method) -> None:
    r = _responses(0, method)
    best = np.full(r.freq_radps.shape, np.inf)
    for wr in r.window_responses:
        k = np.searchsorted(r.freq_radps, wr.freq_radps)
        np.testing.assert_allclose(r.freq_radps[k], wr.freq_radps, rtol=1e-12)
        best[k] = np.minimum(best[k], wr.random_error)
    print(f"{method}: max eps_c / best window eps = {np.max(r.random_error / best):.6f}")
    assert np.all(np.isfinite(best))
    assert np.all(r.random_error <= best * (1.0 + 1e-12))


def _seed_mean_errors(method: str) -> dict[tuple[float, float], dict[str, float]]:
    """Per band: the seed-mean rms relative error of the composite and of every window valid
    over the whole band."""
    acc: dict[tuple[float, float], dict[str, list[float]]] = {b: {} for b in BANDS}
    for seed in SEEDS:
        r = _responses(seed, method)
        for band in BANDS:
            acc[band].setdefault("composite", []).append(_rms_rel_error(r.freq_radps, r.response, band))
            for wr in r.window_responses:
                if wr.freq_radps[0] <= band[0]:
                    acc[band].setdefault(f"{wr.windows_s[0]:.1f} s", []).append(
                        _rms_rel_error(wr.freq_radps, wr.response, band))
    return {b: {k: float(np.mean(v)) for k, v in d.items()} for b, d in acc.items()}


@pytest.mark.xfail(strict=True, reason=(
    "issue 22 item 2, open: the best single window beats the composite over seeds 0-3, at "
    "0.5-2 rad/s the 31.8 s window (direct 2.34 % against 2.13 %, JIO 2.08 % against 1.99 %; "
    "8 seeds: 2.55 / 2.29, 2.32 / 2.17), at 2-15 rad/s the 18.9 s window (1.88 / 1.83, "
    "1.78 / 1.68). The windows' random errors understate their actual errors by different "
    "factors (1.1-1.3 for mid windows, 1.5-2 for the longest, 2-3 for a short window within 6 "
    "periods of its low edge), so no weighting by eps alone picks the best window: p = 4, 8, "
    "selection of the min-eps window, eps-ratio and coherence thresholds, a consistency check "
    "against the longer windows and edge/length inflations of eps were all measured worse "
    "than that window at 0.5-2 rad/s (docs/method.md §4.2)"))
@pytest.mark.parametrize("method", ["direct", "jio"])
def test_composite_actual_error_no_worse_than_best_window_over_seeds(method) -> None:
    errs = _seed_mean_errors(method)
    for band, d in errs.items():
        print(f"{method} {band} rad/s: " + ", ".join(f"{k} {100 * v:.2f} %" for k, v in d.items()))
    for band, d in errs.items():
        best = min(v for k, v in d.items() if k != "composite")
        assert d["composite"] <= best, f"{band}: composite {d['composite']:.4f} > best window {best:.4f}"
