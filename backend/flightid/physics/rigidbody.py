"""Flat-Earth six-degree-of-freedom rigid-body equations in body axes (methods.md section 11.4).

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
from numpy.typing import NDArray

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


def rigid_body_derivative(x: Any, force_body_lbf: Any, moment_cg_ftlbf: Any, mass_slug: float,
                          inertia_slugft2: NDArray[np.float64],
                          g_ftps2: float = G_FTPS2,
                          inertia_inv: NDArray[np.float64] | None = None) -> Any:
    """Time derivative of the 12-state rigid body (methods.md 11.4), shape ``(..., 12)``.

    ``m (v_dot + omega x v) = F + m g_body``; ``J omega_dot + omega x (J omega) = M``;
    Euler-angle kinematics; ``p_ned_dot = C_bn v``, ``h_dot = -down_dot``. ``inertia_inv``
    (optional) is the precomputed inverse of ``inertia_slugft2``.
    """
    x = np.asarray(x)
    u, v, w, p, q, r, phi, theta, psi = (x[..., i] for i in range(9))
    jmat = np.asarray(inertia_slugft2, dtype=float)
    jinv = np.linalg.inv(jmat) if inertia_inv is None else inertia_inv
    f = np.asarray(force_body_lbf) / mass_slug
    sf, cf = np.sin(phi), np.cos(phi)
    st, ct = np.sin(theta), np.cos(theta)
    sp, cp = np.sin(psi), np.cos(psi)
    u_dot = f[..., 0] - g_ftps2 * st - (q * w - r * v)
    v_dot = f[..., 1] + g_ftps2 * ct * sf - (r * u - p * w)
    w_dot = f[..., 2] + g_ftps2 * ct * cf - (p * v - q * u)
    omega = x[..., 3:6]
    omega_dot = (np.asarray(moment_cg_ftlbf) - cross(omega, omega @ jmat.T)) @ jinv.T
    qr = q * sf + r * cf
    # v_ned = C_bn v_body (see body_to_ned)
    north_dot = ct * cp * u + (sf * st * cp - cf * sp) * v + (cf * st * cp + sf * sp) * w
    east_dot = ct * sp * u + (sf * st * sp + cf * cp) * v + (cf * st * sp - sf * cp) * w
    down_dot = -st * u + sf * ct * v + cf * ct * w
    return np.stack([u_dot, v_dot, w_dot, omega_dot[..., 0], omega_dot[..., 1],
                     omega_dot[..., 2], p + qr * st / ct, q * cf - r * sf, qr / ct, north_dot,
                     east_dot, -down_dot], axis=-1)


def acceleration_at_point(a_cg_ftps2: Any, omega_radps: Any, omega_dot_radps2: Any,
                          r_point_ft: Any) -> Any:
    """Specific force (or acceleration) at a point ``r_point_ft`` (body axes, ft from the cg):
    ``a_s = a_cg + omega_dot x r + omega x (omega x r)`` (methods.md 1.3), shape ``(..., 3)``."""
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
