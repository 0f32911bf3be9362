"""Model structures for DERIVID-like identification: Eqs. 7 and 8 of the paper, declaratively.

A :class:`ModelStructure` says where each named parameter enters the general model of
docs/method.md §8.1 (``M xdot = F x + G u(t - tau)``, ``y = H0 x + H1 xdot``, Pade sensor delays) and
which entries are fixed numbers (kinematics and gravity from the trim). Every matrix entry is
``fixed + sum_i coef * theta_i``: the model is linear in its parameters except the delays.
Users may declare their own structure with :class:`Entry` lists; :func:`longitudinal_structure`
and :func:`lateral_structure` build Eqs. 7 and 8 for the surfaces and sensors a campaign has.

Units (the paper's Table 2 convention, ``flightid.conventions``)
    states u, w, v in ft/s, q, p, r in rad/s, theta, phi in rad; inputs: surfaces in deg, dT in
    lbf. So ``Mde`` is rad/s^2 per deg and ``Zw`` 1/s. Outputs are in the units of the measured
    frequency responses: q, p, r in deg/s, alpha, beta, theta, phi in deg (the output matrix
    carries the 57.2958 factors: the state q is rad/s but the q/de response is (deg/s)/deg), u, w,
    v in ft/s, ax, ay, az and udot, wdot, vdot in ft/s^2.

Outputs (perturbations about the trim U0, W0, Theta0; g = 32.174 ft/s^2)
    ``ax = udot + W0 q + g cos(Theta0) theta`` (= Xu u + Xw w + Xq q + X_d d, Eq. 7),
    ``az = wdot - U0 q + g sin(Theta0) theta``, ``ay = vdot - W0 p + U0 r - g cos(Theta0) phi``,
    ``alpha = (U0 w - W0 u)/V0^2`` (the exact linearization of atan(w/u); the paper's 1/U0 is
    its W0 = 0 form), ``beta = v/V0``. A sensor at ``(x, y, z)`` ft from the cg (x forward,
    z down) adds the linear lever-arm terms of docs/method.md §1 item 3: ``ax_s = ax + z qdot``,
    ``az_s = az - x qdot``, ``ay_s = ay + x rdot - z pdot``; vanes see ``u + z q``, ``w - x q``,
    ``v + x r - z p``. Duplicate sensors (``az2``, ``ax2``) are outputs with their own
    :class:`Sensor`.

Parameter names: axis letter + the input name in lower case (``Xde``, ``Zdf``, ``Mdt`` for input
``dT``), input delays ``tau_de``, ``tau_dt``; Pade sensor delays ``tau_<output>`` (``tau_alpha``,
``tau_beta``). L and N are primed (M = identity).
"""

from __future__ import annotations

from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass, field, replace
from functools import cached_property
from typing import Any, Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray

from flightid.conventions import DEG, G_FTPS2
from flightid.errors import FlightIdError
from flightid.linear.modes import Axis
from flightid.linear.statespace import StateSpaceModel

R2D: float = 1.0 / DEG
"""57.2958 deg per rad: the factor in the output rows of angle outputs."""

MATRICES = ("M", "F", "G", "H0", "H1", "delay", "pade")
"""Where an entry can go: the five matrices, an input delay (col = input), a Pade output delay
(row = output)."""

Status = Literal["free", "fixed", "eliminated", "constrained", "at_bound"]
"""``at_bound``: a free parameter that converged to the bound of its range (a delay at 0 s); it
is then fixed there (:func:`fix_at_bounds`) and reported as such, with no bound of its own."""

AT_BOUND_S: float = 1e-4
"""A delay (``tau_*``, s) below this after a fit is at its bound 0: a hundredth of a 64 Hz frame,
far below what any record resolves."""


@dataclass(frozen=True)
class Entry:
    """One entry of a model matrix: ``matrix[row, col] += coef * value``.

    Rows of M, F, G are states; rows of H0, H1 and ``pade`` are outputs; columns of M, F, H0, H1
    are states, of G and ``delay`` inputs. ``delay`` ignores ``row``, ``pade`` ignores ``col``.
    """

    matrix: str
    row: str = ""
    col: str = ""
    coef: float = 1.0


@dataclass(frozen=True)
class ReferenceTrim:
    """Trim the perturbation model is written about: body velocities (ft/s), pitch angle (rad)."""

    U0_ftps: float
    W0_ftps: float
    Theta0_rad: float

    @property
    def V0_ftps(self) -> float:
        return float(np.hypot(self.U0_ftps, self.W0_ftps))


def reference_trim(trim: Any) -> ReferenceTrim:
    """A :class:`ReferenceTrim` from itself, a mapping or an object with ``U0``, ``W0``,
    ``Theta0`` (ft/s, ft/s, rad), e.g. ``LinearAirframe.longitudinal``."""
    if isinstance(trim, ReferenceTrim):
        return trim
    get: Callable[[str], Any] = (trim.get if isinstance(trim, Mapping)
                                 else lambda k: getattr(trim, k, None))
    try:
        return ReferenceTrim(float(get("U0")), float(get("W0")), float(get("Theta0")))
    except (TypeError, ValueError):
        raise FlightIdError("trim_missing", "trim needs U0 and W0 (ft/s) and Theta0 (rad)",
                            field="trim") from None


@dataclass(frozen=True)
class Sensor:
    """A measured output: its ``kind`` (q, alpha, ax, ...) and location (ft from the cg)."""

    kind: str
    x_ft: float = 0.0
    y_ft: float = 0.0
    z_ft: float = 0.0


@dataclass(frozen=True, eq=False)
class ModelStructure:
    """Where each parameter enters the general model; ``fixed`` entries are constants.

    M starts as the identity; all other matrices start at zero.
    """

    name: str
    states: tuple[str, ...]
    inputs: tuple[str, ...]
    outputs: tuple[str, ...]
    parameters: Mapping[str, tuple[Entry, ...]]
    fixed: tuple[Entry, ...] = ()
    axis: Axis | None = None
    """"longitudinal" or "lateral" for mode naming, None otherwise."""

    def __post_init__(self) -> None:
        for e in [e for es in self.parameters.values() for e in es] + list(self.fixed):
            self._slot(e)

    @property
    def parameter_names(self) -> tuple[str, ...]:
        return tuple(self.parameters)

    def _slot(self, e: Entry) -> tuple[int, int, int]:
        """(matrix number, row, column) of an entry; raises for unknown names."""
        rows = {"M": self.states, "F": self.states, "G": self.states, "H0": self.outputs,
                "H1": self.outputs, "delay": ("",), "pade": self.outputs}
        cols = {"M": self.states, "F": self.states, "G": self.inputs, "H0": self.states,
                "H1": self.states, "delay": self.inputs, "pade": ("",)}
        if e.matrix not in rows:
            raise FlightIdError("structure_entry", f"unknown matrix {e.matrix!r} (use one of "
                                f"{MATRICES})", field=self.name)
        r = "" if e.matrix == "delay" else e.row
        c = "" if e.matrix == "pade" else e.col
        if r not in rows[e.matrix] or c not in cols[e.matrix]:
            raise FlightIdError("structure_entry", f"entry {e.matrix}[{e.row!r}, {e.col!r}] names "
                                f"no row/column of structure {self.name!r}", field=self.name)
        return MATRICES.index(e.matrix), rows[e.matrix].index(r), cols[e.matrix].index(c)

    @cached_property
    def _layout(self) -> tuple[list[tuple[int, int]], list[int], NDArray[np.float64], NDArray[np.float64]]:
        n, m, p = len(self.states), len(self.inputs), len(self.outputs)
        shapes = [(n, n), (n, n), (n, m), (p, n), (p, n), (1, m), (p, 1)]
        offsets = list(np.cumsum([0] + [a * b for a, b in shapes]))
        size = offsets[-1]

        def flat(e: Entry) -> int:
            k, i, j = self._slot(e)
            return offsets[k] + i * shapes[k][1] + j

        base = np.zeros(size)
        base[np.arange(n) * (n + 1)] = 1.0  # M = I
        for e in self.fixed:
            base[flat(e)] += e.coef
        E = np.zeros((size, len(self.parameters)))
        for j, entries in enumerate(self.parameters.values()):
            for e in entries:
                E[flat(e), j] += e.coef
        return shapes, offsets, base, E

    def build(self, values: Mapping[str, float]) -> StateSpaceModel:
        """The :class:`StateSpaceModel` for parameter ``values``: every parameter named, except
        delays (``tau_*``), which default to 0; extra names are ignored."""
        values = {**{k: 0.0 for k in self.parameters if k.startswith("tau_")}, **values}
        missing = [k for k in self.parameters if k not in values]
        if missing:
            raise FlightIdError("parameter_missing", f"no value for parameters {missing}",
                                field=missing[0])
        return self.build_vector(np.array([values[k] for k in self.parameters], dtype=float))

    def build_vector(self, theta: ArrayLike) -> StateSpaceModel:
        """As :meth:`build` with values in :attr:`parameter_names` order."""
        shapes, offsets, base, E = self._layout
        v = base + E @ np.asarray(theta, dtype=float)
        mats = [v[offsets[k]:offsets[k + 1]].reshape(shapes[k]) for k in range(len(shapes))]
        M, F, G, H0, H1, delay, pade = mats
        return StateSpaceModel(M, F, G, H0, H1, self.states, self.inputs, self.outputs,
                               input_delay_s=delay.ravel(), output_pade_s=pade.ravel())

    def with_outputs(self, outputs: Sequence[str]) -> ModelStructure:
        """The same structure keeping only ``outputs`` (fixed entries of other outputs dropped)."""
        unknown = [o for o in outputs if o not in self.outputs]
        if unknown:
            raise FlightIdError("unknown_output", f"structure {self.name!r} has no outputs "
                                f"{unknown}", channel=unknown[0])
        out_rows = {"H0", "H1", "pade"}

        def keep(e: Entry) -> bool:
            return e.matrix not in out_rows or e.row in outputs

        params = {k: tuple(e for e in es if keep(e)) for k, es in self.parameters.items()}
        params = {k: es for k, es in params.items() if es}
        return replace(self, outputs=tuple(outputs), parameters=params,
                       fixed=tuple(e for e in self.fixed if keep(e)))


def structure_from_dict(d: Mapping[str, Any]) -> ModelStructure:
    """A user structure from a manifest-like table::

        {"name": "pitch", "states": ["q"], "inputs": ["de"], "outputs": ["q"], "axis": None,
         "parameters": {"Mq": [["F", "q", "q"]], "Mde": [["G", "q", "de", 1.0]]},
         "fixed": [["H0", "q", "q", 57.29578]]}

    Each entry is ``[matrix, row, col]`` or ``[matrix, row, col, coef]`` (see :class:`Entry`).
    """
    try:
        params = {k: tuple(Entry(*e) for e in es) for k, es in dict(d["parameters"]).items()}
        return ModelStructure(str(d["name"]), tuple(d["states"]), tuple(d["inputs"]),
                              tuple(d["outputs"]), params,
                              tuple(Entry(*e) for e in d.get("fixed", [])), d.get("axis"))
    except (KeyError, TypeError) as err:
        raise FlightIdError("structure_form", f"a structure needs name, states, inputs, outputs "
                            f"and parameters = {{name = [[matrix, row, col, coef]]}} ({err})",
                            field="structure") from None


# --------------------------------------------------------------------------- Eqs. 7 and 8
LONGITUDINAL_OUTPUTS = ("q", "alpha", "ax", "az", "udot", "wdot", "theta")
LATERAL_OUTPUTS = ("p", "r", "ay", "beta", "phi", "vdot")
_KINDS = {"longitudinal": {"q", "alpha", "ax", "az", "udot", "wdot", "theta", "u", "w"},
          "lateral": {"p", "r", "ay", "beta", "phi", "vdot", "v"}}


def derivative_name(axis_letter: str, input_name: str) -> str:
    """``Xde`` for ("X", "de"); ``Mdt`` for ("M", "dT")."""
    return axis_letter + input_name.lower()


_ROW_UNIT = {"X": "ft/s^2", "Y": "ft/s^2", "Z": "ft/s^2", "L": "rad/s^2", "M": "rad/s^2",
             "N": "rad/s^2"}
_STATE_UNIT = {"u": "ft/s", "v": "ft/s", "w": "ft/s", "p": "rad/s", "q": "rad/s", "r": "rad/s"}


def parameter_unit(name: str) -> str:
    """Unit of an Eq. 7/8 parameter in this module's convention: ``Xu``, ``Mq`` "1/s", ``Mw``
    "rad/s^2/(ft/s)", ``Xq`` "ft/s^2/(rad/s)", ``Mde`` "rad/s^2/deg", ``Xdt`` "ft/s^2/lbf",
    delays "s"; "" for a name outside that pattern (a user structure's own parameter)."""
    if name.startswith("tau_"):
        return "s"
    row, col = name[:1], name[1:]
    if row not in _ROW_UNIT:
        return ""
    if col in _STATE_UNIT:
        r, c = _ROW_UNIT[row], _STATE_UNIT[col]
        return "1/s" if r.split("/")[0] == c.split("/")[0] else f"{r}/({c})"
    if col == "dt":
        return f"{_ROW_UNIT[row]}/lbf"
    if len(col) == 2 and col.startswith("d"):
        return f"{_ROW_UNIT[row]}/deg"
    return ""


def _sensors(outputs: Sequence[str], sensors: Mapping[str, Sensor] | None, axis: str
             ) -> dict[str, Sensor]:
    sensors = dict(sensors or {})
    out = {}
    for o in outputs:
        s = sensors.get(o, Sensor(o))
        if s.kind not in _KINDS[axis]:
            raise FlightIdError("unknown_sensor", f"output {o!r} of kind {s.kind!r} is not a "
                                f"{axis} output (kinds {sorted(_KINDS[axis])}); declare its "
                                "Sensor(kind=..., x_ft=...)", channel=o)
        out[o] = s
    return out


def _unique(names: Iterable[str], what: str) -> tuple[str, ...]:
    names = tuple(names)
    if len(set(names)) != len(names) or not names:
        raise FlightIdError("structure_names", f"{what} must be non-empty and unique: {names}")
    return names


def longitudinal_structure(trim: Any, inputs: Sequence[str] = ("de", "df", "dT"),
                           outputs: Sequence[str] = LONGITUDINAL_OUTPUTS,
                           sensors: Mapping[str, Sensor] | None = None) -> ModelStructure:
    """The longitudinal model structure of Eq. 7 (docs/method.md §8.1).

    States (u, w, q, theta); parameters: the derivatives Xu..Mq, X/Z/M of each input, an input
    delay ``tau_<input>`` per input and a Pade delay ``tau_<output>`` on each alpha-kind output.
    The kinematic terms (gravity, trim velocities) and the sensor equations are fixed by the trim.

    Parameters
    ----------
    trim : ReferenceTrim or mapping or object
        The reference trim: ``U0_ftps``, ``W0_ftps``, ``Theta0_rad`` (or what
        :func:`reference_trim` accepts: ``vtas_ftps``, ``alpha_deg``, ``theta_deg``).
    inputs : sequence of str, default ("de", "df", "dT")
        The surfaces and thrust the model is driven by.
    outputs : sequence of str
        Measured outputs (q, alpha, ax, az, udot, wdot, theta, or names of ``sensors``).
    sensors : mapping of str to Sensor, optional
        Extra outputs: a sensor kind at a position off the centre of gravity (ft).

    Returns
    -------
    ModelStructure
        The structure; :meth:`ModelStructure.build` makes a state-space model from values.

    Examples
    --------
    >>> import flightid as fid
    >>> from flightid.identify.structures import TABLE2_TRIM
    >>> s = fid.longitudinal_structure(TABLE2_TRIM, inputs=("de",), outputs=("q", "az"))
    >>> s.states, s.parameter_names[:9]
    (('u', 'w', 'q', 'theta'), ('Xu', 'Xw', 'Xq', 'Zu', 'Zw', 'Zq', 'Mu', 'Mw', 'Mq'))
    >>> s.parameter_names[9:]
    ('Xde', 'Zde', 'Mde', 'tau_de')
    """
    t = reference_trim(trim)
    inputs, outputs = _unique(inputs, "inputs"), _unique(outputs, "outputs")
    U0, W0, th, V0 = t.U0_ftps, t.W0_ftps, t.Theta0_rad, t.V0_ftps
    g = G_FTPS2
    params: dict[str, tuple[Entry, ...]] = {}
    for a, row in (("X", "u"), ("Z", "w"), ("M", "q")):
        for st in ("u", "w", "q"):
            params[a + st] = (Entry("F", row, st),)
    for a, row in (("X", "u"), ("Z", "w"), ("M", "q")):
        for i in inputs:
            params[derivative_name(a, i)] = (Entry("G", row, i),)
    for i in inputs:
        params["tau_" + i.lower()] = (Entry("delay", col=i),)
    fixed = [Entry("F", "u", "q", -W0), Entry("F", "u", "theta", -g * np.cos(th)),
             Entry("F", "w", "q", U0), Entry("F", "w", "theta", -g * np.sin(th)),
             Entry("F", "theta", "q", 1.0)]
    for o, s in _sensors(outputs, sensors, "longitudinal").items():
        k, x, z = s.kind, s.x_ft, s.z_ft
        if k in ("q", "theta"):
            fixed.append(Entry("H0", o, k, R2D))
        elif k in ("u", "w"):
            fixed.append(Entry("H0", o, k, 1.0))
        elif k in ("udot", "wdot"):
            fixed.append(Entry("H1", o, k[0], 1.0))
        elif k == "ax":
            fixed += [Entry("H1", o, "u", 1.0), Entry("H0", o, "q", W0),
                      Entry("H0", o, "theta", g * np.cos(th)), Entry("H1", o, "q", z)]
        elif k == "az":
            fixed += [Entry("H1", o, "w", 1.0), Entry("H0", o, "q", -U0),
                      Entry("H0", o, "theta", g * np.sin(th)), Entry("H1", o, "q", -x)]
        elif k == "alpha":
            fixed += [Entry("H0", o, "w", R2D * U0 / V0**2), Entry("H0", o, "u", -R2D * W0 / V0**2),
                      Entry("H0", o, "q", -R2D * (U0 * x + W0 * z) / V0**2)]
            params["tau_" + o] = (Entry("pade", o),)
    return ModelStructure("longitudinal", ("u", "w", "q", "theta"), inputs, outputs, params,
                          tuple(e for e in fixed if e.coef != 0.0), axis="longitudinal")


def lateral_structure(trim: Any, inputs: Sequence[str] = ("da", "dh", "dr"),
                      outputs: Sequence[str] = LATERAL_OUTPUTS,
                      sensors: Mapping[str, Sensor] | None = None) -> ModelStructure:
    """Eq. 8: states (v, p, r, phi), derivatives Yv..Nr (L, N primed) and Y/L/N of each input,
    input delays ``tau_<input>``, a Pade delay ``tau_<output>`` on each beta-kind output."""
    t = reference_trim(trim)
    inputs, outputs = _unique(inputs, "inputs"), _unique(outputs, "outputs")
    U0, W0, th, V0 = t.U0_ftps, t.W0_ftps, t.Theta0_rad, t.V0_ftps
    g = G_FTPS2
    params: dict[str, tuple[Entry, ...]] = {}
    for a, row in (("Y", "v"), ("L", "p"), ("N", "r")):
        for st in ("v", "p", "r"):
            params[a + st] = (Entry("F", row, st),)
    for a, row in (("Y", "v"), ("L", "p"), ("N", "r")):
        for i in inputs:
            params[derivative_name(a, i)] = (Entry("G", row, i),)
    for i in inputs:
        params["tau_" + i.lower()] = (Entry("delay", col=i),)
    fixed = [Entry("F", "v", "p", W0), Entry("F", "v", "r", -U0),
             Entry("F", "v", "phi", g * np.cos(th)), Entry("F", "phi", "p", 1.0),
             Entry("F", "phi", "r", np.tan(th))]
    for o, s in _sensors(outputs, sensors, "lateral").items():
        k, x, z = s.kind, s.x_ft, s.z_ft
        if k in ("p", "r", "phi"):
            fixed.append(Entry("H0", o, k, R2D))
        elif k == "v":
            fixed.append(Entry("H0", o, "v", 1.0))
        elif k == "vdot":
            fixed.append(Entry("H1", o, "v", 1.0))
        elif k == "ay":
            fixed += [Entry("H1", o, "v", 1.0), Entry("H0", o, "p", -W0), Entry("H0", o, "r", U0),
                      Entry("H0", o, "phi", -g * np.cos(th)), Entry("H1", o, "r", x),
                      Entry("H1", o, "p", -z)]
        elif k == "beta":
            fixed += [Entry("H0", o, "v", R2D / V0), Entry("H0", o, "r", R2D * x / V0),
                      Entry("H0", o, "p", -R2D * z / V0)]
            params["tau_" + o] = (Entry("pade", o),)
    return ModelStructure("lateral", ("v", "p", "r", "phi"), inputs, outputs, params,
                          tuple(e for e in fixed if e.coef != 0.0), axis="lateral")


# --------------------------------------------------------------------------- parameter status
@dataclass(frozen=True)
class Constraint:
    """``parameter = c0 + sum_i coefficients[i] * theta_i`` (docs/method.md §8.3)."""

    parameter: str
    c0: float
    coefficients: Mapping[str, float]

    def value(self, values: Mapping[str, float]) -> float:
        return self.c0 + sum(c * values[k] for k, c in self.coefficients.items())

    def to_dict(self) -> dict[str, Any]:
        return {"parameter": self.parameter, "equation": {"c0": self.c0, **self.coefficients}}


@dataclass(frozen=True, eq=False)
class ParameterSet:
    """Status and values of every parameter of a structure.

    ``values`` holds the start value of free parameters and the value of fixed ones (eliminated
    are 0, constrained are computed). :meth:`expand` turns the free vector into all values.
    ``not_excited``: parameters fixed by the configuration that belong to an input the
    structure does not have (Table 2's throttle derivatives with the throttle held and no
    thrust channel): kept at their value and reported, never part of the fit.
    """

    names: tuple[str, ...]
    values: Mapping[str, float]
    status: Mapping[str, Status]
    constraints: Mapping[str, Constraint]
    not_excited: Mapping[str, float] = field(default_factory=dict)

    @property
    def free(self) -> tuple[str, ...]:
        return tuple(k for k in self.names if self.status[k] == "free")

    def expand(self, theta_free: ArrayLike | None = None) -> dict[str, float]:
        """All parameter values (structure order) for free values ``theta_free``."""
        vals = dict(self.values)
        if theta_free is not None:
            vals.update(zip(self.free, np.asarray(theta_free, dtype=float).tolist()))
        for k in self.names:
            if self.status[k] == "eliminated":
                vals[k] = 0.0
        for k, c in self.constraints.items():
            vals[k] = c.value(vals)
        return {k: vals[k] for k in self.names}

    def with_status(self, name: str, status: Status, value: float | None = None
                    ) -> ParameterSet:
        """A copy with ``name`` set to ``status`` (and ``value``, if given)."""
        if status == "constrained":
            raise ValueError("use parameter_set() with a constraint to constrain a parameter")
        st = dict(self.status)
        st[name] = status
        vals = dict(self.values)
        if value is not None:
            vals[name] = float(value)
        cons = {k: c for k, c in self.constraints.items() if k != name}
        return ParameterSet(self.names, vals, st, cons, self.not_excited)


def at_bound(names: Sequence[str], values: ArrayLike) -> tuple[str, ...]:
    """Which of the free parameters ``names`` (with fitted ``values``) sit at a bound: delays
    (``tau_*``, fitted as magnitudes) below :data:`AT_BOUND_S`."""
    return tuple(k for k, v in zip(names, np.asarray(values, dtype=float))
                 if k.startswith("tau_") and abs(v) < AT_BOUND_S)


def fix_at_bounds(ps: ParameterSet, names: Iterable[str], values: Mapping[str, float]
                  ) -> ParameterSet:
    """``ps`` with the current ``values`` as start values and ``names`` fixed at their bound
    (0) with status ``at_bound``; re-fit the others from there."""
    out = ParameterSet(ps.names, {**ps.values, **{k: values[k] for k in ps.free if k in values}},
                       ps.status, ps.constraints)
    for k in names:
        out = out.with_status(k, "at_bound", 0.0)
    return out


def reduced_structure(structure: ModelStructure, states: Sequence[str],
                      name: str | None = None) -> ModelStructure:
    """``structure`` on a subset of its ``states`` (e.g. the short period ``("w", "q")`` of
    Eq. 7, or Eq. 8 without ``phi``): entries in rows or columns of the other states are
    dropped, and so are the parameters left without entries (the dropped states held at
    trim)."""
    keep = set(states)
    unknown = keep - set(structure.states)
    if unknown or not keep:
        raise FlightIdError("unknown_state", f"structure {structure.name!r} has states "
                            f"{list(structure.states)}, not {sorted(unknown)}",
                            field=structure.name)
    state_rows, state_cols = {"M", "F", "G"}, {"M", "F", "H0", "H1"}

    def ok(e: Entry) -> bool:
        return not ((e.matrix in state_rows and e.row not in keep)
                    or (e.matrix in state_cols and e.col not in keep))

    params = {k: tuple(e for e in es if ok(e)) for k, es in structure.parameters.items()}
    return ModelStructure(name or f"{structure.name} ({', '.join(states)})",
                          tuple(s for s in structure.states if s in keep), structure.inputs,
                          structure.outputs, {k: es for k, es in params.items() if es},
                          tuple(e for e in structure.fixed if ok(e)), structure.axis)


def parameter_set(structure: ModelStructure, start: Mapping[str, float] | None = None,
                  config: Mapping[str, Any] | None = None) -> ParameterSet:
    """Parameter status from a manifest-like ``[[identification]]`` table.

    ``start`` gives a priori values (missing ones are 0; names the structure does not have,
    e.g. ``U0`` of a ``LinearAirframe`` dict, are ignored). ``config`` keys:
    ``fixed = {name = value}``, ``eliminated = [names]``, ``free = [names]``,
    ``constraints = [{parameter = "Mu", equation = {c0 = ..., Mw = ..., Mde = ...}}]``.
    Without ``free``, every parameter not otherwise named is free except the delays
    (``tau_*``), which stay fixed at their start value (0 unless given); with ``free``, only
    those are free and the others stay fixed at their start values. A ``fixed`` derivative or
    delay of an input of the structure's axis that the structure does not have (``Xdt`` without
    ``dT``) goes to :attr:`ParameterSet.not_excited`; any other unknown name is
    ``unknown_parameter``.
    """
    names = structure.parameter_names
    config = dict(config or {})
    unknown_keys = set(config) - {"fixed", "eliminated", "free", "constraints"}
    if unknown_keys:
        raise FlightIdError("identification_key", f"unknown keys {sorted(unknown_keys)} (use "
                            "fixed, eliminated, free, constraints)", field=sorted(unknown_keys)[0])
    start = dict(start or {})
    vals = {k: float(start.get(k, 0.0)) for k in names}

    def check(name: str, where: str) -> str:
        if name not in names:
            raise FlightIdError("unknown_parameter", f"{where}: structure {structure.name!r} has "
                                f"no parameter {name!r}", field=where)
        return name

    status: dict[str, Status] = {}
    constraints: dict[str, Constraint] = {}

    def assign(name: str, st: Status, where: str) -> None:
        check(name, where)
        if name in status:
            raise FlightIdError("parameter_conflict", f"parameter {name!r} is both "
                                f"{status[name]} and {st}", field=where)
        status[name] = st

    absent = _absent_input_parameters(structure)
    not_excited: dict[str, float] = {}
    for k, v in dict(config.get("fixed", {})).items():
        if k in absent:
            not_excited[k] = float(v)
            continue
        assign(k, "fixed", "fixed")
        vals[k] = float(v)
    for k in config.get("eliminated", []):
        assign(k, "eliminated", "eliminated")
        vals[k] = 0.0
    for c in config.get("constraints", []):
        try:
            dep, eq = c["parameter"], dict(c["equation"])
        except (KeyError, TypeError):
            raise FlightIdError("constraint_form", "a constraint needs parameter = name and "
                                "equation = {c0 = ..., name = coefficient}",
                                field="constraints") from None
        assign(dep, "constrained", "constraints")
        coefs = {check(k, "constraints"): float(v) for k, v in eq.items() if k != "c0"}
        constraints[dep] = Constraint(dep, float(eq.get("c0", 0.0)), coefs)
    explicit_free = config.get("free")
    for k in explicit_free or []:
        assign(k, "free", "free")
    for k in names:
        if k not in status:
            status[k] = "fixed" if explicit_free is not None or k.startswith("tau_") else "free"
    for dep, c in constraints.items():
        bad = [k for k in c.coefficients if status[k] == "constrained"]
        if bad:
            raise FlightIdError("constraint_chain", f"constraint of {dep!r} uses constrained "
                                f"parameters {bad}", field="constraints")
    return ParameterSet(names, vals, status, constraints, not_excited)


AXIS_INPUTS: Mapping[str, tuple[str, ...]] = {"longitudinal": ("de", "df", "dT"),
                                              "lateral": ("da", "dh", "dr")}
"""Every input of Eq. 7 and Eq. 8; a structure may hold any subset."""
_AXIS_LETTERS = {"longitudinal": ("X", "Z", "M"), "lateral": ("Y", "L", "N")}


def _absent_input_parameters(structure: ModelStructure) -> set[str]:
    """Derivative and delay names of the axis' inputs that ``structure`` does not have."""
    axis = structure.axis
    if axis is None or axis not in AXIS_INPUTS:
        return set()
    missing = [i for i in AXIS_INPUTS[axis] if i not in structure.inputs]
    return ({derivative_name(a, i) for a in _AXIS_LETTERS[axis] for i in missing}
            | {"tau_" + i.lower() for i in missing})


# --------------------------------------------------------------------------- paper reference
TABLE2_TRIM = ReferenceTrim(U0_ftps=673.6, W0_ftps=48.6, Theta0_rad=4.12 * DEG)
"""Level-flight trim of the paper's 300 KIAS / 20 kft point (V0 = 675 ft/s)."""

TABLE2_LONGITUDINAL: Mapping[str, float] = {
    "Xu": -0.002277, "Xw": 0.04917, "Xq": 0.0, "Zu": -0.04708, "Zw": -0.6184, "Zq": 0.0,
    "Mu": 0.0002066, "Mw": 0.0, "Mq": -0.5354, "Xde": 0.0, "Xdf": 0.0, "Xdt": 0.1441,
    "Zde": -1.746, "Zdf": -1.413, "Zdt": 0.01515, "Mde": -0.1638, "Mdf": 0.008682,
    "Mdt": -0.00056, "tau_de": 0.0, "tau_df": 0.0, "tau_dt": 0.0,
}
"""Table 2 of the paper (300 KIAS heavy), Eq. 7 names; units of the module docstring."""


# --------------------------------------------------------------------------- a priori starts
A_PRIORI_COEFFICIENTS: Mapping[str, float] = {
    # longitudinal, per rad (rates nondimensional with c/2V), surfaces per deg
    "CL_alpha": 3.5, "CD0": 0.02, "oswald_e": 0.8, "Cm_alpha": -0.1, "Cm_q": -5.0, "CL_q": 0.0,
    "CL_de": 0.01, "Cm_de": -0.008, "CL_df": 0.01, "Cm_df": 0.0005, "CD_d": 0.0,
    # lateral, per rad (rates with b/2V), surfaces per deg
    "CY_beta": -1.0, "Cl_beta": -0.1, "Cn_beta": 0.1, "Cl_p": -0.3, "Cn_p": -0.02,
    "Cl_r": 0.1, "Cn_r": -0.3, "CY_p": 0.0, "CY_r": 0.0,
    "CY_da": 0.0, "Cl_da": -0.002, "Cn_da": 0.0003, "CY_dh": -0.0005, "Cl_dh": -0.001,
    "Cn_dh": -0.0001, "CY_dr": 0.003, "Cl_dr": 0.0003, "Cn_dr": -0.0008,
}
"""Generic fighter-class coefficients for start values only (a priori, not the truth): signs and
orders of magnitude as in textbook data; the fit moves them by factors of several. The drag
rise with alpha comes from the parabolic polar with the Oswald factor ``oswald_e``."""


def a_priori_start(axis: str, trim: Any, qbar_psf: float, mass_slug: float,
                   inertia_slugft2: tuple[float, float, float], wing_area_ft2: float,
                   span_ft: float, chord_ft: float, inputs: Sequence[str],
                   coefficients: Mapping[str, float] | None = None) -> dict[str, float]:
    """Dimensional start values of Eqs. 7/8 from :data:`A_PRIORI_COEFFICIENTS` (or
    ``coefficients``), the flight condition and the loading; ``inertia_slugft2`` = (Ixx, Iyy,
    Izz). Surfaces without a coefficient start at 0; delays at 0. Units of the module docstring.

    ``Mq = qS c^2 Cm_q/(2 V Iyy)``, ``Lp = qS b^2 Cl_p/(2 V Ixx)`` and so on (standard
    small-perturbation definitions, L and N not primed: the start is rough). Xw and Zw are the
    body-axis derivatives of X = qS (CL sin a - CD cos a), Z = -qS (CL cos a + CD sin a) at the
    trim angle of attack a0 = atan(W0/U0), with the polar's ``CD_alpha = 2 CL0 CL_alpha/(pi e
    AR)``, ``AR = b^2/S``:
    ``Xw = qS (CL_alpha sin a0 + (CL0 - CD_alpha) cos a0 + CD0 sin a0)/(m V cos a0)``,
    ``Zw = -qS ((CL_alpha + CD0) cos a0 + (CD_alpha - CL0) sin a0)/(m V cos a0)``. The
    stability-axis ``qS (CL0 - CD_alpha)/(mV)`` with a constant CD_alpha, used before, gave Xw
    the wrong sign above 300 KIAS (truth +0.02 to +0.05 1/s on the synthetic airframe), and from
    there the longitudinal fits at 360 and 420 KIAS and at TP3 light ended in a false minimum
    (J_ave 980-1520 against 3-5).
    """
    k = {**A_PRIORI_COEFFICIENTS, **(coefficients or {})}
    t = reference_trim(trim)
    V = t.V0_ftps
    qS = qbar_psf * wing_area_ft2
    ixx, iyy, izz = inertia_slugft2
    CL0 = mass_slug * G_FTPS2 * np.cos(t.Theta0_rad) / max(qS, 1e-9)
    CD_alpha = 2.0 * CL0 * k["CL_alpha"] / (np.pi * k["oswald_e"] * span_ft**2 / wing_area_ft2)
    a0 = np.arctan2(t.W0_ftps, t.U0_ftps)
    ca, sa = np.cos(a0), np.sin(a0)
    out: dict[str, float] = {}
    if axis == "longitudinal":
        out.update(Xu=-2 * 0.03 * qS / (mass_slug * V),
                   Xw=qS * (k["CL_alpha"] * sa + (CL0 - CD_alpha) * ca + k["CD0"] * sa)
                   / (mass_slug * V * ca),
                   Xq=0.0, Zu=-2 * G_FTPS2 / V,
                   Zw=-qS * ((k["CL_alpha"] + k["CD0"]) * ca + (CD_alpha - CL0) * sa)
                   / (mass_slug * V * ca),
                   Zq=-qS * chord_ft * k["CL_q"] / (2 * mass_slug * V),
                   Mu=0.0, Mw=qS * chord_ft * k["Cm_alpha"] / (iyy * V),
                   Mq=qS * chord_ft**2 * k["Cm_q"] / (2 * V * iyy))
        for i in inputs:
            key = i.lower()
            out["X" + key] = 0.0
            out["Z" + key] = -qS * k.get("CL_" + key, 0.0) / mass_slug
            out["M" + key] = qS * chord_ft * k.get("Cm_" + key, 0.0) / iyy
    elif axis == "lateral":
        fy, fl, fn = qS / (mass_slug * V), qS * span_ft / (ixx * V), qS * span_ft / (izz * V)
        out.update(Yv=fy * k["CY_beta"], Yp=0.0, Yr=0.0, Lv=fl * k["Cl_beta"], Nv=fn * k["Cn_beta"],
                   Lp=fl * span_ft / 2 * k["Cl_p"], Lr=fl * span_ft / 2 * k["Cl_r"],
                   Np=fn * span_ft / 2 * k["Cn_p"], Nr=fn * span_ft / 2 * k["Cn_r"])
        for i in inputs:
            key = i.lower()
            out["Y" + key] = qS * k.get("CY_" + key, 0.0) / mass_slug
            out["L" + key] = qS * span_ft * k.get("Cl_" + key, 0.0) / ixx
            out["N" + key] = qS * span_ft * k.get("Cn_" + key, 0.0) / izz
    else:
        raise FlightIdError("bad_axis", f"axis {axis!r} is not longitudinal or lateral",
                            field="axis")
    return {name: float(v) for name, v in out.items()}
