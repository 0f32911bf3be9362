"""Truth aerodynamics and engine of the synthetic F-16-class airframe (issue #3).

Smooth nonlinear functions (polynomials, tanh steps) of alpha, beta (rad), Mach, the
nondimensional rates ``p b/2V``, ``q c/2V``, ``r b/2V`` and the surfaces de, df, da, dh, dr (deg,
signs of ``flightid.conventions``), with an alpha-scheduled leading-edge flap. Every expression is
analytic (no abs, clip, max or table kinks) so that complex-step differentiation is exact.

Coefficients are about the aerodynamic reference point (``Geometry.xref_in``/``zref_in``); the
airframe moves them to the cg. Lift and drag are in stability axes, side force and moments in
body axes. The defaults of :class:`AeroParams` are the calibrated truth: at 300 KIAS / 20,000 ft
heavy the exact linearization matches the paper's Table 2 and Table 3 (see
``tests/unit/flightsim/test_airframe.py``).
"""

from __future__ import annotations

import functools
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from flightid.conventions import DEG
from flightid.physics.atmosphere import RHO0_SLUGFT3


def smooth_step(x: Any, center: float, width: float) -> Any:
    """0 -> 1 step ``0.5 (1 + tanh((x - center)/width))``."""
    return 0.5 * (1.0 + np.tanh((x - center) / width))


@dataclass(frozen=True)
class AeroParams:
    """All coefficients of the truth model. Angles of attack/sideslip and nondimensional rates per
    rad, surfaces per deg, Mach dimensionless; thrust in lbf per throttle deg."""

    # lift (stability axes): CL = CL0 + CL_alpha(M) (alpha - CL_alpha3 alpha^3) + ...
    CL0: float = 0.04
    CL_alpha0: float = 3.2
    CL_alpha_mach2: float = 0.55
    CL_alpha3: float = 1.2
    CL_de: float = 0.0172
    CL_df: float = 0.0139
    CL_q: float = 0.5
    CL_lef: float = 0.0006
    # drag: CD = CD0 + CD_wave step(M) + k (1 - lef_relief dlef/dlef_max) (CL - CL_min_drag)^2 + ...
    CD0: float = 0.021
    CD_wave: float = 0.02
    mach_drag_rise: float = 0.95
    mach_drag_width: float = 0.04
    k_induced: float = 0.125
    CL_min_drag: float = 0.0
    lef_relief: float = 0.25
    CD_de2: float = 2.0e-5
    CD_df2: float = 2.0e-5
    CD_beta2: float = 0.5
    # pitch about the reference point: Cm = Cm0 + Cm_mach (M - mach_ref) + Cm_alpha(M) alpha + ...
    Cm0: float = -0.012
    Cm_mach: float = 0.011
    mach_ref: float = 0.65
    Cm_alpha0: float = -0.0056
    Cm_alpha_tuck: float = 0.22
    mach_tuck: float = 0.80
    mach_tuck_width: float = 0.07
    Cm_alpha2: float = 0.045
    Cm_de: float = -0.0123
    Cm_df: float = 0.00065
    Cm_q0: float = -2.962
    Cm_q_mach2: float = 1.5
    Cm_lef: float = -0.0001
    # lateral-directional (body axes)
    CY_beta: float = -1.0
    CY_p: float = 0.0
    CY_r: float = 0.4
    CY_da: float = 0.0
    CY_dh: float = -0.0003
    CY_dr: float = 0.003
    Cl_beta0: float = -0.06
    Cl_beta_alpha: float = -0.6
    Cl_p: float = -0.45
    Cl_r0: float = 0.04
    Cl_r_CL: float = 0.25
    Cl_da: float = -0.0021
    Cl_dh: float = -0.0010
    Cl_dr: float = 0.0003
    Cn_beta: float = 0.165
    Cn_p: float = -0.03
    Cn_r: float = -0.78
    # Flaperon yaw as large as the F-16's (Stevens & Lewis DNDA, alpha 0-5 deg: 0.00045 per deg),
    # with the adverse sign of a flaperon's induced drag: that table's low-alpha sign is proverse,
    # which puts a zero of r/da next to the Dutch roll (about -20 dB at 3.5 rad/s, 300 KIAS).
    Cn_da: float = 0.00045
    Cn_dh: float = -0.0002
    Cn_dr: float = -0.0012
    # leading-edge flap schedule: dlef = lef_max step(lef_gain alpha_deg + lef_bias)
    lef_gain: float = 1.38
    lef_bias_deg: float = 1.45
    lef_max_deg: float = 25.0
    # engine (Eq. 9): thrust command = throttle * thrust_per_deg * sigma^exp * (1 + mach_gain M)
    thrust_per_deg_sl: float = 90.0
    thrust_density_exp: float = 0.8
    thrust_mach_gain: float = 0.3
    omega_T_radps: float = 4.0
    zeta_T: float = 0.8
    thrust_z_in: float = 96.2
    """Water line (in) of the thrust line, which is parallel to body x."""


@dataclass(frozen=True)
class AeroCoefficients:
    """Body-axis force coefficients CX, CY, CZ and moment coefficients Cl, Cm, Cn about the
    reference point (nondimensional), plus the scheduled leading-edge flap ``dlef_deg``."""

    CX: Any
    CY: Any
    CZ: Any
    Cl: Any
    Cm: Any
    Cn: Any
    CL: Any
    CD: Any
    dlef_deg: Any


def leading_edge_flap_deg(alpha_rad: Any, p: AeroParams) -> Any:
    """Leading-edge flap (deg) scheduled with alpha: a smooth 0..lef_max saturation of the F-16
    linear schedule ``1.38 alpha_deg + 1.45``."""
    half = 0.5 * p.lef_max_deg
    return half * (1.0 + np.tanh((p.lef_gain * alpha_rad / DEG + p.lef_bias_deg - half) / half))


LINEAR_TERMS: tuple[str, ...] = ("beta", "phat", "qhat", "rhat", "de", "df", "da", "dh", "dr",
                                 "dlef")
"""Variables that enter the coefficients linearly with constant weights (:func:`linear_weights`)."""


@functools.lru_cache(maxsize=16)
def linear_weights(p: AeroParams) -> NDArray[np.float64]:
    """(10, 5) constant weights of :data:`LINEAR_TERMS` in the linear parts of CL, Cm, CY, Cl,
    Cn (columns in that order): one matrix product evaluates all of them for a batch."""
    k = np.zeros((len(LINEAR_TERMS), 5))
    row = {name: i for i, name in enumerate(LINEAR_TERMS)}
    for col, terms in enumerate((
            {"de": p.CL_de, "df": p.CL_df, "qhat": p.CL_q, "dlef": p.CL_lef},
            {"de": p.Cm_de, "df": p.Cm_df, "dlef": p.Cm_lef},
            {"beta": p.CY_beta, "phat": p.CY_p, "rhat": p.CY_r, "da": p.CY_da, "dh": p.CY_dh,
             "dr": p.CY_dr},
            {"phat": p.Cl_p, "rhat": p.Cl_r0, "da": p.Cl_da, "dh": p.Cl_dh, "dr": p.Cl_dr},
            {"beta": p.Cn_beta, "phat": p.Cn_p, "rhat": p.Cn_r, "da": p.Cn_da, "dh": p.Cn_dh,
             "dr": p.Cn_dr})):
        for name, value in terms.items():
            k[row[name], col] = value
    return k


def aero_coefficients(alpha_rad: Any, beta_rad: Any, mach: Any, phat: Any, qhat: Any, rhat: Any,
                      de_deg: Any, df_deg: Any, da_deg: Any, dh_deg: Any, dr_deg: Any,
                      p: AeroParams) -> AeroCoefficients:
    """The truth aerodynamic coefficients (see :class:`AeroParams` for the model)::

        CL = CL0 + CL_alpha0 (1 + CL_alpha_mach2 M^2) (alpha - CL_alpha3 alpha^3)
             + CL_de de + CL_df df + CL_q qhat + CL_lef dlef
        CD = CD0 + CD_wave step(M) + k_induced (1 - lef_relief dlef/lef_max) (CL - CL_min_drag)^2
             + CD_de2 de^2 + CD_df2 df^2 + CD_beta2 beta^2
        Cm = Cm0 + Cm_mach (M - mach_ref) + (Cm_alpha0 + Cm_alpha_tuck step(M)) alpha
             + Cm_alpha2 alpha^2 + Cm_de de + Cm_df df + Cm_q0 (1 + Cm_q_mach2 M^2) qhat
             + Cm_lef dlef
        CY = CY_beta beta + CY_p phat + CY_r rhat + CY_da da + CY_dh dh + CY_dr dr
        Cl = (Cl_beta0 + Cl_beta_alpha alpha) beta + Cl_p phat + (Cl_r0 + Cl_r_CL CL) rhat
             + Cl_da da + Cl_dh dh + Cl_dr dr
        Cn = Cn_beta beta + Cn_p phat + Cn_r rhat + Cn_da da + Cn_dh dh + Cn_dr dr

    The terms linear with constant weights are one matrix product (:func:`linear_weights`);
    the batch simulation evaluates this function four times per Runge-Kutta step."""
    a, b = alpha_rad, beta_rad
    dlef = leading_edge_flap_deg(a, p)
    terms = np.stack(np.broadcast_arrays(b, phat, qhat, rhat, de_deg, df_deg, da_deg, dh_deg,
                                         dr_deg, dlef), axis=-1)
    lin = terms @ linear_weights(p)
    m2 = mach * mach
    cl = p.CL0 + p.CL_alpha0 * (1.0 + p.CL_alpha_mach2 * m2) * (a - p.CL_alpha3 * a**3) \
        + lin[..., 0]
    k = p.k_induced * (1.0 - (p.lef_relief / p.lef_max_deg) * dlef)
    cd = (p.CD0 + p.CD_wave * smooth_step(mach, p.mach_drag_rise, p.mach_drag_width)
          + k * (cl - p.CL_min_drag) ** 2 + p.CD_de2 * de_deg**2 + p.CD_df2 * df_deg**2
          + p.CD_beta2 * b**2)
    cma = p.Cm_alpha0 + p.Cm_alpha_tuck * smooth_step(mach, p.mach_tuck, p.mach_tuck_width)
    cm = (p.Cm0 + p.Cm_mach * (mach - p.mach_ref) + (cma + p.Cm_alpha2 * a) * a
          + p.Cm_q0 * (1.0 + p.Cm_q_mach2 * m2) * qhat + lin[..., 1])
    cl_roll = (p.Cl_beta0 + p.Cl_beta_alpha * a) * b + p.Cl_r_CL * cl * rhat + lin[..., 3]
    ca, sa = np.cos(a), np.sin(a)
    return AeroCoefficients(CX=-cd * ca + cl * sa, CY=lin[..., 2], CZ=-cd * sa - cl * ca,
                            Cl=cl_roll, Cm=cm, Cn=lin[..., 4], CL=cl, CD=cd, dlef_deg=dlef)


def thrust_gain_lbf_per_deg(mach: Any, density_slugft3: Any, p: AeroParams) -> Any:
    """Steady thrust per throttle degree (lbf/deg), smooth in Mach and density (Eq. 9 input)."""
    return (p.thrust_per_deg_sl * (density_slugft3 / RHO0_SLUGFT3) ** p.thrust_density_exp
            * (1.0 + p.thrust_mach_gain * mach))
