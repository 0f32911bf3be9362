"""NAVFIT-like transfer-function fitting with the CIFER cost (docs/method.md §7 and 8.5).

Model::

    T(s) = K (s^m + b_{m-1} s^{m-1} + ... + b_0) / (s^n + a_{n-1} s^{n-1} + ... + a_0) * exp(-tau s)

fitted with scipy.optimize.least_squares on :func:`flightid.identify.cost.residuals` over the
n_omega = 20 fit points (:func:`flightid.identify.cost.sample_response` on the coherent band),
from several deterministic starting points (a log-spread of pole/zero guesses plus seeded random
perturbations), tau bounded (default tau >= 0). Cramer-Rao bounds (docs/method.md §8.5): with S the
Jacobian of the cost residual vector r (sum r^2 = J), H = 2 S^T S (= 2 S_e^T diag(w) S_e),
CR_i = sqrt((H^-1)_ii), insensitivity I_i = 1/sqrt(H_ii).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.optimize import least_squares

from flightid.errors import FlightIdError
from flightid.identify.band import fit_band
from flightid.identify.cost import MIN_COHERENCE, FitPoints, residuals, sample_response

N_STARTS: int = 8


@dataclass(frozen=True)
class Factor:
    """One factor of a numerator or denominator: ``kind`` "real" -> (s + inv_T_radps),
    "complex" -> [zeta, omega_n_radps] = s^2 + 2 zeta omega_n s + omega_n^2, "origin" -> s."""

    kind: str
    inv_T_radps: float | None = None
    zeta: float | None = None
    omega_n_radps: float | None = None


@dataclass(frozen=True)
class TransferFunctionFit:
    """Result of :func:`fit_transfer_function`.

    ``num`` = K [1, b_{m-1}, ..., b_0] and ``den`` = [1, a_{n-1}, ..., a_0] (descending powers of
    s), ``tau_s``; ``params``/``names`` the fitted vector (K, b..., a..., tau) with ``cr`` its
    Cramer-Rao bounds and ``insensitivity``; ``cost`` J over ``points``.
    """

    K: float
    num: NDArray[np.float64]
    den: NDArray[np.float64]
    tau_s: float
    names: tuple[str, ...]
    params: NDArray[np.float64]
    cr: NDArray[np.float64]
    insensitivity: NDArray[np.float64]
    cost: float
    points: FitPoints
    zeros: tuple[Factor, ...]
    poles: tuple[Factor, ...]

    def response(self, freq_radps: ArrayLike) -> NDArray[np.complex128]:
        s = 1j * np.asarray(freq_radps, dtype=float)
        return np.polyval(self.num, s) / np.polyval(self.den, s) * np.exp(-self.tau_s * s)

    @property
    def cr_percent(self) -> NDArray[np.float64]:
        return 100.0 * self.cr / np.maximum(np.abs(self.params), 1e-300)

    def as_dict(self) -> dict[str, float]:
        """{name: value, name + "_cr": bound} of the fitted parameters."""
        out = {n: float(v) for n, v in zip(self.names, self.params)}
        out.update({f"{n}_cr": float(c) for n, c in zip(self.names, self.cr)})
        return out


def factor(poly: ArrayLike) -> tuple[Factor, ...]:
    """Factored form of a monic polynomial in s: first-order (1/T), second-order [zeta, omega_n]."""
    out: list[Factor] = []
    roots = np.roots(np.asarray(poly, dtype=float))
    for r in sorted(roots, key=lambda z: (abs(z), z.imag)):
        if abs(r) < 1e-12:
            out.append(Factor("origin"))
        elif abs(r.imag) <= 1e-9 * abs(r):
            out.append(Factor("real", inv_T_radps=float(-r.real)))
        elif r.imag > 0:
            wn = float(abs(r))
            out.append(Factor("complex", zeta=float(-r.real / wn), omega_n_radps=wn))
    return tuple(out)


def _model(theta: NDArray[np.float64], m: int, n: int, s: NDArray[np.complexfloating[Any, Any]],
           delay: bool) -> NDArray[np.complex128]:
    num = theta[0] * np.concatenate([[1.0], theta[1 : 1 + m]])
    den = np.concatenate([[1.0], theta[1 + m : 1 + m + n]])
    tau = theta[-1] if delay else 0.0
    return np.polyval(num, s) / np.polyval(den, s) * np.exp(-tau * s)


def _poly_from_roots(radps: NDArray[np.float64]) -> NDArray[np.float64]:
    """Monic coefficients (without the leading 1) of a polynomial with roots at -radps, paired into
    well-damped quadratics where possible (zeta = 0.5) so starts cover oscillatory modes too."""
    p = np.array([1.0])
    k = 0
    while k < radps.size:
        if k + 1 < radps.size:
            w = np.sqrt(radps[k] * radps[k + 1])
            p = np.polymul(p, [1.0, w, w * w])
            k += 2
        else:
            p = np.polymul(p, [1.0, radps[k]])
            k += 1
    return p[1:]


def fit_transfer_function(
    points: FitPoints,
    n_num: int,
    n_den: int,
    *,
    delay: bool = True,
    tau_bounds_s: tuple[float, float] = (0.0, np.inf),
    initial: ArrayLike | None = None,
    n_starts: int = N_STARTS,
    seed: int = 0,
) -> TransferFunctionFit:
    """Fit K (s^m + ...)/(s^n + ...) e^(-tau s) (m = ``n_num``, n = ``n_den``) to ``points``.

    ``initial``: an optional starting vector (K, b_{m-1..0}, a_{n-1..0}[, tau]) tried first.
    Starts are deterministic for a given ``seed``.
    """
    m, n = int(n_num), int(n_den)
    if m < 0 or n < 0 or m > n + 2:
        raise FlightIdError("bad_order", f"numerator order {m}, denominator order {n} not supported")
    s = 1j * points.freq_radps
    w_lo, w_hi = float(points.freq_radps.min()), float(points.freq_radps.max())
    names = ("K",) + tuple(f"b{i}" for i in range(m - 1, -1, -1)) + tuple(
        f"a{i}" for i in range(n - 1, -1, -1)
    ) + (("tau",) if delay else ())
    lo = np.full(len(names), -np.inf)
    hi = np.full(len(names), np.inf)
    if delay:
        lo[-1], hi[-1] = tau_bounds_s

    rng = np.random.default_rng(seed)
    starts: list[NDArray[np.float64]] = []
    if initial is not None:
        starts.append(np.asarray(initial, dtype=float))
    for k in range(n_starts):
        spread = np.geomspace(w_lo, w_hi, max(m, n) + 2)[1:-1]
        jitter = np.exp(rng.normal(0.0, 0.7, spread.size)) if k else np.ones(spread.size)
        b = _poly_from_roots((spread * jitter)[:m])
        a = _poly_from_roots((spread * jitter)[::-1][:n])
        tau0 = [min(max(0.0 if k == 0 else rng.uniform(0.0, 0.1), tau_bounds_s[0]), tau_bounds_s[1])]
        parts: list[ArrayLike] = [[1.0], b, a, *([tau0] if delay else [])]
        theta = np.concatenate(parts)
        # gain (and sign) matching the data at the band's middle point
        mid = points.n_omega // 2
        ratio = points.response[mid] / _model(theta, m, n, s[mid : mid + 1], delay)[0]
        theta[0] = np.abs(ratio) * (1.0 if ratio.real >= 0 else -1.0)
        starts.append(theta)

    def fun(theta: NDArray[np.float64]) -> NDArray[np.float64]:
        return residuals(_model(theta, m, n, s, delay), points)

    best = None
    for theta0 in starts:
        theta0 = np.clip(theta0, lo, hi)
        try:
            sol = least_squares(fun, theta0, bounds=(lo, hi), method="trf", x_scale="jac",
                                xtol=1e-12, ftol=1e-12, gtol=1e-12, max_nfev=2000)
        except ValueError:
            continue
        if best is None or sol.cost < best.cost:
            best = sol
    if best is None:
        raise FlightIdError("fit_failed", "transfer-function fit failed from every start")
    theta = best.x
    S = _jacobian(fun, theta)
    H = 2.0 * S.T @ S
    cr = np.sqrt(np.abs(np.diag(np.linalg.pinv(H))))
    ins = 1.0 / np.sqrt(np.maximum(np.diag(H), 1e-300))
    num = theta[0] * np.concatenate([[1.0], theta[1 : 1 + m]])
    den = np.concatenate([[1.0], theta[1 + m : 1 + m + n]])
    r = fun(theta)
    return TransferFunctionFit(
        float(theta[0]), num, den, float(theta[-1]) if delay else 0.0, names, theta, cr, ins,
        float(r @ r), points, factor(np.concatenate([[1.0], theta[1 : 1 + m]])), factor(den),
    )


def _jacobian(fun: Callable[[NDArray[np.float64]], NDArray[np.float64]], theta: NDArray[np.float64]
              ) -> NDArray[np.float64]:
    """Central-difference Jacobian, relative step 1e-6 (docs/method.md §8.5)."""
    cols = []
    for i in range(theta.size):
        h = 1e-6 * max(abs(theta[i]), 1e-3)
        tp, tm = theta.copy(), theta.copy()
        tp[i] += h
        tm[i] -= h
        cols.append((fun(tp) - fun(tm)) / (2 * h))
    return np.stack(cols, axis=1)


def fit_response(
    freq_radps: ArrayLike,
    response: ArrayLike,
    coherence: ArrayLike,
    n_num: int,
    n_den: int,
    *,
    band_radps: tuple[float, float] | None = None,
    min_coherence: float = MIN_COHERENCE,
    **kwargs: Any,
) -> TransferFunctionFit:
    """Fit a measured response over ``band_radps`` (default: the band of
    :func:`flightid.identify.band.fit_band`), sampled at the 20 CIFER fit points."""
    if band_radps is None:
        band_radps = fit_band(freq_radps, coherence, min_coherence)
        if band_radps is None:
            raise FlightIdError("no_coherent_band", f"no band with coherence >= {min_coherence}")
    points = sample_response(freq_radps, response, coherence, band_radps)
    return fit_transfer_function(points, n_num, n_den, **kwargs)
