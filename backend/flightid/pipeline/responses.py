"""Pipeline stage: bare-airframe frequency responses per test point and axis (docs/method.md §2-5).

All sweeps of one test point that excite an axis are one flowpath (their spectra are pooled, so
every reference has power). The method (:func:`choose_response_method`): ``jio`` (T_yu = T_yr T_ur^-1 with
the pilot inceptors and injected excitations as references) when there are as many references
as surfaces, else ``conditioned`` (MISO) or ``direct`` (SISO); the correlation report's
recommendation (:mod:`flightid.checks.correlation`) is kept in the reason. Sweeps start and end
at trim, so their ends are padded and the longest window is the whole record
(:func:`flightid.spectral.flowpath_spectra`).
For the dashboard (Figs. 12-13) the stage also keeps, for one response per axis, the single-window
responses next to the composite and the direct (SISO) estimate next to the chosen one.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from flightid.pipeline.checks import axis_channels, references_present, surfaces_present
from flightid.pipeline.common import SWEEP_AXES, Run, curve
from flightid.spectral import flowpath_spectra, responses_from_spectra
from flightid.spectral.composite import pair_coherences
from flightid.spectral.conditioning import recommend_method
from flightid.spectral.response import FrequencyResponse

BAND_RADPS: tuple[float, float] = (0.3, 20.0)
OVERVIEW_POINTS: int = 60
"""Points per curve in the per-axis overview (the fitted ones are in the point models)."""
FIGURE_PAIRS: Mapping[str, tuple[str, str]] = {"longitudinal": ("q", "de"),
                                               "lateral": ("p", "da")}


@dataclass(frozen=True)
class AxisResponses:
    """The responses of one test point and axis, with the method used and why."""

    test_point: str
    axis: str
    surfaces: tuple[str, ...]
    references: tuple[str, ...]
    outputs: tuple[str, ...]
    method: str
    reason: str
    responses: dict[tuple[str, str], FrequencyResponse]
    records: tuple[str, ...]
    spectra: tuple[Any, ...] = ()
    max_average_coherence: float = 0.0
    """Largest band-average composite coherence between the surfaces (pooled sweeps)."""


def choose_response_method(recommendation: str | None, reason: str, surfaces: Sequence[str],
                           references: Sequence[str]) -> tuple[str, str]:
    """(method, reason). Closed loop with at least as many references as surfaces: JIO, whatever
    the correlation rule (:func:`flightid.spectral.conditioning.recommend_method`) says, because
    only JIO is unbiased by what the loop feeds back (turbulence, the vane noise the FCS sees):
    on the synthetic campaign the conditioned lateral responses put the Dutch roll peak low and
    Nr 10-15 % too large. Fewer references: conditioned for several surfaces (the point models
    fit every surface's response together, and a SISO estimate credits one surface with what
    the others did), direct for one."""
    if references and len(references) >= len(surfaces):
        rule = f"; rule: {recommendation}" if recommendation else ""
        return "jio", (f"{len(references)} references for {len(surfaces)} surfaces (closed loop)"
                       f"{rule}: {reason}")
    if len(surfaces) == 1:
        return "direct", "one surface, no references"
    if recommendation == "jio":
        return "conditioned", (f"{reason}; only {len(references)} references for "
                               f"{len(surfaces)} surfaces")
    return "conditioned", f"{reason} (rule: {recommendation}; several surfaces: conditioned)"


def axis_responses(run: Run, test_point: str, axis: str, outputs: Sequence[str]
                   ) -> AxisResponses | None:
    """Composite responses of ``outputs`` to the axis surfaces (None without sweeps)."""
    names = [n for n in run.sweeps(test_point)
             if run.entries[n].axis in SWEEP_AXES[axis]]
    recs = [run.records[n] for n in names]
    if not recs:
        return None
    surf_all, ref_all = axis_channels(axis)
    surf = surfaces_present(recs, surf_all)
    refs = references_present(recs, ref_all)
    outs = [o for o in outputs if all(o in r.channels for r in recs)]
    if not surf or not outs:
        return None
    spectra = flowpath_spectra(recs, None, list(dict.fromkeys(surf + outs + refs)),
                               band_radps=BAND_RADPS)
    top = 0.0
    if len(surf) > 1:
        _, coh, _ = pair_coherences(spectra, surf)
        top = max(float(np.mean(v)) for v in coh.values())
        rec, _, why = recommend_method(top, bool(refs))
    else:
        rec, why = None, "one surface"
    method, reason = choose_response_method(rec, why, surf, refs)
    fr = responses_from_spectra(spectra, surf, outs, references=refs if method == "jio" else (),
                                method=method)
    return AxisResponses(test_point, axis, tuple(surf), tuple(refs), tuple(outs), method, reason,
                         fr, tuple(names), tuple(spectra), top)


def figure_data(run: Run, ar: AxisResponses) -> dict[str, Any]:
    """Figs. 12-13 data for the axis' figure pair: windows vs composite, direct vs chosen."""
    out_name, in_name = FIGURE_PAIRS[ar.axis]
    if (out_name, in_name) not in ar.responses:
        out_name, in_name = next(iter(ar.responses))
    direct = responses_from_spectra(ar.spectra, [in_name], [out_name],
                                    method="direct")[(out_name, in_name)]
    # the single windows by the composite's own method, so the overlay compares like with like
    chosen = responses_from_spectra(ar.spectra, list(ar.surfaces), [out_name],
                                    references=ar.references if ar.method == "jio" else (),
                                    method=ar.method, keep_windows=True)[(out_name, in_name)]
    windows = [{"window_s": float(t), **curve(r.freq_radps, r.response, r.coherence)}
               for t, r in zip(chosen.windows_s, chosen.window_responses)]
    chosen = ar.responses[(out_name, in_name)]
    return {"pair": f"{out_name}/{in_name}", "windows": windows,
            "composite_direct": curve(direct.freq_radps, direct.response, direct.coherence),
            "chosen_method": ar.method,
            "composite": curve(chosen.freq_radps, chosen.response, chosen.coherence)}


def responses_dict(run: Run, ar: AxisResponses) -> dict[str, Any]:
    """The ``frequency_responses[tp][axis]`` entry of results.json."""
    try:
        fig = figure_data(run, ar)
    except Exception as err:  # the figure is a by-product; never let it stop the pipeline
        fig = {"error": str(err)}
    return {"method": ar.method, "reason": ar.reason,
            "max_average_coherence": ar.max_average_coherence, "surfaces": list(ar.surfaces),
            "references": list(ar.references), "outputs": list(ar.outputs),
            "records": list(ar.records),
            "responses": {f"{o}/{i}": curve(r.freq_radps, r.response, r.coherence,
                                            max_points=OVERVIEW_POINTS)
                          for (o, i), r in ar.responses.items()},
            "figures": fig}


def replace_response(r: FrequencyResponse, response: Any) -> FrequencyResponse:
    from dataclasses import replace
    return replace(r, response=np.asarray(response, dtype=complex))
