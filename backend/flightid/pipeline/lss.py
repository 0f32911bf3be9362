"""Pipeline stage: longitudinal static stability (LSS) trim gradients (docs/method.md §10, Fig. 15).

Stabilized segments come from the manifest (``lss_windows_s`` of the LSS record) or, without
them, from :func:`flightid.identify.lss.find_stabilized_segments`. Each segment is averaged (the
vane angle divided by the alpha scale factor of the consistency checks); straight lines over the
body-x velocity give the gradients with their standard errors, and Eq. 11 gives the constraint
equations of Xu, Zu and Mu for the identification, in its specific-force form when the record
has ax, az and q (:func:`flightid.identify.lss.speed_derivative_constraints`): on the synthetic
campaign the "stabilized" windows still hold load factors of 0.77-1.12 g and climb angles of
+-1-2 deg (TP3), which put the theta-gradient form of Eq. 11 off by factors of several (Xu -390 %,
Zu +160 % at TP3); the specific-force form over all samples, density-referred, evaluated with the
truth derivatives gives Xu, Zu, Mu within 10 % at TP1, TP3, TP3L. The segment means are kept for
Fig. 15 (``points``); the gradients' standard errors treat samples as independent, so they are
optimistic. Thrust is along body x through the cg
(``flightid.conventions``), so ``Xdt = 1/m`` and ``Zdt = Mdt = 0`` enter the equations as known
values: the ``dT`` gradient goes into the constants of the constraints.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np
from numpy.typing import NDArray

from flightid.conventions import DEG
from flightid.errors import FlightIdError
from flightid.identify.lss import (
    Segment,
    average_segments,
    find_stabilized_segments,
    specific_force_signals,
    speed_derivative_constraints,
    trim_gradients,
)
from flightid.pipeline.common import Run

LSS_CHANNELS: tuple[str, ...] = ("vtas", "alpha", "theta", "de", "df", "dT")


def lss_for_point(run: Run, test_point: str, trim: Mapping[str, float], mass_slug: float,
                  alpha_scale: float = 1.0) -> dict[str, Any] | None:
    """LSS result of one test point: points, gradients, constraints (None without LSS data)."""
    names = run.select(test_point=test_point, maneuver="lss")
    if not names:
        return None
    name = names[0]
    rec, entry = run.records[name], run.entries[name]
    t = rec.time_s
    windows = entry.extra.get("lss_windows_s")
    if windows:
        segs = [Segment(float(a), float(b)) for a, b in windows]
        found = "manifest"
    else:
        segs = find_stabilized_segments(t, {"airspeed": rec["vtas"], "alpha": rec["alpha"],
                                            "theta": rec["theta"]})
        found = "detected"
    if len(segs) < 2:
        raise FlightIdError("lss_points", f"LSS record {name!r} has {len(segs)} stabilized "
                            "segments; gradients need at least two", file=name)
    sig = {c: rec[c] for c in LSS_CHANNELS if c in rec.channels}
    means = average_segments(t, sig, segs)
    alpha = means["alpha"] / alpha_scale
    controls: dict[str, NDArray[np.float64]] = {c: means[c] for c in ("de", "df", "dT") if c in means}
    form = "stabilized (theta gradient)"
    if all(c in rec.channels for c in ("ax", "az", "q", "h")):
        # equation error over every sample of the record (segments and the moves between
        # them): the specific-force equations hold at every instant, and the moves add speed
        # range; forces referred to one density (specific_force_signals)
        sf = specific_force_signals(t, rec.channels, mass_slug, alpha_scale)
        grads = trim_gradients(sf["airspeed"], sf["alpha"], sf["theta"],
                               {c: sf[c] for c in ("de", "df", "dT") if c in sf},
                               {c: sf[c] for c in ("ax", "az", "q", "qdot")})
        form = "specific force, all samples, density-referred"
    else:
        grads = trim_gradients(means["vtas"], alpha, means["theta"], controls)
    cons = speed_derivative_constraints(grads, trim, inputs=tuple(k for k in controls if k != "dT"))
    # thrust along body x: Xdt = 1/m, Zdt = Mdt = 0 (known); its gradient moves into c0
    if "dT" in grads:
        for c in cons:
            if c["parameter"] == "Xu":
                c["equation"]["c0"] -= grads["dT"].slope / mass_slug
    u = means["vtas"] * np.cos(alpha * DEG)
    return {
        "record": name, "segments_from": found,
        "segments_s": [[s.start_s, s.end_s] for s in segs],
        "form": form,
        "points": [{"vtas_ftps": float(means["vtas"][i]), "u_ftps": float(u[i]),
                    "w_ftps": float(means["vtas"][i] * np.sin(alpha[i] * DEG)),
                    "alpha_deg": float(alpha[i]), "theta_deg": float(means["theta"][i]),

                    **{f"{k}_{'lbf' if k == 'dT' else 'deg'}": float(v[i])
                       for k, v in controls.items()}} for i in range(len(segs))],
        "gradients": {k: {"slope": g.slope, "slope_stderr": g.slope_stderr,
                          "intercept": g.intercept,
                          "units": {"w": "(ft/s)/(ft/s)", "dT": "lbf/(ft/s)",
                                    "ax": "(ft/s^2)/(ft/s)", "az": "(ft/s^2)/(ft/s)",
                                    "q": "(deg/s)/(ft/s)", "qdot": "(deg/s^2)/(ft/s)"
                                    }.get(k, "deg/(ft/s)")}
                      for k, g in grads.items()},
        "constraints": cons,
        "thrust": {"Xdt": 1.0 / mass_slug, "Zdt": 0.0, "Mdt": 0.0,
                   "note": "thrust along body x through the cg"},
    }
