"""Default parameter status of the Eq. 7/8 structures (docs/method.md §8).

What is free, fixed or constrained before the structure determination of docs/method.md §8.6
(:func:`flightid.identify.derivid.determine_structure`) removes what the data do not support.
A manifest ``[[identification]]`` table overrides any of it.

* Sensor delays are physics the data may not resolve: the vane's Pade delay (``tau_alpha``,
  ``tau_beta``) is free, started at the vane lag of the kinematic checks (or
  :data:`DEFAULT_VANE_LAG_S`), and one that fails a guideline is fixed at its start value, never
  eliminated (``fix_instead``).
* Input delays of measured surfaces are fixed at 0: the surface positions are measured, so the
  actuator is outside the model.
* Longitudinal: Xu, Zu, Mu are **constrained** by Eq. 11 from the LSS trim gradients; without LSS
  data ``Zu = -2 g/U0`` is fixed (the level-flight lift balance) and Xu, Mu are fixed at 0. Mw
  is kept through the structure determination when it enters the Mu constraint: eliminating it
  would move Mu by Mw dw/du (23 % of Mu at 200 KIAS on the synthetic campaign).
* Every other derivative is free.

Examples
--------
>>> from flightid.identify.structures import TABLE2_TRIM, longitudinal_structure
>>> s = longitudinal_structure(TABLE2_TRIM, inputs=("de",), outputs=("q", "az", "alpha"))
>>> trim = {"U0": TABLE2_TRIM.U0_ftps}
>>> d = default_parameters(s, {}, trim=trim, lss=None, vane_lag_s=0.05)
>>> d.parameters.status["tau_de"], d.parameters.status["tau_alpha"], d.parameters.status["Zu"]
('fixed', 'free', 'fixed')
>>> round(d.parameters.values["Zu"], 4), d.fix_instead
(-0.0955, {'tau_alpha': 0.05})
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

from flightid.conventions import G_FTPS2
from flightid.identify.structures import ModelStructure, ParameterSet, parameter_set

SENSOR_DELAYS: Mapping[str, str] = {"longitudinal": "tau_alpha", "lateral": "tau_beta"}
"""The Pade vane delay of each axis (its name prefix)."""
DEFAULT_VANE_LAG_S: float = 0.03
"""Start value of a vane delay when the checks measured no lag (s)."""


@dataclass(frozen=True, kw_only=True)
class StructureDefaults:
    """What :func:`default_parameters` decides: the parameter set to start the structure
    determination from, the identification table it came from (``config``), the parameters to
    fix rather than eliminate (``fix_instead``, name -> value) and those to keep (``keep``)."""

    parameters: ParameterSet
    config: dict[str, Any]
    fix_instead: dict[str, float]
    keep: list[str]


def default_config(axis: str, structure: ModelStructure, trim: Mapping[str, float],
                   lss: Mapping[str, Any] | None) -> dict[str, Any]:
    """The default status (module docstring) as a manifest-like identification table; ``trim``
    needs ``U0`` (ft/s), ``lss`` is the LSS stage's result with its Eq. 11 ``constraints``."""
    names = set(structure.parameter_names)
    fixed: dict[str, float] = {}
    constraints: list[dict[str, Any]] = []
    for n in names:
        if n.startswith("tau_") and n != SENSOR_DELAYS[axis]:
            fixed[n] = 0.0
    if axis == "longitudinal":
        if lss and lss.get("constraints"):
            for c in lss["constraints"]:
                eq = {k: v for k, v in c["equation"].items() if k == "c0" or k in names}
                constraints.append({"parameter": c["parameter"], "equation": eq})
        else:
            fixed.update({"Zu": -2.0 * G_FTPS2 / trim["U0"], "Xu": 0.0, "Mu": 0.0})
    return {"fixed": fixed, "constraints": constraints}


def merge_config(default: Mapping[str, Any], spec: Any) -> dict[str, Any]:
    """``default`` with a manifest ``[[identification]]`` spec
    (:class:`flightid.io.campaign.IdentificationSpec`) applied on top: a parameter the spec
    names takes the spec's status only."""
    cfg: dict[str, Any] = {"fixed": dict(default.get("fixed", {})),
                           "constraints": list(default.get("constraints", [])), "eliminated": []}
    if spec is None:
        return cfg
    named = set(spec.fixed) | set(spec.eliminated) | set(spec.free) | \
        {c.get("parameter") for c in spec.constraints}
    cfg["fixed"] = {k: v for k, v in cfg["fixed"].items() if k not in named}
    cfg["constraints"] = [c for c in cfg["constraints"] if c["parameter"] not in named]
    cfg["fixed"].update(spec.fixed)
    cfg["eliminated"] = list(spec.eliminated)
    cfg["constraints"] += [{"parameter": c["parameter"], "equation": dict(c["equation"])}
                           for c in spec.constraints if "equation" in c]
    if spec.free:
        cfg["free"] = list(spec.free)
    return cfg


def default_parameters(structure: ModelStructure, start: dict[str, float], *,
                       trim: Mapping[str, float], lss: Mapping[str, Any] | None,
                       vane_lag_s: float | None, spec: Any = None) -> StructureDefaults:
    """The default parameter status of ``structure`` (module docstring) with ``spec`` on top.

    ``start`` (a priori values) gains the delays' start values in place: the vane delay at
    ``vane_lag_s`` (else :data:`DEFAULT_VANE_LAG_S`), input delays at 0.
    """
    axis = structure.axis or "longitudinal"
    vane = SENSOR_DELAYS[axis]
    for name in structure.parameter_names:
        if name.startswith("tau_") and name not in start:
            start[name] = (vane_lag_s or DEFAULT_VANE_LAG_S) if name.startswith(vane) else 0.0
    cfg = merge_config(default_config(axis, structure, trim, lss), spec)
    ps = parameter_set(structure, start, cfg)
    for name in structure.parameter_names:  # Pade sensor delays are identified by default
        if (name.startswith(vane) and ps.status[name] == "fixed" and name not in cfg["fixed"]
                and "free" not in cfg):
            ps = ps.with_status(name, "free")
    protect = {n: float(ps.values[n]) for n in structure.parameter_names
               if n.startswith(vane) and ps.status[n] == "free"}
    keep = [n for n in ("Mw",) if any(n in c.coefficients for c in ps.constraints.values())]
    return StructureDefaults(parameters=ps, config=cfg, fix_instead=protect, keep=keep)
