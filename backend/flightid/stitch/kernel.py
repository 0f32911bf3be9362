"""Compiled core of the stitched model: forces, state derivative and the RK4 loop (numba).

The equations are those of :mod:`flightid.stitch.model` (module docstring; docs/method.md §11.4):
table look-up at the scheduling speed (linear between grid points, ends held), aero + thrust
force and moment about the cg ``sigma(h) (F0a + A dx + B_s dd) + B_T T``, and the rigid-body
equations of :func:`flightid.physics.rigidbody.rigid_body_derivative` (gravity and kinematics
exact), plus the first-order airspeed filter ``vs' = (Vt - vs) / tau_f``.

Why compiled: one aircraft at 100 Hz is 400 derivative evaluations per simulated second; with
numpy each costs ~100-200 us of per-call overhead whatever the batch size (measured: real-time
factor 12-20x for one aircraft), far from the 200x the project asks. Compiled, a step costs a few
microseconds. The rigid-body lines repeat :mod:`flightid.physics.rigidbody` because numba cannot
call numpy-level Python; ``tests/unit/stitch/test_stitch_kernel.py`` holds them equal to it.

Array layout: table rows ``(n_grid, 6*13 + 7)``: force/moment block ``[F0a | A (6) | B_s (5) |
B_T]`` row-major per force row, then U0, W0 and the five trim surfaces; ``slope`` the per-ft/s
increments to the next grid point. States ``(N, 13)`` as :data:`flightid.stitch.model.STATE_NAMES`,
controls ``(N, 6)``, wind ``(N, 6)`` (zeros for calm air).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit
from numpy.typing import NDArray

from flightid.conventions import G_FTPS2

NK = 6 * 13
_G = G_FTPS2


@njit(cache=True, fastmath=False)
def _interp_index(grid: NDArray[np.float64], v: float) -> tuple[int, float]:
    """(k, vc): the clamped value and the index of the grid interval holding it."""
    n = grid.size
    vc = min(max(v, grid[0]), grid[n - 1])
    lo, hi = 0, n  # searchsorted(side="right") - 1
    while lo < hi:
        mid = (lo + hi) // 2
        if grid[mid] <= vc:
            lo = mid + 1
        else:
            hi = mid
    k = min(lo - 1, n - 2)
    return k, vc


@njit(cache=True, fastmath=False)
def _sigma(h_grid: NDArray[np.float64], sigma: NDArray[np.float64], h: float) -> float:
    """Density ratio at altitude ``h`` (ft), linear in the table, ends held (as np.interp)."""
    n = h_grid.size
    if h <= h_grid[0]:
        return sigma[0]
    if h >= h_grid[n - 1]:
        return sigma[n - 1]
    k, _ = _interp_index(h_grid, h)
    s = (sigma[k + 1] - sigma[k]) / (h_grid[k + 1] - h_grid[k])
    return s * (h - h_grid[k]) + sigma[k]


@njit(cache=True, fastmath=False)
def forces_into(x: NDArray[np.float64], u: NDArray[np.float64], w: NDArray[np.float64],
                table: NDArray[np.float64], slope: NDArray[np.float64],
                grid: NDArray[np.float64], h_grid: NDArray[np.float64],
                sigma: NDArray[np.float64], quasi_static: bool, F: NDArray[np.float64],
                vt_out: NDArray[np.float64]) -> None:
    """Force and moment about the cg (N, 6) into ``F`` and air-relative Vt (N,) into ``vt_out``."""
    z = np.empty(12)
    for n in range(x.shape[0]):
        ua, va, wa = x[n, 0] - w[n, 0], x[n, 1] - w[n, 1], x[n, 2] - w[n, 2]
        vt = math.sqrt(ua * ua + va * va + wa * wa)
        vt_out[n] = vt
        k, vc = _interp_index(grid, vt if quasi_static else x[n, 12])
        dv = vc - grid[k]
        z[0] = 1.0
        z[1] = ua - (table[k, NK] + slope[k, NK] * dv)
        z[2] = va
        z[3] = wa - (table[k, NK + 1] + slope[k, NK + 1] * dv)
        z[4] = x[n, 3] - w[n, 3]
        z[5] = x[n, 4] - w[n, 4]
        z[6] = x[n, 5] - w[n, 5]
        for j in range(5):
            z[7 + j] = u[n, j] - (table[k, NK + 2 + j] + slope[k, NK + 2 + j] * dv)
        s = _sigma(h_grid, sigma, x[n, 11])
        for i in range(6):
            base = 13 * i
            acc = 0.0
            for j in range(12):
                acc += (table[k, base + j] + slope[k, base + j] * dv) * z[j]
            F[n, i] = s * acc + (table[k, base + 12] + slope[k, base + 12] * dv) * u[n, 5]


@njit(cache=True, fastmath=False)
def derivative_into(x: NDArray[np.float64], u: NDArray[np.float64], w: NDArray[np.float64],
                    table: NDArray[np.float64], slope: NDArray[np.float64],
                    grid: NDArray[np.float64], h_grid: NDArray[np.float64],
                    sigma: NDArray[np.float64], mass: float, J: NDArray[np.float64],
                    Jinv: NDArray[np.float64], tau_f: float, quasi_static: bool,
                    F: NDArray[np.float64], vt: NDArray[np.float64],
                    out: NDArray[np.float64]) -> None:
    """dx/dt (N, 13) into ``out`` (``F``, ``vt`` are work arrays of shapes (N, 6), (N,))."""
    forces_into(x, u, w, table, slope, grid, h_grid, sigma, quasi_static, F, vt)
    for n in range(x.shape[0]):
        uu, vv, ww = x[n, 0], x[n, 1], x[n, 2]
        p, q, r = x[n, 3], x[n, 4], x[n, 5]
        sf, cf = math.sin(x[n, 6]), math.cos(x[n, 6])
        st, ct = math.sin(x[n, 7]), math.cos(x[n, 7])
        sp, cp = math.sin(x[n, 8]), math.cos(x[n, 8])
        gct = _G * ct
        out[n, 0] = F[n, 0] / mass - _G * st - (q * ww - r * vv)
        out[n, 1] = F[n, 1] / mass + gct * sf - (r * uu - p * ww)
        out[n, 2] = F[n, 2] / mass + gct * cf - (p * vv - q * uu)
        h0 = J[0, 0] * p + J[0, 1] * q + J[0, 2] * r
        h1 = J[1, 0] * p + J[1, 1] * q + J[1, 2] * r
        h2 = J[2, 0] * p + J[2, 1] * q + J[2, 2] * r
        t0 = F[n, 3] - (q * h2 - r * h1)
        t1 = F[n, 4] - (r * h0 - p * h2)
        t2 = F[n, 5] - (p * h1 - q * h0)
        out[n, 3] = Jinv[0, 0] * t0 + Jinv[0, 1] * t1 + Jinv[0, 2] * t2
        out[n, 4] = Jinv[1, 0] * t0 + Jinv[1, 1] * t1 + Jinv[1, 2] * t2
        out[n, 5] = Jinv[2, 0] * t0 + Jinv[2, 1] * t1 + Jinv[2, 2] * t2
        qr = q * sf + r * cf
        out[n, 6] = p + qr * st / ct
        out[n, 7] = q * cf - r * sf
        out[n, 8] = qr / ct
        stcp, stsp = st * cp, st * sp
        out[n, 9] = ct * cp * uu + (sf * stcp - cf * sp) * vv + (cf * stcp + sf * sp) * ww
        out[n, 10] = ct * sp * uu + (sf * stsp + cf * cp) * vv + (cf * stsp - sf * cp) * ww
        out[n, 11] = st * uu - sf * ct * vv - cf * ct * ww
        out[n, 12] = (vt[n] - x[n, 12]) / tau_f


@njit(cache=True, fastmath=False)
def rk4_into(X: NDArray[np.float64], U: NDArray[np.float64], Um: NDArray[np.float64],
             W: NDArray[np.float64], Wm: NDArray[np.float64], h: float,
             table: NDArray[np.float64], slope: NDArray[np.float64],
             grid: NDArray[np.float64], h_grid: NDArray[np.float64],
             sigma: NDArray[np.float64], mass: float, J: NDArray[np.float64],
             Jinv: NDArray[np.float64], tau_f: float) -> None:
    """Fixed-step RK4 over ``X`` (n_t, N, 13) from ``X[0]``; controls ``U`` (n_t, N, 6) and their
    midpoints ``Um`` (n_t - 1, N, 6); wind ``W`` (n_t, N, 6) and ``Wm`` (n_t - 1, N, 6)."""
    nt, nb = X.shape[0], X.shape[1]
    F = np.empty((nb, 6))
    vt = np.empty(nb)
    k1 = np.empty((nb, 13))
    k2 = np.empty((nb, 13))
    k3 = np.empty((nb, 13))
    k4 = np.empty((nb, 13))
    xs = np.empty((nb, 13))
    x = X[0].copy()
    # a run-time False, not the literal: a literal argument types (and compiles, ~1.5 s cold)
    # a second specialization of derivative_into and forces_into beside the model's own
    quasi_static = nt < 0
    for t in range(nt - 1):
        derivative_into(x, U[t], W[t], table, slope, grid, h_grid, sigma, mass, J, Jinv,
                        tau_f, quasi_static, F, vt, k1)
        for n in range(nb):
            for i in range(13):
                xs[n, i] = x[n, i] + (0.5 * h) * k1[n, i]
        derivative_into(xs, Um[t], Wm[t], table, slope, grid, h_grid, sigma, mass, J, Jinv,
                        tau_f, quasi_static, F, vt, k2)
        for n in range(nb):
            for i in range(13):
                xs[n, i] = x[n, i] + (0.5 * h) * k2[n, i]
        derivative_into(xs, Um[t], Wm[t], table, slope, grid, h_grid, sigma, mass, J, Jinv,
                        tau_f, quasi_static, F, vt, k3)
        for n in range(nb):
            for i in range(13):
                xs[n, i] = x[n, i] + h * k3[n, i]
        derivative_into(xs, U[t + 1], W[t + 1], table, slope, grid, h_grid, sigma, mass, J,
                        Jinv, tau_f, quasi_static, F, vt, k4)
        for n in range(nb):
            for i in range(13):
                x[n, i] = x[n, i] + (h / 6.0) * (k1[n, i] + 2.0 * (k2[n, i] + k3[n, i])
                                                 + k4[n, i])
                X[t + 1, n, i] = x[n, i]


def warm() -> None:
    """Compile the kernels for the argument types :mod:`flightid.stitch.model` passes (C-ordered
    float64 arrays, float scalars, a bool), so numba's on-disk cache (``cache=True``: beside the
    sources when that folder is writable, else ``NUMBA_CACHE_DIR`` or the user's cache folder)
    holds them before the first stitch: a cold compile costs 2-4 s of CPU. Run by the Docker
    build (the image's code folder is read-only at run time)."""
    n, n_grid = 2, 3
    x, u, w = np.ones((n, 13)), np.zeros((n, 6)), np.zeros((n, 6))
    table = np.ones((n_grid, NK + 7))
    slope, grid = np.zeros_like(table), np.arange(float(n_grid)) + 1.0
    h_grid, sigma, J = np.array([0.0, 1.0]), np.ones(2), np.eye(3)
    F, vt, out = np.empty((n, 6)), np.empty(n), np.empty((n, 13))
    forces_into(x, u, w, table, slope, grid, h_grid, sigma, False, F, vt)
    derivative_into(x, u, w, table, slope, grid, h_grid, sigma, 1.0, J, J, 1.0, False, F, vt, out)
    X, U = np.ones((2, n, 13)), np.zeros((2, n, 6))
    rk4_into(X, U, U[:1].copy(), U.copy(), U[:1].copy(), 0.01, table, slope, grid, h_grid, sigma,
             1.0, J, J, 1.0)
