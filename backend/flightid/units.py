"""Unit conversion of flight-record channels into engine units (``docs/formats.md`` §1-3).

One explicit table, no unit algebra: each accepted spelling maps to a dimension and a scale to
that dimension's base unit (``value_base = value * scale``). The engine unit of each canonical
channel (``CHANNEL_UNITS``) is the unit records carry after reading; a second sensor with a
numeric suffix (``az2``) shares its base channel's unit. Channels outside the canonical set keep
their values and unit (spelled canonically), but the unit must still be in the table.

Factors: 1 ft = 0.3048 m, 1 lbf = 4.4482216152605 N (both exact by definition), 1 kt = 1852/3600
m/s, 1 g = ``G_FTPS2`` = 32.174 ft/s^2 (the project's standard gravity, ``flightid.conventions``).
"""

from __future__ import annotations

import re
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from flightid.conventions import DEG, G_FTPS2, KT_TO_FTPS
from flightid.errors import FlightIdError

UNKNOWN_UNIT = "unknown_unit"
UNIT_MISMATCH = "unit_mismatch"
MISSING_UNIT = "missing_unit"

M_TO_FT: float = 1.0 / 0.3048
N_TO_LBF: float = 1.0 / 4.4482216152605


@dataclass(frozen=True)
class Unit:
    """A unit spelling: its dimension and its scale to the dimension's base unit."""

    symbol: str
    dimension: str
    scale: float


# Base units: time s, angle deg, rate deg/s, accel ft/s^2, velocity ft/s, length ft, force lbf,
# pressure lbf/ft^2, dimensionless 1.
_TABLE: tuple[Unit, ...] = (
    Unit("s", "time", 1.0),
    Unit("ms", "time", 1e-3),
    Unit("deg", "angle", 1.0),
    Unit("rad", "angle", 1.0 / DEG),
    Unit("deg/s", "angular_rate", 1.0),
    Unit("rad/s", "angular_rate", 1.0 / DEG),
    Unit("ft/s^2", "acceleration", 1.0),
    Unit("m/s^2", "acceleration", M_TO_FT),
    Unit("g", "acceleration", G_FTPS2),
    Unit("ft/s", "velocity", 1.0),
    Unit("m/s", "velocity", M_TO_FT),
    Unit("kt", "velocity", KT_TO_FTPS),
    Unit("km/h", "velocity", 1000.0 / 3600.0 * M_TO_FT),
    Unit("ft", "length", 1.0),
    Unit("m", "length", M_TO_FT),
    Unit("in", "length", 1.0 / 12.0),
    Unit("mm", "length", 1e-3 * M_TO_FT),
    Unit("cm", "length", 1e-2 * M_TO_FT),
    Unit("lbf", "force", 1.0),
    Unit("lb", "force", 1.0),
    Unit("N", "force", N_TO_LBF),
    Unit("lbf/ft^2", "pressure", 1.0),
    Unit("Pa", "pressure", N_TO_LBF / M_TO_FT**2),
    Unit("hPa", "pressure", 100.0 * N_TO_LBF / M_TO_FT**2),
    Unit("kPa", "pressure", 1000.0 * N_TO_LBF / M_TO_FT**2),
    Unit("psi", "pressure", 144.0),
    Unit("-", "dimensionless", 1.0),
    Unit("%", "dimensionless", 0.01),
)
UNITS: dict[str, Unit] = {u.symbol: u for u in _TABLE}
"""Canonical spelling -> unit."""

_ALIASES: dict[str, str] = {
    "sec": "s", "msec": "ms", "degree": "deg", "degrees": "deg", "radian": "rad", "radians": "rad",
    "deg/sec": "deg/s", "rad/sec": "rad/s", "ft/s2": "ft/s^2", "ft/sec^2": "ft/s^2",
    "ft/s**2": "ft/s^2", "m/s2": "m/s^2", "m/s**2": "m/s^2", "fps": "ft/s", "ft/sec": "ft/s",
    "kts": "kt", "knot": "kt", "knots": "kt", "kn": "kt", "kph": "km/h", "feet": "ft",
    "inch": "in", "inches": "in", "lbs": "lb", "psf": "lbf/ft^2", "lb/ft^2": "lbf/ft^2",
    "lbf/ft2": "lbf/ft^2", "lb/ft2": "lbf/ft^2", "1": "-", "": "-", "none": "-",
    # spellings of real flight-test files
    "dps": "deg/s", "degps": "deg/s", "deg/second": "deg/s", "°/s": "deg/s", "°": "deg",
    "rps": "rad/s", "radps": "rad/s", "rad/second": "rad/s",
    "fps2": "ft/s^2", "ft/sec2": "ft/s^2", "ft/sec/sec": "ft/s^2", "ft/s/s": "ft/s^2",
    "mps": "m/s", "m/sec": "m/s", "mps2": "m/s^2", "m/sec^2": "m/s^2", "m/sec2": "m/s^2",
    "gs": "g", "g's": "g", "pct": "%", "percent": "%", "lbf/in^2": "psi", "lb/in^2": "psi",
    "knts": "kt", "mbar": "hPa",
}
_LOWER: dict[str, str] = {**{k.lower(): k for k in UNITS}, **_ALIASES}

_ANGLE = ("deg",)
CHANNEL_UNITS: dict[str, tuple[str, ...]] = {
    "time": ("s",),
    "dlon": ("in",), "dlat": ("in",), "dped": ("in", "lb"), "dthrt": _ANGLE,
    **{name: _ANGLE for name in ("de_inj", "df_inj", "da_inj", "dh_inj", "dr_inj")},
    **{name: _ANGLE for name in ("de", "df", "da", "dh", "dr")},
    "dT": ("lbf",),
    "alpha": _ANGLE, "beta": _ANGLE, "vtas": ("ft/s",), "h": ("ft",), "mach": ("-",),
    "qbar": ("lbf/ft^2",),
    "phi": _ANGLE, "theta": _ANGLE, "psi": _ANGLE,
    "p": ("deg/s",), "q": ("deg/s",), "r": ("deg/s",),
    "ax": ("ft/s^2",), "ay": ("ft/s^2",), "az": ("ft/s^2",),
    "u": ("ft/s",), "v": ("ft/s",), "w": ("ft/s",),
    "udot": ("ft/s^2",), "vdot": ("ft/s^2",), "wdot": ("ft/s^2",),
}
"""Canonical channel -> accepted engine unit(s) (``docs/formats.md`` §2)."""

REFERENCE_CHANNELS: frozenset[str] = frozenset({"dlon", "dlat", "dped", "dthrt"})
"""Pilot or reference channels. Fly-by-wire tests log the control law's command (g, deg/s, %, 1)
rather than inceptor travel; a reference serves the identification only through its shape (the
joint input-output estimate is invariant to its scale), so a unit of any known dimension is
accepted. One of the dimensions in ``CHANNEL_UNITS`` is converted to its engine unit as before;
any other is kept as logged."""

_SUFFIX = re.compile(r"^(.*?[A-Za-z_])\d+$")


def normalize_unit(unit: str, /, **where: object) -> str:
    """Canonical spelling of ``unit`` (``"rad/sec"`` -> ``"rad/s"``), else ``unknown_unit``."""
    key = re.sub(r"\s+", "", str(unit)).replace("²", "^2")
    symbol = key if key in UNITS else _LOWER.get(key.lower())
    if symbol is None:
        known = ", ".join(UNITS)
        raise FlightIdError(UNKNOWN_UNIT, f"unknown unit {unit!r} (known: {known})", **where)
    return symbol


def base_channel(name: str) -> str | None:
    """The canonical channel ``name`` measures (``"az2"`` -> ``"az"``), or None if not canonical."""
    if name in CHANNEL_UNITS:
        return name
    m = _SUFFIX.match(name)
    return m.group(1) if m and m.group(1) in CHANNEL_UNITS else None


def conversion_factor(from_unit: str, to_unit: str) -> float:
    """Multiplier taking values in ``from_unit`` to ``to_unit`` (same dimension, else
    ``unit_mismatch``)."""
    a, b = UNITS[normalize_unit(from_unit)], UNITS[normalize_unit(to_unit)]
    if a.dimension != b.dimension:
        raise FlightIdError(UNIT_MISMATCH, f"cannot convert {a.symbol} ({a.dimension}) to "
                            f"{b.symbol} ({b.dimension})")
    return 1.0 if a.symbol == b.symbol else a.scale / b.scale


def engine_unit(channel: str, unit: str, /, **where: object) -> str:
    """Engine unit for ``channel`` given in ``unit``: the canonical unit of the same dimension.

    Non-canonical channels keep their (canonically spelled) unit. Raises ``unknown_unit`` or
    ``unit_mismatch`` (a unit of the wrong dimension for the channel), naming the channel.
    """
    where = {"channel": channel, **where}
    symbol = normalize_unit(unit, **where)
    base = base_channel(channel)
    if base is None:
        return symbol
    dim = UNITS[symbol].dimension
    for target in CHANNEL_UNITS[base]:
        if UNITS[target].dimension == dim:
            return target
    if base in REFERENCE_CHANNELS:
        return symbol
    wanted = " or ".join(CHANNEL_UNITS[base])
    raise FlightIdError(UNIT_MISMATCH, f"channel {channel!r} in {symbol} ({dim}); expected a unit "
                        f"convertible to {wanted}", **where)


def to_engine(channel: str, values: ArrayLike, unit: str | None, /,
              **where: object) -> tuple[NDArray[np.float64], str]:
    """Values of ``channel`` converted from ``unit`` into its engine unit: ``(values, unit)``.

    ``unit=None`` raises ``missing_unit``. The conversion is one multiplication, skipped (values
    returned bit-exact) when the unit already is the engine unit.
    """
    where = {"channel": channel, **where}
    if unit is None:
        raise FlightIdError(MISSING_UNIT, f"channel {channel!r} has no unit; give it in the header "
                            "as 'name [unit]' or in the units mapping", **where)
    target = engine_unit(channel, unit, **where)
    arr = np.asarray(values, dtype=np.float64)
    factor = conversion_factor(unit, target)
    return (arr if factor == 1.0 else arr * factor), target

