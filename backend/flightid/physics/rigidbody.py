"""Flat-Earth six-degree-of-freedom rigid-body equations in body axes (docs/method.md §11.4).

State (last axis, 12 entries, :data:`RB_STATE_NAMES`): body velocities u, v, w (ft/s), body rates
p, q, r (rad/s), Euler angles phi, theta, psi (rad), position north, east (ft) and altitude h (ft,
up). Inputs: the total body-axis force without gravity (aerodynamic + propulsive, lbf), the moment
about the cg (ft*lbf), the mass (slug) and the inertia matrix about the cg (slug*ft^2, body axes,
``J[0, 2] = -Ixz``). Gravity is added here.

Every function accepts a leading batch dimension (``x`` of shape ``(..., 12)``) and complex
arguments (complex-step differentiation), and uses no state-dependent branches.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np

from flightid.conventions import G_FTPS2

RB_STATE_NAMES: tuple[str, ...] = ("u", "v", "w", "p", "q", "r", "phi", "theta", "psi",
                                   "north", "east", "h")
"""Rigid-body state, units ft/s, rad/s, rad, ft."""


def body_to_ned(phi: Any, theta: Any, psi: Any) -> Any:
    """Direction cosine matrix ``C`` (shape ``(..., 3, 3)``) with ``v_ned = C @ v_body``."""
    cf, sf = np.cos(phi), np.sin(phi)
    ct, st = np.cos(theta), np.sin(theta)
    cp, sp = np.cos(psi), np.sin(psi)
    return np.stack([
        np.stack([ct * cp, sf * st * cp - cf * sp, cf * st * cp + sf * sp], axis=-1),
        np.stack([ct * sp, sf * st * sp + cf * cp, cf * st * sp - sf * cp], axis=-1),
        np.stack([-st, sf * ct, cf * ct], axis=-1),
    ], axis=-2)


def cross(a: Any, b: Any) -> Any:
    """Cross product along the last axis (broadcasting; faster than ``np.cross`` for small
    batches and complex-step safe)."""
    a, b = np.asarray(a), np.asarray(b)
    a0, a1, a2 = a[..., 0], a[..., 1], a[..., 2]
    b0, b1, b2 = b[..., 0], b[..., 1], b[..., 2]
    return np.stack([a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0], axis=-1)


def gravity_body(phi: Any, theta: Any, g_ftps2: float = G_FTPS2) -> Any:
    """Gravity acceleration in body axes, ft/s^2, shape ``(..., 3)``."""
    return g_ftps2 * np.stack([-np.sin(theta), np.cos(theta) * np.sin(phi),
                               np.cos(theta) * np.cos(phi)], axis=-1)


def rigid_body_derivative(x: Any, force_body_lbf: Any, moment_cg_ftlbf: Any, mass_slug: Any,
                          inertia_slugft2: Any, g_ftps2: float = G_FTPS2,
                          inertia_inv: Any = None) -> Any:
    """Time derivative of the 12-state rigid body (docs/method.md §11.4), shape ``(..., 12)``.

    ``m (v_dot + omega x v) = F + m g_body``; ``J omega_dot + omega x (J omega) = M``;
    Euler-angle kinematics; ``p_ned_dot = C_bn v``, ``h_dot = -down_dot``. ``inertia_inv``
    (optional) is the precomputed inverse of ``inertia_slugft2``. ``mass_slug`` may be a scalar
    or one value per record (shape of the batch), ``inertia_slugft2`` a (3, 3) matrix or one per
    record (batch shape + (3, 3)).

    Written component by component (no stacking of intermediate vectors): the batch simulation
    calls it four times per Runge-Kutta step, so the number of numpy calls is what costs.
    """
    x = np.asarray(x)
    u, v, w, p, q, r, phi, theta, psi = (x[..., i] for i in range(9))
    jmat = np.asarray(inertia_slugft2, dtype=float)
    jinv = np.linalg.inv(jmat) if inertia_inv is None else np.asarray(inertia_inv)
    f = np.asarray(force_body_lbf) / np.asarray(mass_slug)[..., None]
    sf, cf = np.sin(phi), np.cos(phi)
    st, ct = np.sin(theta), np.cos(theta)
    sp, cp = np.sin(psi), np.cos(psi)
    out = np.empty(x.shape[:-1] + (12,), dtype=np.result_type(x, f, moment_cg_ftlbf, float))
    gct = g_ftps2 * ct
    out[..., 0] = f[..., 0] - g_ftps2 * st - (q * w - r * v)
    out[..., 1] = f[..., 1] + gct * sf - (r * u - p * w)
    out[..., 2] = f[..., 2] + gct * cf - (p * v - q * u)
    omega = x[..., 3:6]
    # J omega and J^-1 (M - omega x J omega); one matrix for all records or one per record
    if jmat.ndim == 2:
        torque = np.asarray(moment_cg_ftlbf) - cross(omega, omega @ jmat.T)
        out[..., 3:6] = torque @ jinv.T
    else:
        h = np.matmul(jmat, omega[..., None])[..., 0]
        torque = np.asarray(moment_cg_ftlbf) - cross(omega, h)
        out[..., 3:6] = np.matmul(jinv, torque[..., None])[..., 0]
    qr = q * sf + r * cf
    out[..., 6] = p + qr * st / ct
    out[..., 7] = q * cf - r * sf
    out[..., 8] = qr / ct
    # v_ned = C_bn v_body (see body_to_ned)
    stcp, stsp = st * cp, st * sp
    out[..., 9] = ct * cp * u + (sf * stcp - cf * sp) * v + (cf * stcp + sf * sp) * w
    out[..., 10] = ct * sp * u + (sf * stsp + cf * cp) * v + (cf * stsp - sf * cp) * w
    out[..., 11] = st * u - sf * ct * v - cf * ct * w
    return out


def acceleration_at_point(a_cg_ftps2: Any, omega_radps: Any, omega_dot_radps2: Any,
                          r_point_ft: Any) -> Any:
    """Specific force (or acceleration) at a point ``r_point_ft`` (body axes, ft from the cg):
    ``a_s = a_cg + omega_dot x r + omega x (omega x r)`` (docs/method.md §1 item 3), shape ``(..., 3)``."""
    r = np.broadcast_to(np.asarray(r_point_ft, dtype=float), np.shape(a_cg_ftps2))
    return (np.asarray(a_cg_ftps2) + cross(omega_dot_radps2, r)
            + cross(omega_radps, cross(omega_radps, r)))


def rk4_step(f: Callable[..., Any], x: Any, dt_s: float, *args: Any) -> Any:
    """One classical Runge-Kutta step of ``x_dot = f(x, *args)`` (inputs held over the step)."""
    k1 = f(x, *args)
    k2 = f(x + 0.5 * dt_s * k1, *args)
    k3 = f(x + 0.5 * dt_s * k2, *args)
    k4 = f(x + dt_s * k3, *args)
    return x + dt_s / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
