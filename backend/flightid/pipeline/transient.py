"""Pipeline stage part: point models from transient records (docs/method.md §T1-T8).

Per test point and axis the method is chosen by :func:`flightid.identify.method.choose_method`
from the records of that axis and the ``method`` of its ``[[identification]]`` table (default
``auto``: sweeps or multisines of at least 20 s go to the frequency-response path, anything else
here). The records are the axis' doublets, 3-2-1-1s, multisteps, pulses and short sweeps of the
test point (validation records excluded); with three or more, the last one whose excited input
another record also excites is held out for the prediction diagnostic (docs/method.md §T6) and
the others are fitted together. The structure,
start values and default parameter status are those of the sweep path (Eqs. 7/8 on the
surfaces the records move, :func:`flightid.identify.defaults.default_parameters`); the fit is
Fourier-transform output error, then time-domain output error started from it
(:func:`flightid.identify.output_error.transient_fit`), or only the one requested. Sensor
corrections of the kinematic checks are not applied: the checks run on sweeps.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from flightid.checks.corrections import SensorCorrections
from flightid.errors import FlightIdError
from flightid.identify.defaults import default_parameters
from flightid.identify.derivid import PointModelResult
from flightid.identify.equation_error import STATE_CHANNELS
from flightid.identify.fourier import transient_record
from flightid.identify.method import MethodChoice, choose_method
from flightid.identify.output_error import output_error, transient_fit
from flightid.identify.structures import a_priori_start, lateral_structure, longitudinal_structure
from flightid.io.records import FREQUENCY_RESPONSE_MANEUVERS, TRANSIENT_MANEUVERS
from flightid.jsonutil import jsonable
from flightid.pipeline.checks import axis_channels, surfaces_present
from flightid.pipeline.common import SWEEP_AXES, Run
from flightid.pipeline.identification import default_outputs, model_dict, sensors_from_campaign
from flightid.results import PointModel, point_model

TRANSIENT_PATH = ("fourier_output_error", "output_error")
HOLD_OUT_MIN_RECORDS = 3
"""With this many transient records or more, the last one is kept out of the fit and predicted."""


def axis_records(run: Run, test_point: str, axis: str) -> list[str]:
    """Identification records of ``test_point`` whose axis feeds model ``axis``."""
    return [n for n in run.select(test_point=test_point, axes=SWEEP_AXES[axis], validation=False)
            if run.entries[n].maneuver in (*FREQUENCY_RESPONSE_MANEUVERS, *TRANSIENT_MANEUVERS)]


def axis_method(run: Run, test_point: str, axis: str, requested: str) -> MethodChoice | None:
    """The method for ``test_point`` / ``axis`` (None when it has no excitation record)."""
    names = axis_records(run, test_point, axis)
    if not names:
        return None
    return choose_method([run.records[n].duration_s for n in names],
                         [run.entries[n].maneuver for n in names], requested)


def transient_names(run: Run, test_point: str, axis: str) -> list[str]:
    """The records the transient path fits: everything but the sweeps long enough for the
    frequency-response path."""
    long_sweeps = set(run.sweeps(test_point))
    return [n for n in axis_records(run, test_point, axis) if n not in long_sweeps]


def fit_transient_axis(run: Run, test_point: str, axis: str, loading_name: str,
                       trim: Mapping[str, float], lss: Mapping[str, Any] | None,
                       choice: MethodChoice) -> tuple[PointModelResult, PointModel]:
    """The point model of one axis by the transient path and its ``point_models`` entry."""
    names = transient_names(run, test_point, axis)
    if not names:
        raise FlightIdError("no_transient_records", f"{test_point} {axis}: {choice.method} "
                            "requested but there is no doublet, multistep, pulse or short sweep",
                            field=test_point)
    recs = [run.records[n] for n in names]
    surf_all, _ = axis_channels(axis)
    inputs = surfaces_present(recs, surf_all)
    sensors = sensors_from_campaign(run)
    outputs = [o for o in default_outputs(axis, list(recs[0].channels), sensors)
               if all(o in r.channels for r in recs)]
    if not inputs or not outputs:
        raise FlightIdError("missing_channel", f"{test_point} {axis}: the records need moving "
                            f"surfaces ({', '.join(surf_all)}) and outputs", field=test_point)
    camp = run.campaign
    loading = camp.loadings[loading_name]
    geo = camp.aircraft.geometry
    build = longitudinal_structure if axis == "longitudinal" else lateral_structure
    structure = build(trim, inputs=inputs, outputs=outputs,
                      sensors={o: s for o, s in sensors.items() if o in outputs})
    start = a_priori_start(axis, trim, trim["qbar_psf"], loading.mass_slug,
                           (loading.ixx_slugft2, loading.iyy_slugft2, loading.izz_slugft2),
                           geo.wing_area_ft2, geo.span_ft, geo.chord_ft, inputs)
    spec = next((s for s in camp.identification if s.test_point == test_point
                 and s.axis == axis), None)
    d = default_parameters(structure, start, trim=trim, lss=lss, vane_lag_s=None, spec=spec)
    trs = [transient_record(n, r.time_s, r.channels, inputs, outputs,
                            maneuver=run.entries[n].maneuver) for n, r in zip(names, recs)]
    # held out: the last record whose excited input another record also excites (holding out
    # the only record that moves a surface, e.g. a flaperon injection, would leave its
    # derivatives undetermined in the fit)
    excited = [run.entries[n].excited_input for n in names]
    shared = [i for i, e in enumerate(excited) if e is not None and excited.count(e) > 1]
    k_held = shared[-1] if len(trs) >= HOLD_OUT_MIN_RECORDS and shared else None
    held = [trs[k_held]] if k_held is not None else []
    keep = [i for i in range(len(trs)) if i != k_held]
    fit = [trs[i] for i in keep]
    # the same fit records with the states' channels, for T2 start values (docs/method.md §T2)
    state_ch = [STATE_CHANNELS[x][0] for x in structure.states]
    states = [transient_record(names[i], recs[i].time_s, recs[i].channels, inputs, state_ch)
              for i in keep if all(c in recs[i].channels for c in state_ch)]
    if choice.method == "output_error":
        result = output_error(structure, fit, d.parameters, validation=held)
    else:
        r3, r4 = transient_fit(structure, fit, d.parameters, validation=held,
                               state_records=states if len(states) == len(fit) else ())
        result = r4 if r4 is not None else r3
    pm = model_dict(run, test_point, axis, loading_name, trim, result, d.config,
                    SensorCorrections(), records=[r.name for r in fit])
    pm["method_reason"] = choice.reason
    pm["held_out_records"] = [r.name for r in held]
    return result, point_model(jsonable(pm), where=str(pm["id"]))
