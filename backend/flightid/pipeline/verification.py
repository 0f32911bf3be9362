"""Pipeline stage: time-domain verification of each point model on its doublets (docs/method.md §9).

The doublets of the same test point and loading that excite the model's axis (pitch for
longitudinal; roll and yaw for lateral) are dissimilar to the sweeps used in the fit. Inputs are
the measured surfaces as perturbations from their mean over the first :data:`SETTLE_S` seconds
(the record starts in trim); outputs are the model outputs the record holds, corrected for the
sensor errors of the consistency checks like the responses were, as perturbations the same way.
:func:`flightid.identify.verify.verify` fits input biases and output shifts and gives J_rms.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from flightid.checks.corrections import SensorCorrections
from flightid.identify.verify import VerificationResult, verify
from flightid.linear.statespace import StateSpaceModel
from flightid.pipeline.common import DOUBLET_AXES, MAX_TIME_POINTS, Run, decimate_index

SETTLE_S: float = 0.5


def perturbations(record: Any, names: Sequence[str], corr: SensorCorrections | None = None
                  ) -> dict[str, np.ndarray]:
    """Channels minus their mean over the first :data:`SETTLE_S` s (sensor-corrected)."""
    t = record.time_s
    n0 = max(1, int(np.searchsorted(t, t[0] + SETTLE_S)))
    out = {}
    for n in names:
        x = np.asarray(record.channels[n], dtype=float)
        if corr is not None:
            x = corr.correct_signal(n, t, x)
        out[n] = x - x[:n0].mean()
    return out


def time_history(time_s: np.ndarray, measured: Mapping[str, np.ndarray],
                 simulated: Mapping[str, np.ndarray], inputs: Mapping[str, np.ndarray]
                 ) -> dict[str, Any]:
    """Decimated (<= :data:`MAX_TIME_POINTS`) measured vs model outputs and the inputs."""
    k = decimate_index(len(time_s), MAX_TIME_POINTS)
    return {"time_s": np.asarray(time_s)[k],
            "measured": {o: np.asarray(v)[k] for o, v in measured.items() if o in simulated},
            "model": {o: np.asarray(v)[k] for o, v in simulated.items()},
            "inputs": {i: np.asarray(v)[k] for i, v in inputs.items()}}


def verify_record(model: StateSpaceModel, record: Any, corr: SensorCorrections | None
                  ) -> tuple[VerificationResult, dict[str, Any]]:
    """VERIFY one record against ``model``; returns the result and its time history."""
    ins = perturbations(record, model.inputs)
    outs = perturbations(record, [o for o in model.outputs if o in record.channels], corr)
    res = verify(model, record.time_s, ins, outs)
    return res, time_history(record.time_s, outs, res.simulated, ins)


def doublets_for(run: Run, test_point: str, loading: str, axis: str) -> list[str]:
    return [n for n in run.select(test_point=test_point, maneuver="doublet",
                                  axes=DOUBLET_AXES[axis])
            if run.loading_of(n) == loading]


def verification_dict(model: StateSpaceModel, run: Run, names: Sequence[str],
                      corr: SensorCorrections | None) -> dict[str, Any]:
    """The ``verification`` entry of a point model: jrms per record, details, time histories."""
    jrms: dict[str, float] = {}
    details: dict[str, Any] = {}
    histories: dict[str, Any] = {}
    for n in names:
        missing = [i for i in model.inputs if i not in run.records[n].channels]
        if missing:
            details[n] = {"error": f"record lacks inputs {missing}"}
            continue
        res, hist = verify_record(model, run.records[n], corr)
        jrms[n] = res.jrms
        details[n] = res.to_dict()
        histories[n] = hist
    return {"jrms": jrms, "details": details, "time_histories": histories,
            "records": list(names)}
