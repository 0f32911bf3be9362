"""Every unit of the table converts into engine units with the defining factors."""

from __future__ import annotations

import math

import numpy as np
import pytest

from flightid import units as U
from flightid.errors import FlightIdError

# (channel, unit, one unit in the channel's engine unit, engine unit); factors from definitions:
# 1 ft = 0.3048 m, 1 lbf = 4.4482216152605 N, 1 kt = 1852/3600 m/s, 1 g = 32.174 ft/s^2.
CASES = [
    ("time", "s", 1.0, "s"),
    ("time", "ms", 1e-3, "s"),
    ("alpha", "deg", 1.0, "deg"),
    ("alpha", "rad", 57.29577951308232, "deg"),
    ("q", "deg/s", 1.0, "deg/s"),
    ("q", "rad/s", 57.29577951308232, "deg/s"),
    ("az", "ft/s^2", 1.0, "ft/s^2"),
    ("az", "m/s^2", 3.280839895013123, "ft/s^2"),
    ("az", "g", 32.174, "ft/s^2"),
    ("az2", "g", 32.174, "ft/s^2"),
    ("udot", "m/s^2", 3.280839895013123, "ft/s^2"),
    ("vtas", "ft/s", 1.0, "ft/s"),
    ("vtas", "m/s", 3.280839895013123, "ft/s"),
    ("vtas", "kt", 1.6878098571011957, "ft/s"),
    ("vtas", "km/h", 0.9113444152814232, "ft/s"),
    ("h", "ft", 1.0, "ft"),
    ("h", "m", 3.280839895013123, "ft"),
    ("dlon", "in", 1.0, "in"),
    ("dlon", "mm", 1.0 / 25.4, "in"),
    ("dlon", "cm", 1.0 / 2.54, "in"),
    ("dlat", "m", 1.0 / 0.0254, "in"),
    ("dped", "in", 1.0, "in"),
    ("dped", "lb", 1.0, "lb"),
    ("dped", "N", 0.2248089430997105, "lb"),
    ("dT", "lbf", 1.0, "lbf"),
    ("dT", "lb", 1.0, "lbf"),
    ("dT", "N", 0.2248089430997105, "lbf"),
    ("qbar", "lbf/ft^2", 1.0, "lbf/ft^2"),
    ("qbar", "psf", 1.0, "lbf/ft^2"),
    ("qbar", "Pa", 0.020885434233150127, "lbf/ft^2"),
    ("mach", "-", 1.0, "-"),
    ("mach", "1", 1.0, "-"),
    ("mach", "", 1.0, "-"),
    ("de", "rad", 57.29577951308232, "deg"),
    ("de_inj", "deg", 1.0, "deg"),
    ("dthrt", "deg", 1.0, "deg"),
    ("phi", "rad", 57.29577951308232, "deg"),
    ("nz_extra", "g", 1.0, "g"),  # non-canonical channel: kept as is
    ("qbar", "hPa", 2.0885434233150127, "lbf/ft^2"),
    ("qbar", "kPa", 20.885434233150127, "lbf/ft^2"),
    ("qbar", "psi", 144.0, "lbf/ft^2"),
    ("mach", "%", 0.01, "-"),
    # references: a unit of the channel's own dimension converts, any other known one is kept
    ("dlon", "g", 1.0, "g"),
    ("dlon", "lbf", 1.0, "lbf"),
    ("dlat", "deg/s", 1.0, "deg/s"),
    ("dlat", "rad/s", 1.0, "rad/s"),
    ("dped", "deg", 1.0, "deg"),
    ("dthrt", "%", 1.0, "%"),
    ("dthrt", "1", 1.0, "-"),
]


@pytest.mark.parametrize("channel,unit,factor,engine", CASES)
def test_unit_converts(channel: str, unit: str, factor: float, engine: str) -> None:
    values, out_unit = U.to_engine(channel, np.array([1.0, -2.0]), unit)
    print(f"1 {unit!r} of {channel} = {values[0]!r} {out_unit} (expected {factor!r} {engine})")
    assert out_unit == engine
    assert math.isclose(values[0], factor, rel_tol=1e-12)
    assert math.isclose(values[1], -2.0 * factor, rel_tol=1e-12)


def test_every_table_unit_is_exercised() -> None:
    used = {U.normalize_unit(u) for _, u, _, _ in CASES}
    assert used == set(U.UNITS), set(U.UNITS) - used


def test_identity_conversion_is_bit_exact() -> None:
    x = np.array([0.1, 1e-300, -0.0])
    values, _ = U.to_engine("q", x, "deg/s")
    assert values.tobytes() == x.tobytes()


@pytest.mark.parametrize("spelling,canonical", [
    ("rad/sec", "rad/s"), ("Deg", "deg"), ("kts", "kt"), ("ft/s2", "ft/s^2"), ("m/s²", "m/s^2"),
    ("lb/ft^2", "lbf/ft^2"), (" N ", "N"),
    # spellings of real flight-test files (docs/formats.md, units)
    ("dps", "deg/s"), ("DPS", "deg/s"), ("deg/sec", "deg/s"), ("°/s", "deg/s"), ("rps", "rad/s"),
    ("fps", "ft/s"), ("ft/sec", "ft/s"), ("fps2", "ft/s^2"), ("ft/sec^2", "ft/s^2"),
    ("ft/sec2", "ft/s^2"), ("ft/s/s", "ft/s^2"), ("knots", "kt"), ("psf", "lbf/ft^2"),
    ("g", "g"), ("G", "g"), ("gs", "g"), ("pct", "%"), ("%", "%"), ("percent", "%"),
    ("mbar", "hPa"), ("mps", "m/s"), ("m/sec^2", "m/s^2"), ("lb/in^2", "psi"),
])
def test_aliases(spelling: str, canonical: str) -> None:
    assert U.normalize_unit(spelling) == canonical


@pytest.mark.parametrize("channel,unit,code", [("q", "furlong/s", "unknown_unit"),
                                               ("q", "deg", "unit_mismatch"),
                                               ("alpha", "-", "unit_mismatch"),
                                               ("de", "in", "unit_mismatch"),
                                               ("dlon", "fathom", "unknown_unit"),
                                               ("dT", "in", "unit_mismatch"),
                                               ("az3", "ft/s", "unit_mismatch"),
                                               ("time", "deg", "unit_mismatch"),
                                               ("q", None, "missing_unit")])
def test_bad_units(channel: str, unit: str | None, code: str) -> None:
    with pytest.raises(FlightIdError) as exc:
        U.to_engine(channel, [1.0], unit, file="x.csv")
    print(exc.value)
    assert exc.value.code == code
    assert exc.value.problem.channel == channel
    assert f"'{channel}'" in str(exc.value)
