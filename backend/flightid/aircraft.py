"""Aircraft geometry and loadings (mass, inertia, cg): the numbers every layer shares.

Units: ft, ft^2, slug, slug*ft^2, lb (weight), in (fuselage station ``xcg_in`` grows aft, water
line ``zcg_in`` grows up). Table 4 of the paper gives inertias in lb*ft^2; they are stored here in
slug*ft^2 (divided by g = 32.174 ft/s^2).
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np
from numpy.typing import NDArray

from flightid.conventions import G_FTPS2, LBFT2_TO_SLUGFT2


@dataclass(frozen=True)
class Geometry:
    """Reference geometry: wing area ``S`` (ft^2), span ``b`` (ft), mean chord ``c`` (ft).

    ``xref_in``/``zref_in`` locate the aerodynamic moment reference point (fuselage station and
    water line, in); moments of a model built about that point are transferred to the cg.
    """

    name: str = "NF-16D VISTA (synthetic)"
    wing_area_ft2: float = 300.0
    span_ft: float = 30.0
    chord_ft: float = 11.32
    xref_in: float = 324.9
    zref_in: float = 93.2


@dataclass(frozen=True)
class Loading:
    """A loading: weight (lb), cg (in) and inertias about the cg in body axes (slug*ft^2)."""

    name: str
    weight_lb: float
    xcg_in: float
    zcg_in: float
    ixx_slugft2: float
    iyy_slugft2: float
    izz_slugft2: float
    ixz_slugft2: float
    fuel_lb: float | None = None

    @property
    def mass_slug(self) -> float:
        return self.weight_lb / G_FTPS2

    @property
    def inertia_slugft2(self) -> NDArray[np.float64]:
        """3x3 inertia matrix about the cg, body axes, with the usual sign: ``J[0,2] = -Ixz``."""
        return np.array(
            [
                [self.ixx_slugft2, 0.0, -self.ixz_slugft2],
                [0.0, self.iyy_slugft2, 0.0],
                [-self.ixz_slugft2, 0.0, self.izz_slugft2],
            ]
        )

    def renamed(self, name: str) -> Loading:
        return replace(self, name=name)


F16_GEOMETRY = Geometry()


@dataclass(frozen=True, kw_only=True)
class Envelope:
    """The flight envelope an aircraft may be flown in, as its flight manual states it: the
    slowest and fastest calibrated airspeed (kt), the Mach limit, the ceiling and the ground
    level (ft, pressure altitude). Drawn with the test points on the campaign overview, as the
    paper's Fig. 5 does for the VISTA with the VSS engaged (Mach 0.9 / 440 KCAS).

    Examples
    --------
    >>> from flightid.aircraft import F16_VSS_ENVELOPE
    >>> alt_ft, mach_low, mach_high = F16_VSS_ENVELOPE.boundary(n=3)
    >>> [round(float(a)) for a in alt_ft], [round(float(m), 3) for m in mach_high]
    ([2300, 26150, 50000], [0.691, 0.9, 0.9])
    """

    kcas_max: float
    mach_max: float
    ceiling_ft: float
    kcas_min: float | None = None
    ground_ft: float = 0.0

    def boundary(self, n: int = 41) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
        """``(alt_ft, mach_low, mach_high)`` at ``n`` altitudes from the ground to the ceiling:
        the slow side is the minimum airspeed (Mach 0 when none is given), the fast side the
        lower of the airspeed and the Mach limit (ISA, calibrated = indicated airspeed)."""
        from flightid.physics.atmosphere import kias_to_vtas, mach

        alt_ft = np.linspace(self.ground_ft, self.ceiling_ft, n)
        high = np.minimum(mach(kias_to_vtas(self.kcas_max, alt_ft), alt_ft), self.mach_max)
        low = (np.zeros(n) if self.kcas_min is None
               else np.minimum(mach(kias_to_vtas(self.kcas_min, alt_ft), alt_ft), high))
        return alt_ft, np.asarray(low, dtype=float), np.asarray(high, dtype=float)


F16_VSS_ENVELOPE = Envelope(kcas_max=440.0, mach_max=0.9, ceiling_ft=50000.0, kcas_min=150.0, ground_ft=2300.0)
"""The synthetic VISTA's envelope with the VSS engaged (paper Fig. 5: Mach 0.9 / 440 KCAS; the
ground is Edwards AFB at 2,300 ft; the 150 KCAS slow side and 50,000 ft ceiling are assumed)."""


@dataclass(frozen=True, kw_only=True)
class Trim:
    """A trimmed flight: the condition, the loading and the trim values (docs/method.md §11).

    The one trim type of the engine. A model that trims adds its own trim state: the synthetic
    airframe (:class:`flightid.flightsim.airframe.AirframeTrim`: Mach, dynamic pressure, throttle,
    its 14 states) and the stitched model (:class:`flightid.stitch.model.StitchedTrim`: its 13
    states); code that needs only the condition and the trim values takes a ``Trim``.

    Parameters
    ----------
    alt_ft, kias, vtas_ftps : float
        Altitude (ft), indicated (kt) and true airspeed (ft/s).
    alpha_deg, theta_deg, gamma_deg, phi_deg : float
        Angle of attack, pitch attitude, flight-path angle and bank (deg); ``phi_deg`` 0 for a
        wings-level trim.
    de_deg, df_deg, da_deg, dh_deg, dr_deg : float
        Trim surfaces (deg).
    thrust_lbf : float
        Trim thrust (lbf).
    loading : Loading
        The loading flown.

    Returns
    -------
    Trim
        Frozen; keyword-only construction.

    Examples
    --------
    >>> from flightid.aircraft import HEAVY, Trim
    >>> trim = Trim(alt_ft=20000.0, kias=300.0, vtas_ftps=675.3, alpha_deg=4.2, theta_deg=4.2,
    ...             gamma_deg=0.0, de_deg=-1.1, df_deg=0.0, da_deg=0.0, dh_deg=0.0, dr_deg=0.0,
    ...             thrust_lbf=2825.0, loading=HEAVY)
    >>> trim.phi_deg, trim.loading.name
    (0.0, 'heavy')
    """

    alt_ft: float
    kias: float
    vtas_ftps: float
    alpha_deg: float
    theta_deg: float
    gamma_deg: float
    de_deg: float
    df_deg: float
    da_deg: float
    dh_deg: float
    dr_deg: float
    thrust_lbf: float
    loading: Loading
    phi_deg: float = 0.0

# Table 4 of the paper (300 KIAS, 20 kft); inertias converted from lb*ft^2.
HEAVY = Loading(
    name="heavy",
    weight_lb=27387.0,
    xcg_in=324.9,
    zcg_in=93.2,
    ixx_slugft2=346621.0 * LBFT2_TO_SLUGFT2,
    iyy_slugft2=2360079.0 * LBFT2_TO_SLUGFT2,
    izz_slugft2=2948359.0 * LBFT2_TO_SLUGFT2,
    ixz_slugft2=7359.0 * LBFT2_TO_SLUGFT2,
    fuel_lb=5987.0,
)
LIGHT = Loading(
    name="light",
    weight_lb=25343.0,
    xcg_in=322.4,
    zcg_in=91.4,
    ixx_slugft2=280813.0 * LBFT2_TO_SLUGFT2,
    iyy_slugft2=2302200.0 * LBFT2_TO_SLUGFT2,
    izz_slugft2=2517727.0 * LBFT2_TO_SLUGFT2,
    ixz_slugft2=5920.0 * LBFT2_TO_SLUGFT2,
    fuel_lb=3943.0,
)


def interpolate_loading(fraction_heavy: float, light: Loading = LIGHT, heavy: Loading = HEAVY,
                        name: str | None = None) -> Loading:
    """Loading between ``light`` (0) and ``heavy`` (1) by linear interpolation in fuel state.

    Values outside [0, 1] extrapolate linearly (e.g. the 22,500-28,400 lb range of Figs. 32-33).
    """
    f = float(fraction_heavy)

    def lerp(a: float, b: float) -> float:
        return a + f * (b - a)

    fuel = None
    if light.fuel_lb is not None and heavy.fuel_lb is not None:
        fuel = lerp(light.fuel_lb, heavy.fuel_lb)
    return Loading(
        name=name or f"fuel{f:.2f}",
        weight_lb=lerp(light.weight_lb, heavy.weight_lb),
        xcg_in=lerp(light.xcg_in, heavy.xcg_in),
        zcg_in=lerp(light.zcg_in, heavy.zcg_in),
        ixx_slugft2=lerp(light.ixx_slugft2, heavy.ixx_slugft2),
        iyy_slugft2=lerp(light.iyy_slugft2, heavy.iyy_slugft2),
        izz_slugft2=lerp(light.izz_slugft2, heavy.izz_slugft2),
        ixz_slugft2=lerp(light.ixz_slugft2, heavy.ixz_slugft2),
        fuel_lb=fuel,
    )


def loading_for_weight(weight_lb: float, light: Loading = LIGHT, heavy: Loading = HEAVY) -> Loading:
    """Loading of a given weight on the fuel line between ``light`` and ``heavy``."""
    f = (weight_lb - light.weight_lb) / (heavy.weight_lb - light.weight_lb)
    return interpolate_loading(f, light, heavy, name=f"w{weight_lb:.0f}")
