"""The fit band rule (docs/method.md §7): first to last coherent run, dips inside weighted 0."""

from __future__ import annotations

import numpy as np
import pytest

from flightid.identify.band import MIN_BAND_RATIO, band_coherence, band_problem, fit_band
from flightid.identify.derivid import ResponseData, fit_point_model
from flightid.identify.structures import TABLE2_LONGITUDINAL, TABLE2_TRIM, longitudinal_structure

W = np.geomspace(0.1, 30.0, 300)


def test_band_spans_a_notch_inside_and_ignores_short_runs() -> None:
    g2 = np.full(W.size, 0.9)
    g2[(W > 2.0) & (W < 2.4)] = 0.2          # notch inside: kept, weighted 0
    g2[W < 0.3] = 0.3                         # low end incoherent
    g2[(W > 0.12) & (W < 0.125)] = 0.95       # a few stray points: not a run
    g2[W > 20.0] = 0.4
    lo, hi = fit_band(W, g2)
    assert lo == pytest.approx(W[W >= 0.3][0]) and hi == pytest.approx(W[W <= 20.0][-1])
    masked = band_coherence(g2)
    assert np.all(masked[(W > 2.0) & (W < 2.4)] == 0.0) and np.all(masked[g2 >= 0.6] == g2[g2 >= 0.6])


def test_no_band_and_narrow_band() -> None:
    assert fit_band(W, np.full(W.size, 0.5)) is None
    assert band_problem(None) == "no coherent band"
    assert band_problem((1.0, 1.0 * MIN_BAND_RATIO * 0.99)).startswith("coherent band 1.00")
    assert band_problem((1.0, 3.0)) is None


def test_the_library_default_is_the_pipeline_rule() -> None:
    """A notebook fit without bands uses the same band and weights as run_pipeline passes."""
    s = longitudinal_structure(TABLE2_TRIM, inputs=("de",), outputs=("q",))
    truth = s.build({k: TABLE2_LONGITUDINAL.get(k, 0.0) for k in s.parameter_names})
    h = truth.frequency_response(W, "q", "de")
    g2 = np.where((W > 2.0) & (W < 2.4), 0.2, 0.9)
    g2[W > 12.0] = 0.3
    implicit = fit_point_model(s, [ResponseData("q", "de", W, h, g2)],
                               start=TABLE2_LONGITUDINAL, config={"free": ["Mq", "Mde", "Zw"]})
    explicit = fit_point_model(s, [ResponseData("q", "de", W, h, band_coherence(g2),
                                                fit_band(W, g2))],
                               start=TABLE2_LONGITUDINAL, config={"free": ["Mq", "Mde", "Zw"]})
    assert implicit.costs[0].band_radps == explicit.costs[0].band_radps
    assert implicit.costs[0].band_radps[1] == pytest.approx(W[W <= 12.0][-1])
    for k in ("Mq", "Mde", "Zw"):
        assert implicit.values[k] == explicit.values[k]
