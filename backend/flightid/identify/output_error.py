"""Output error on whole transient records: in the frequency domain (docs/method.md §T3) and
in the time domain (T4), on the structures of :mod:`flightid.identify.structures` (Eqs. 7/8,
reduced ones, any subset of surfaces), with ordinary and colored-residual Cramér-Rao bounds
(T5, :mod:`flightid.identify.bounds`) and the adequacy diagnostics of T6. Results are
:class:`~flightid.identify.derivid.PointModelResult` like the sweep path's, with ``method`` set.

Records are :class:`~flightid.identify.fourier.TransientRecord` (perturbations from trim, inputs
in deg / lbf, outputs in the units of the structures module). Several records of one test point
are fitted together, each with its own nuisance terms.

T3, Fourier-transform output error (Klein & Morelli ch. 7)
    On the grid ``w_k`` (:func:`~flightid.identify.fourier.frequency_grid`), the finite Fourier
    transforms of the outputs Z and inputs U of each record are compared with
    ``Y = T(jw) U + N_x(jw) (x0 - xT e^(-jwT)) + b (1 - e^(-jwT))/(jw)``, where
    ``N_x = P(jw) [(H0 + jw H1)(jwM - F)^-1 M - H1]`` carries the states at the start and at the
    end of the record (from ``M xdot = F x + G u`` transformed over [0, T]) and ``b`` an output
    bias. A transient that has not returned to trim at its end (a phugoid in progress) is exact
    this way, not leaked. The nuisance terms ``xT`` (always), ``x0`` and ``b`` (options) enter
    linearly and are solved by linear least squares at every evaluation (variable projection),
    so the search runs over the model parameters only. Cost ``J = sum_k e_k^H S^-1 e_k`` with S
    the residual spectral density, relaxed (S fixed, minimise, update, until J changes < 0.1 %).
    It never integrates the model, so an unstable airframe flown in closed loop is no problem.
T4, time-domain output error (maximum likelihood, Maine & Iliff RP-1168; Jategaonkar ch. 4)
    The model is simulated with the measured inputs (exact first-order-hold discretization:
    inputs linear between samples, as measured surfaces are; input delays by interpolation; Pade
    sensor delays as states); ``J = 1/2 sum v^T R^-1 v`` with R relaxed as above. The initial
    state ``x0`` and output biases ``b`` enter linearly and are solved at every evaluation as
    in T3. When the model is unstable (``stabilize="auto"``: any root of the start model or of
    the T3 result with ``Re(lam) T > 2``), the simulation is replaced by the one-step predictor
    of a steady-state Kalman filter (filter error, Jategaonkar ch. 5): ``x+ = A x + B u + K (z -
    y)``, K from the discrete Riccati equation with process noise ``Q = sigma_u^2 B B^T`` (a
    fraction of the input variance) and the current R, so the unstable mode is held by the
    measurements instead of diverging. ``method`` says which form ran (``output_error`` or
    ``output_error (filter error)``).

Both use Levenberg-Marquardt (``scipy.optimize.least_squares``) on the whitened residuals in
parameters scaled by their start values; the optimizer's Jacobian by forward differences,
the sensitivities for the bounds by central differences. Every Jacobian is one batched
evaluation of all perturbed models (``whitened_many``): in T3 the resolvent on the grid from
one eigendecomposition per model, in T4 one compiled simulation of the batch with the initial
state and biases fitted inside it (:mod:`flightid.identify.oe_kernel`); the matrices of the
batch come straight from the structure's affine layout. This is what makes one axis of one
test point take a fraction of a second (``bench/bench_transient.py``).
A delay that converges to 0 is fixed there and reported ``at_bound``.

Bounds reported (ParameterEstimate fields): ``cr_percent`` and ``cr`` are the **corrected**
(colored-residual) bound, the one the guidelines (CR <= 20 %) and a reviewer use;
``cr_scaled_percent`` is the ordinary bound (``I^-1`` with the estimated R or S, hence
residual-scaled); ``cr_colored_percent`` repeats the corrected one; ``insensitivity_percent`` is
``1/sqrt(I_ii)``. ``j_total`` is J of the method, ``j_ave`` = J per residual (0.5 for white
residuals at the optimum in both methods; not the CIFER J_ave of the sweep path).
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, replace
from typing import Any, cast

import numpy as np
import scipy.linalg
import scipy.optimize
import scipy.signal
from numpy.typing import NDArray

from flightid.errors import FlightIdError
from flightid.identify import bounds, diagnostics, oe_kernel
from flightid.identify.derivid import (
    CORRELATION_MAX,
    CR_MAX_PERCENT,
    INSENSITIVITY_MAX_PERCENT,
    GuidelineFlags,
    ParameterEstimate,
    PointModelResult,
    ResponseCost,
    _affine,
    _physical,
    exceeds,
)
from flightid.identify.fourier import TransientRecord, fourier_transform, frequency_grid
from flightid.identify.structures import ModelStructure, ParameterSet, at_bound, fix_at_bounds, parameter_set
from flightid.interpolation import delayed_columns
from flightid.linear.modes import name_modes
from flightid.linear.statespace import StateSpaceModel

RELAX_TOL: float = 1e-3
"""Relaxation ends when J changes by less than this (relative)."""
MAX_RELAX: int = 6
MAX_NFEV: int = 400
LM_TOL: float = 1e-8
"""Relative cost and step tolerance of each Levenberg-Marquardt pass (T8 asks for 1e-4 in the
cost; the parameters then agree with a 1e-10 run to about 1e-6 of their bounds)."""
JAC_STEP: float = 1.5e-8
"""Forward-difference step of the optimizer's Jacobian (the square root of the machine
epsilon, as MINPACK's), relative to a scaled parameter (the parameters are scaled by their
start values, so about 1)."""
UNSTABLE_GROWTH: float = 2.0
"""``stabilize="auto"`` uses the filter form when a root has ``Re(lam) T`` above this (the
unstable mode grows e^2 = 7.4 times over the record)."""
PROCESS_NOISE_FRACTION: float = 0.05
"""Process noise of the filter-error predictor: this fraction of each input's standard
deviation, entering through the input matrix."""


# --------------------------------------------------------------------------- the problems
Weight = NDArray[np.inexact[Any]]
"""A weight ``L^-1`` or a raw residual: real in the time domain, complex in the frequency domain."""


def _lstsq(A: NDArray[np.float64], b: NDArray[np.float64]) -> NDArray[np.float64]:
    """Least squares by the normal equations of the column-normalized ``A`` (tall, few
    columns: 20-50x faster than an SVD here); nearly dependent columns get a tiny ridge."""
    d = np.sqrt(np.einsum("ij,ij->j", A, A))
    d = np.where(d > 0, d, 1.0)
    An = A / d
    G = An.T @ An
    G[np.diag_indices_from(G)] += 1e-10
    return np.linalg.solve(G, An.T @ b) / d


def _lstsq_many(A: NDArray[np.float64], b: NDArray[np.float64]) -> NDArray[np.float64]:
    """:func:`_lstsq` of a batch: ``A`` (nb, r, c), ``b`` (nb, r) -> (nb, c)."""
    d = np.sqrt(np.einsum("bij,bij->bj", A, A))
    d = np.where(d > 0, d, 1.0)
    An = A / d[:, None, :]
    G = np.matmul(np.swapaxes(An, 1, 2), An)
    G[:, np.arange(G.shape[1]), np.arange(G.shape[1])] += 1e-10
    rhs = np.einsum("bij,bi->bj", An, b)
    return np.linalg.solve(G, rhs[..., None])[..., 0] / d


Stack = dict[str, NDArray[np.float64]]
"""The matrices of a batch of models (``M F G H0 H1 input_delay_s output_pade_s``), each with a
first batch axis."""


def _resolvent_products(S: Stack, w: NDArray[np.float64], rhs: NDArray[np.float64]
                        ) -> NDArray[np.complex128]:
    """``(H0 + jw H1) (jw M - F)^-1 rhs`` for a stack (nb, K, p, c), by the eigenvectors of
    ``A = M^-1 F``: ``(sM - F)^-1 = V diag(1/(s - lam)) V^-1 M^-1``, so the K frequencies
    cost one eigendecomposition per model and products instead of K complex solves (6x
    faster). A nearly defective ``A`` (eigenvector condition > 1e8) takes the solves."""
    s = 1j * w[None, :, None, None]
    Hs = S["H0"][:, None] + s * S["H1"][:, None]                         # (nb, K, p, n)
    A = np.linalg.solve(S["M"], S["F"])
    lam, V = np.linalg.eig(A)
    if np.all(np.isfinite(lam)) and np.max(np.linalg.cond(V)) < 1e8:
        Q = np.linalg.solve(V, np.linalg.solve(S["M"], rhs + 0j))        # (nb, n, c)
        HV = Hs @ V[:, None]                                             # (nb, K, p, n)
        R = 1.0 / (1j * w[None, :, None] - lam[:, None, :])              # (nb, K, n)
        return HV @ (R[..., None] * Q[:, None])
    Msk = s * S["M"][:, None] - S["F"][:, None]
    X = np.linalg.solve(Msk, np.broadcast_to(rhs[:, None] + 0j, (*Msk.shape[:2], *rhs.shape[1:])))
    return Hs @ X


def _solve_normal(G: NDArray[np.float64], rhs: NDArray[np.float64]) -> NDArray[np.float64]:
    """Normal equations ``G beta = rhs`` of a batch ((nb, c, c), (nb, c, 1)), column-normalized
    with the tiny ridge of :func:`_lstsq`."""
    d = np.sqrt(np.clip(np.einsum("bii->bi", G), 0.0, None))
    d = np.where(d > 0, d, 1.0)
    Gn = G / (d[:, :, None] * d[:, None, :])
    Gn[:, np.arange(G.shape[1]), np.arange(G.shape[1])] += 1e-10
    return np.linalg.solve(Gn, rhs / d[:, :, None]) / d[:, :, None]


def _stack(models: Sequence[StateSpaceModel]) -> Stack:
    """The matrices of ``models`` stacked along a first batch axis."""
    return {k: np.stack([getattr(m, k) for m in models]) for k in
            ("M", "F", "G", "H0", "H1", "input_delay_s", "output_pade_s")}


def _expm_many(A: NDArray[np.float64]) -> NDArray[np.float64]:
    """``expm`` of a stack (nb, n, n) by scaling and squaring with a degree-12 Taylor
    polynomial (relative error below 1e-13 after scaling to norm <= 1/2); vectorized over the
    batch, where scipy's stacked expm loops in Python (5 ms per matrix)."""
    norm = float(np.max(np.sum(np.abs(A), axis=-1))) if A.size else 0.0
    sq = max(0, int(math.ceil(math.log2(norm / 0.5)))) if norm > 0.5 else 0
    X = A / 2.0**sq
    E = np.broadcast_to(np.eye(A.shape[-1]), A.shape).copy()
    term = E.copy()
    for k in range(1, 13):
        term = term @ X / k
        E = E + term
    for _ in range(sq):
        E = E @ E
    return E


def _augmented_many(S: Stack) -> tuple[NDArray[np.float64], ...]:
    """:meth:`StateSpaceModel.augmented_abcd` of a stack (the Pade-delayed outputs must be the
    same in the whole batch)."""
    A = cast(NDArray[np.float64], np.linalg.solve(S["M"], S["F"]))
    B = cast(NDArray[np.float64], np.linalg.solve(S["M"], S["G"]))
    C: NDArray[np.float64] = S["H0"] + S["H1"] @ A
    D: NDArray[np.float64] = S["H1"] @ B
    tau = S["output_pade_s"]
    k = np.flatnonzero(tau[0] > 0)
    if k.size == 0:
        return A, B, C, D
    a = 2.0 / tau[:, k]                                                # (nb, nk)
    nb, n, nk = A.shape[0], A.shape[1], k.size
    Aa = np.zeros((nb, n + nk, n + nk))
    Aa[:, :n, :n] = A
    Aa[:, n:, :n] = a[:, :, None] * C[:, k]
    Aa[:, n:, n:] = -a[:, :, None] * np.eye(nk)
    Ba = np.concatenate([B, a[:, :, None] * D[:, k]], axis=1)
    Ca = np.concatenate([C, np.zeros((nb, C.shape[1], nk))], axis=2)
    Da = D.copy()
    Ca[:, k] = np.concatenate([-C[:, k], np.broadcast_to(2.0 * np.eye(nk), (nb, nk, nk))],
                              axis=2)
    Da[:, k] = -D[:, k]
    return Aa, Ba, Ca, Da


class _Problem:
    """Residuals of one method for all records: ``whitened(model, W)`` -> list of (N, q) real
    arrays, ``raw(model)`` -> list of (N, p) residuals for the weight update, ``s0`` the
    variance of one whitened residual at the optimum, ``cost(blocks)``."""

    s0: float = 1.0
    outputs: tuple[str, ...]
    options: dict[str, Any]

    def whitened(self, model: StateSpaceModel, W: Weight) -> list[NDArray[np.float64]]:
        raise NotImplementedError

    def whitened_many(self, S: Stack, models: Sequence[StateSpaceModel], W: Weight
                      ) -> list[list[NDArray[np.float64]]]:
        """:meth:`whitened` of each model of a batch (the models of one finite-difference
        Jacobian), given as a :data:`Stack` ``S`` and a sequence ``models`` (which may build the
        :class:`StateSpaceModel` lazily); the problems override it with one vectorized
        evaluation of the stack."""
        return [self.whitened(m, W) for m in models]

    def weight(self, model: StateSpaceModel) -> Weight:
        """``L^-1`` with ``L L^H`` the residual covariance (time) or spectral density."""
        v = np.concatenate(self.raw(model))
        C = (v.T @ np.conj(v)) / v.shape[0]
        C = 0.5 * (C + np.conj(C.T)) + 1e-12 * np.trace(C).real / C.shape[0] * np.eye(C.shape[0])
        return np.linalg.inv(np.linalg.cholesky(C))

    def raw(self, model: StateSpaceModel) -> list[Weight]:
        raise NotImplementedError

    cost_factor: float = 0.5
    """J = cost_factor * (sum of squared whitened residuals): 1/2 in the time domain (T4),
    1 in the frequency domain (T3, ``e^H S^-1 e``)."""

    def cost(self, blocks: Sequence[NDArray[np.float64]]) -> float:
        return self.cost_factor * float(sum(np.sum(b * b) for b in blocks))


class _FrequencyProblem(_Problem):
    s0 = 0.5
    cost_factor = 1.0

    def __init__(self, structure: ModelStructure, records: Sequence[TransientRecord],
                 freq_radps: NDArray[np.float64], x0: bool, x_end: bool, bias: bool) -> None:
        self.outputs = structure.outputs
        self.w = freq_radps
        self.data: list[tuple[NDArray[np.complex128], NDArray[np.complex128],
                              NDArray[np.complex128], NDArray[np.complex128]]] = []
        for r in records:
            Z = fourier_transform(r.output_matrix(structure.outputs), r.dt_s, freq_radps)
            U = fourier_transform(r.input_matrix(structure.inputs), r.dt_s, freq_radps)
            N = r.time_s.size
            eT = np.exp(-1j * freq_radps * N * r.dt_s)
            const = r.dt_s * (1 - eT) / (1 - np.exp(-1j * freq_radps * r.dt_s))
            self.data.append((Z, U, eT, const))
        self.flags = (x0, x_end, bias)
        self.options = {"x0": x0, "x_end": x_end, "bias": bias,
                        "freq_radps": [float(w) for w in freq_radps]}

    def _parts(self, model: StateSpaceModel
               ) -> list[tuple[NDArray[np.complex128], NDArray[np.complex128] | None]]:
        """Per record: complex residual before projection (K, p) and nuisance columns
        (K, p, n_beta)."""
        w = self.w
        s = 1j * w[:, None, None]
        T = model.frequency_response(w)                            # (K, p, m)
        pade = (2.0 - 1j * w[:, None] * model.output_pade_s) / (2.0 + 1j * w[:, None]
                                                                 * model.output_pade_s)
        Nx = np.zeros((w.size, len(self.outputs), 0), dtype=complex)
        x0, x_end, bias = self.flags
        if x0 or x_end:
            X = np.linalg.solve(s * model.M - model.F, np.broadcast_to(model.M + 0j, (
                w.size, *model.M.shape)))
            Nx = pade[:, :, None] * ((model.H0 + s * model.H1) @ X - model.H1)  # (K, p, n)
        out: list[tuple[NDArray[np.complex128], NDArray[np.complex128] | None]] = []
        p = len(self.outputs)
        for Z, U, eT, const in self.data:
            e = Z - np.einsum("kpm,km->kp", T, U)
            cols = []
            if x0:
                cols.append(Nx)
            if x_end:
                cols.append(-Nx * eT[:, None, None])
            if bias:
                cols.append(const[:, None, None] * np.eye(p)[None])
            out.append((e, np.concatenate(cols, axis=2) if cols else None))
        return out

    def raw(self, model: StateSpaceModel) -> list[Weight]:
        # the whitened residual with W = I is the raw one, as real and imaginary halves
        p = len(self.outputs)
        return [b[:, :p] + 1j * b[:, p:] for b in self.whitened(model, np.eye(p))]

    @staticmethod
    def _solve(e: NDArray[np.complex128], phi: NDArray[np.complex128] | None, W: Weight
               ) -> tuple[NDArray[np.float64], NDArray[np.complex128]]:
        """(whitened real residual (K, 2p), unwhitened complex residual (K, p)) after the
        nuisance terms are fitted in the whitened metric."""
        ew = e @ W.T
        K, p = e.shape
        if phi is None:
            rw = ew
        else:
            pw = np.einsum("ij,kjb->kib", W, phi)
            A = np.concatenate([pw.real.reshape(K * p, -1), pw.imag.reshape(K * p, -1)])
            b = np.concatenate([ew.real.ravel(), ew.imag.ravel()])
            beta = _lstsq(A, b)
            rw = ew - pw @ beta
            e = e - phi @ beta
        return np.concatenate([rw.real, rw.imag], axis=1), e

    def whitened(self, model: StateSpaceModel, W: Weight) -> list[NDArray[np.float64]]:
        return self.whitened_many(_stack([model]), [model], W)[0]

    def whitened_many(self, S: Stack, models: Sequence[StateSpaceModel], W: Weight
                      ) -> list[list[NDArray[np.float64]]]:
        """The batch in one evaluation: the resolvent ``(jwM - F)^-1`` of every model at every
        frequency (:func:`_resolvent_products`) and the nuisance least squares of every model
        at once, as :meth:`_parts` and :meth:`_solve` do one by one."""
        w = self.w
        s = 1j * w[None, :, None, None]                                  # (1, K, 1, 1)
        x0, x_end, bias = self.flags
        nb, K = S["M"].shape[0], w.size
        n, m = S["G"].shape[1:]
        rhs = np.concatenate([S["G"], S["M"]], axis=2) if (x0 or x_end) else S["G"]
        HX = _resolvent_products(S, w, rhs)                           # (nb, K, p, m [+ n])
        tau_o = S["output_pade_s"][:, None, :, None]                     # (nb, 1, p, 1)
        pade = (2.0 - s * tau_o) / (2.0 + s * tau_o)                     # (nb, K, p, 1)
        T = HX[..., :m] * pade
        if np.any(S["input_delay_s"]):
            T = T * np.exp(-s * S["input_delay_s"][:, None, None, :])
        p = len(self.outputs)
        if x0 or x_end:
            Nx = pade * (HX[..., m:] - S["H1"][:, None])                 # (nb, K, p, n)
        Wc = np.asarray(W)
        if x0 or x_end:
            WNx = Wc @ Nx                                                # whitened once
        WT = Wc @ T
        per_record = []
        for Z, U, eT, const in self.data:
            ew = (Z @ Wc.T)[None] - np.einsum("bkpm,km->bkp", WT, U)
            cols = []
            if x0:
                cols.append(WNx)
            if x_end:
                cols.append(-WNx * eT[None, :, None, None])
            if bias:
                cols.append(np.broadcast_to((const[:, None, None] * Wc[None])[None],
                                            (nb, K, p, p)))
            if cols:
                pw = np.concatenate(cols, axis=3).reshape(nb, K * p, -1)  # (nb, K p, c)
                # real parameters from complex data: the normal equations of the stacked
                # real and imaginary parts are Re(pw^H pw) beta = Re(pw^H ew)
                pwH = np.conj(np.swapaxes(pw, 1, 2))
                beta = _solve_normal(np.real(pwH @ pw), np.real(pwH @ ew.reshape(nb, -1, 1)))
                ew = ew - (pw @ beta).reshape(nb, K, p)
            per_record.append(np.concatenate([ew.real, ew.imag], axis=2))
        return [[r[b] for r in per_record] for b in range(nb)]


def _foh_many(S: Stack, dt: float) -> tuple[NDArray[np.float64], ...]:
    """:func:`_foh` of a stack of models of one augmented size, by the matrix exponential of
    the block matrix (:func:`_expm_many`: no eigenvectors, so defective matrices are no special
    case). Returns (Ad, Bd, C, Dd, G2) with a first batch axis."""
    A, B, C, D = _augmented_many(S)
    nb, n, m = B.shape
    blk = np.zeros((nb, n + 2 * m, n + 2 * m))
    blk[:, :n, :n], blk[:, :n, n:n + m] = A, B
    blk[:, n:n + m, n + m:] = np.eye(m) / dt
    E = _expm_many(blk * dt)
    Ad, G1, G2 = E[:, :n, :n], E[:, :n, n:n + m], E[:, :n, n + m:]
    return Ad, Ad @ G2 + G1 - G2, C, C @ G2 + D, G2


def _foh(model: StateSpaceModel, dt: float) -> tuple[NDArray[np.float64], ...]:
    """Discrete (A, B, C, D, G2) of the Pade-augmented model with first-order-hold inputs, in
    the shifted state ``x~ = x - G2 u`` that makes it a standard discrete system:
    ``x+ = Ad x + G1 u_k + G2 (u_k+1 - u_k)`` with ``G1 = int_0^dt e^(As) ds B`` and
    ``G2 = 1/dt int_0^dt e^(A(dt-s)) s ds B``, evaluated modally (``expm`` of the block matrix
    when A is defective)."""
    A, B, C, D = model.augmented_abcd()
    n, m = A.shape[0], B.shape[1]
    lam, V = np.linalg.eig(A)
    if np.linalg.cond(V) < 1e8:
        Vi = np.linalg.inv(V)
        x = lam * dt
        ex = np.exp(x)
        small = np.abs(x) < 1e-4
        xs = np.where(small, 1.0, x)
        g1 = np.where(small, dt * (1 + x / 2 + x**2 / 6), (ex - 1) / xs * dt)
        g2 = np.where(small, dt * (0.5 + x / 6 + x**2 / 24), (ex - 1 - x) / xs**2 * dt)
        Ad = np.real((V * ex) @ Vi)
        G1 = np.real((V * g1) @ Vi) @ B
        G2 = np.real((V * g2) @ Vi) @ B
    else:
        blk = np.zeros((n + 2 * m, n + 2 * m))
        blk[:n, :n], blk[:n, n:n + m] = A, B
        blk[n:n + m, n + m:] = np.eye(m) / dt
        E = scipy.linalg.expm(blk * dt)
        Ad, G1, G2 = E[:n, :n], E[:n, n:n + m], E[:n, n + m:]
    return Ad, Ad @ G2 + G1 - G2, C, C @ G2 + D, G2


def _lsim(A: NDArray[np.float64], B: NDArray[np.float64], C: NDArray[np.float64], D: NDArray[np.float64],
          u: NDArray[np.float64], z0: NDArray[np.float64] | None = None
          ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Discrete ``x+ = A x + B u``, ``y = C x + D u`` from ``x_0 = z0`` (default 0) by modal
    first-order recursions (C speed); returns (y (N, p), free-response matrix (N, p, n):
    the output for each unit initial state)."""
    N = u.shape[0]
    lam, V = np.linalg.eig(A)
    if np.linalg.cond(V) > 1e8:  # defective: plain recursion
        x = np.zeros((N, A.shape[0]))
        x[0] = 0.0 if z0 is None else z0
        for k in range(N - 1):
            x[k + 1] = A @ x[k] + B @ u[k]
        free = np.zeros((N, C.shape[0], A.shape[0]))
        Ak = np.eye(A.shape[0])
        for k in range(N):
            free[k] = C @ Ak
            Ak = A @ Ak
        return x @ C.T + u @ D.T, free
    Vi = np.linalg.inv(V)
    g = u @ (Vi @ B).T                                             # (N, n) modal inputs
    z = np.empty_like(g, dtype=complex)
    for i, li in enumerate(lam):
        z[:, i] = scipy.signal.lfilter([0.0, 1.0], [1.0, -li], g[:, i])
    powers = lam[None, :] ** np.arange(N)[:, None]                 # (N, n)
    CV = C @ V
    if z0 is not None:
        z = z + powers * (Vi @ z0)[None, :]
    y = np.real(z @ CV.T) + u @ D.T
    free = np.real(np.einsum("pi,ki,ij->kpj", CV, powers, Vi))
    return y, free


class _TimeProblem(_Problem):
    s0 = 1.0

    def __init__(self, structure: ModelStructure, records: Sequence[TransientRecord],
                 x0: bool, bias: bool, stabilize: bool) -> None:
        self.outputs = structure.outputs
        self.n_states = len(structure.states)
        self.records = records
        self.data = [(r.time_s, r.input_matrix(structure.inputs),
                      r.output_matrix(structure.outputs), r.dt_s) for r in records]
        self.flags = (x0, bias)
        self.options = {"x0": x0, "bias": bias, "stabilize": "always" if stabilize else "never"}
        self.stabilize = stabilize
        self.R: NDArray[np.float64] | None = None  # residual covariance for the filter gain (the weighting's)
        std = np.concatenate([d[1] for d in self.data]).std(axis=0)
        self.sigma_u = PROCESS_NOISE_FRACTION * np.where(std > 0, std, 1.0)

    def _gain(self, A: NDArray[np.float64], B: NDArray[np.float64], C: NDArray[np.float64]
              ) -> NDArray[np.float64]:
        p = C.shape[0]
        R = self.R if self.R is not None else np.eye(p)
        Q = (B * self.sigma_u**2) @ B.T + 1e-9 * np.eye(A.shape[0])
        try:
            P = scipy.linalg.solve_discrete_are(A.T, C.T, Q, R)
        except (np.linalg.LinAlgError, ValueError) as err:
            raise FlightIdError("filter_gain", f"no stabilizing filter gain ({err})") from None
        return A @ P @ C.T @ np.linalg.inv(C @ P @ C.T + R)

    def _parts(self, model: StateSpaceModel) -> list[tuple[NDArray[np.float64], NDArray[np.float64] | None]]:
        x0, bias = self.flags
        out = []
        for t, U, Z, dt in self.data:
            Ud = delayed_columns(t, U, model.input_delay_s)
            Ad, Bd, C, Dd, G2 = _foh(model, dt)
            p = C.shape[0]
            z0 = -G2 @ Ud[0] if Ud.shape[1] else None
            if self.stabilize:
                K = self._gain(Ad, Bd, C)
                Af = Ad - K @ C
                y, free = _lsim(Af, np.hstack([Bd - K @ Dd, K]), C,
                                np.hstack([Dd, np.zeros((p, p))]), np.hstack([Ud, Z]), z0)
            else:
                y, free = _lsim(Ad, Bd, C, Dd, Ud, z0)
            e = Z - y
            cols = []
            if x0:
                cols.append(free[:, :, :self.n_states])
            if bias:
                if not self.stabilize:
                    cols.append(np.broadcast_to(np.eye(p), (t.size, p, p)))
                else:  # response to a unit bias on each output, one at a time
                    cols.append(np.stack([_lsim(Af, -K[:, [j]], C, np.eye(p)[:, [j]],
                                                np.ones((t.size, 1)))[0] for j in range(p)],
                                         axis=2))
            out.append((e, np.concatenate(cols, axis=2) if cols else None))
        return out

    @staticmethod
    def _solve(e: NDArray[np.float64], phi: NDArray[np.float64] | None, W: Weight
               ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        ew = np.real(e @ W.T)  # W is real here: a no-op that tells the type
        if phi is None:
            return ew, e
        N, p = e.shape
        pw = np.einsum("ij,kjb->kib", W, phi)
        beta = _lstsq(pw.reshape(N * p, -1), ew.ravel())
        return ew - pw @ beta, e - phi @ beta

    def raw(self, model: StateSpaceModel) -> list[Weight]:
        if self.stabilize or np.any(model.input_delay_s > 0):
            return [self._solve(e, phi, np.eye(len(self.outputs)))[1]
                    for e, phi in self._parts(model)]
        return list(self.whitened(model, np.eye(len(self.outputs))))

    def whitened(self, model: StateSpaceModel, W: Weight) -> list[NDArray[np.float64]]:
        if self.stabilize or np.any(model.input_delay_s > 0):
            return [self._solve(e, phi, W)[0] for e, phi in self._parts(model)]
        return self.whitened_many(_stack([model]), [model], W)[0]

    def whitened_many(self, S: Stack, models: Sequence[StateSpaceModel], W: Weight
                      ) -> list[list[NDArray[np.float64]]]:
        """The batch in one compiled simulation with one batched least squares of the initial
        states and biases (:func:`flightid.identify.oe_kernel.projected_residuals`). The
        filter-error form, input delays and batches of mixed augmented size (a Pade delay at
        zero) go one by one."""
        pade_on = S["output_pade_s"] > 0
        if (self.stabilize or np.any(S["input_delay_s"] > 0)
                or np.any(pade_on != pade_on[:1])):
            return [[self._solve(e, phi, W)[0] for e, phi in self._parts(m)] for m in models]
        x0, bias = self.flags
        nb, ns = S["M"].shape[0], self.n_states
        Wr = np.real(np.asarray(W))
        per_record = []
        for _, U, Z, dt in self.data:
            Ad, Bd, C, Dd, G2 = _foh_many(S, dt)
            z0 = -(G2 @ U[0]) if U.shape[1] else np.zeros(Ad.shape[:2])
            per_record.append(oe_kernel.projected_residuals(
                Ad, Bd, C, Dd, np.ascontiguousarray(U), np.ascontiguousarray(z0),
                np.ascontiguousarray(Z @ Wr.T), np.ascontiguousarray(Wr), ns if x0 else 0, bias))
        return [[r[b] for r in per_record] for b in range(nb)]

    def weight(self, model: StateSpaceModel) -> Weight:
        W = super().weight(model)
        if self.stabilize:
            L = np.linalg.inv(W)
            self.R = L @ L.T
        return W


# --------------------------------------------------------------------------- the fit
@dataclass(frozen=True)
class _Space:
    """The free-parameter space: ``full = c + P theta`` in physical units, optimizer scale."""

    structure: ModelStructure
    ps: ParameterSet
    c: NDArray[np.float64]
    P: NDArray[np.float64]
    scale: NDArray[np.float64]

    @classmethod
    def of(cls, structure: ModelStructure, ps: ParameterSet) -> _Space:
        c, P = _affine(ps)
        theta0 = np.array([ps.values[k] for k in ps.free], dtype=float)
        return cls(structure, ps, c, P, np.where(np.abs(theta0) > 0, np.abs(theta0), 0.01))

    def model(self, theta: NDArray[np.float64]) -> StateSpaceModel:
        return self.structure.build_vector(_physical(self.structure, self.c + self.P @ theta))

    def stack(self, thetas: NDArray[np.float64]) -> Stack:
        """The matrices of the models of ``thetas`` (nb, nf) as :meth:`model` builds them, from
        the structure's affine layout in one product (no per-model objects or checks)."""
        shapes, offsets, base, E = self.structure._layout
        full = self.c[None] + thetas @ self.P.T
        k = [i for i, n in enumerate(self.structure.parameter_names) if n.startswith("tau_")]
        full[:, k] = np.abs(full[:, k])
        v = base[None] + full @ E.T
        nb = thetas.shape[0]
        mats = [v[:, offsets[i]:offsets[i + 1]].reshape(nb, *shapes[i]) for i in range(len(shapes))]
        return dict(zip(("M", "F", "G", "H0", "H1", "input_delay_s", "output_pade_s"),
                        (*mats[:5], mats[5][:, 0, :], mats[6][:, :, 0])))


    @property
    def theta0(self) -> NDArray[np.float64]:
        return np.array([self.ps.values[k] for k in self.ps.free], dtype=float)


class _Lazy(Sequence[StateSpaceModel]):
    """The models of ``thetas``, built when the per-model fallback asks for them."""

    def __init__(self, space: _Space, thetas: Sequence[NDArray[np.float64]]) -> None:
        self.space, self.thetas = space, thetas

    def __len__(self) -> int:
        return len(self.thetas)

    def __getitem__(self, i):  # type: ignore[no-untyped-def]
        if isinstance(i, slice):
            return [self.space.model(t) for t in self.thetas[i]]
        return self.space.model(self.thetas[i])


def _central(problem: _Problem, space: _Space, plus: NDArray[np.float64],
             minus: NDArray[np.float64], W: Weight, n_res: int) -> NDArray[np.float64]:
    """(n_res, nf) differences ``r(plus_j) - r(minus_j)`` of the flat whitened residuals, the
    rows of ``plus`` and ``minus`` being the perturbed parameter vectors (physical units)."""
    R = _residual_columns(problem, space, [*plus, *minus], W, n_res)
    return R[:, :len(plus)] - R[:, len(plus):]


def _residual_columns(problem: _Problem, space: _Space, thetas: Sequence[NDArray[np.float64]],
                      W: Weight, n_res: int) -> NDArray[np.float64]:
    """(n_res, len(thetas)) flat whitened residuals of the parameter vectors ``thetas``
    (physical units) in one batched evaluation; a model that cannot be evaluated gives the
    1e6 residual of the cost function."""

    def flat(blocks: Sequence[NDArray[np.float64]]) -> NDArray[np.float64]:
        return np.concatenate([b.ravel() for b in blocks])
    try:
        rows = [flat(b) for b in problem.whitened_many(space.stack(np.array(thetas)),
                                                       _Lazy(space, thetas), W)]
    except (np.linalg.LinAlgError, FlightIdError, ValueError):
        rows = []
        for t in thetas:
            try:
                rows.append(flat(problem.whitened(space.model(t), W)))
            except (np.linalg.LinAlgError, FlightIdError, ValueError):
                rows.append(np.full(n_res, 1e6))
    return np.stack(rows, axis=1)


def _minimise(problem: _Problem, space: _Space, theta: NDArray[np.float64]
              ) -> tuple[NDArray[np.float64], Weight, str]:
    """Relaxation (weights fixed, LM, update weights); returns (theta, W, message)."""
    W = problem.weight(space.model(theta))
    J_prev, message = math.inf, "no free parameters"
    for _ in range(MAX_RELAX):
        if theta.size:
            n_res = sum(b.size for b in problem.whitened(space.model(theta), W))

            def res(x: NDArray[np.float64], W: Weight = W, n_res: int = n_res) -> NDArray[np.float64]:
                try:
                    return np.concatenate([b.ravel() for b in problem.whitened(
                        space.model(x * space.scale), W)])
                except (np.linalg.LinAlgError, FlightIdError, ValueError):
                    return np.full(n_res, 1e6)

            def jac(x: NDArray[np.float64], W: Weight = W, n_res: int = n_res
                    ) -> NDArray[np.float64]:
                # forward differences, the base and all perturbed models in one batched
                # evaluation (the cost of output error is its sensitivities: one batch instead
                # of n runs); the bounds use central differences (_result)
                h = JAC_STEP * np.maximum(np.abs(x), 1.0)
                R = _residual_columns(problem, space, [x * space.scale,
                                                       *((x + np.diag(h)) * space.scale)],
                                      W, n_res)
                return (R[:, 1:] - R[:, :1]) / h
            sol = scipy.optimize.least_squares(res, theta / space.scale, jac=jac, method="lm",
                                               max_nfev=MAX_NFEV * theta.size, xtol=LM_TOL,
                                               ftol=LM_TOL)
            theta, message = sol.x * space.scale, str(sol.message)
        W = problem.weight(space.model(theta))
        J = problem.cost(problem.whitened(space.model(theta), W))
        if abs(J_prev - J) <= RELAX_TOL * abs(J):
            break
        J_prev = J
    return theta, W, message


def _fit(problem: _Problem, structure: ModelStructure, ps: ParameterSet, method: str,
         n_starts: int, spread: float, validation: Sequence[TransientRecord],
         band_records: Sequence[TransientRecord]) -> PointModelResult:
    best = None
    space = _Space.of(structure, ps)
    for k in range(max(1, n_starts)):
        u = np.random.default_rng(2000 + k).uniform(-1, 1, space.theta0.size) if k else 0.0
        start = space.theta0 + spread * u * space.scale
        try:
            theta, W, msg = _minimise(problem, space, start)
        except (np.linalg.LinAlgError, FlightIdError, ValueError):
            continue
        J = problem.cost(problem.whitened(space.model(theta), W))
        if best is None or J < best[0]:
            best = (J, theta, W, msg)
    if best is None:
        raise FlightIdError("fit_failed", f"{method}: the model could not be evaluated from any "
                            "start", field=structure.name)
    _, theta, W, msg = best
    low = at_bound(ps.free, theta)
    if low:
        return _fit(problem, structure, fix_at_bounds(ps, low, dict(zip(ps.free, theta))),
                    method, 1, 0.0, validation, band_records)
    return _result(problem, space, theta, W, method, msg, validation, band_records)


def _result(problem: _Problem, space: _Space, theta: NDArray[np.float64], W: Weight, method: str,
            message: str, validation: Sequence[TransientRecord],
            band_records: Sequence[TransientRecord]) -> PointModelResult:
    structure, ps = space.structure, space.ps
    model = space.model(theta)
    blocks_r = problem.whitened(model, W)
    nf = theta.size
    h = 1e-5 * np.maximum(np.abs(theta), space.scale)
    n_flat = sum(b.size for b in blocks_r)
    D = _central(problem, space, theta + np.diag(h), theta - np.diag(h), W, n_flat) / (2 * h) \
        if nf else np.zeros((n_flat, 0))
    sens, at = [], 0
    for b in blocks_r:
        sens.append(D[at:at + b.size].reshape(*b.shape, nf))
        at += b.size
    blocks = list(zip(blocks_r, sens))
    n_res = sum(b.size for b in blocks_r)
    if nf:
        info = bounds.information(blocks) / problem.s0
        cov_o = bounds.ordinary_covariance(blocks, problem.s0)
        cov_c = bounds.colored_covariance(blocks)
    else:
        info = cov_o = cov_c = np.zeros((0, 0))
    full = _physical(structure, space.c + space.P @ theta)
    var_o = np.einsum("ij,jk,ik->i", space.P, cov_o, space.P) if nf else np.zeros(full.size)
    var_c = np.einsum("ij,jk,ik->i", space.P, cov_c, space.P) if nf else np.zeros(full.size)
    sd_o, sd_c = bounds.standard_deviations(cov_o), bounds.standard_deviations(cov_c)
    with np.errstate(divide="ignore", invalid="ignore"):
        ins = 1.0 / np.sqrt(np.diag(info)) if nf else np.zeros(0)
        corr = cov_c / np.outer(sd_c, sd_c) if nf else np.zeros((0, 0))

    def pct(v: float, value: float) -> float:
        return 100.0 * v / abs(value) if value != 0 else float("inf")

    free_idx = {k: i for i, k in enumerate(ps.free)}
    rows = []
    for j, k in enumerate(ps.names):
        st, value = ps.status[k], float(full[j])
        if st == "free":
            i = free_idx[k]
            rows.append(ParameterEstimate(k, value, st, pct(sd_c[i], value), pct(sd_o[i], value),
                                          pct(sd_c[i], value), pct(ins[i], value),
                                          float(sd_c[i]), float(ins[i])))
        elif st == "constrained" and nf:
            cr, cro = math.sqrt(max(var_c[j], 0.0)), math.sqrt(max(var_o[j], 0.0))
            rows.append(ParameterEstimate(k, value, st, pct(cr, value), pct(cro, value),
                                          pct(cr, value), None, cr, None))
        else:
            rows.append(ParameterEstimate(k, value, st))
    j_total = problem.cost(blocks_r)
    costs = _output_costs(problem, blocks_r, band_records)
    pairs = tuple((ps.free[a], ps.free[b], float(corr[a, b])) for a in range(nf)
                  for b in range(a + 1, nf) if abs(corr[a, b]) > CORRELATION_MAX)
    flags = GuidelineFlags(
        True, (),
        tuple(p.name for p in rows if p.status == "free" and exceeds(p.cr_percent, CR_MAX_PERCENT)),
        tuple(p.name for p in rows if p.status == "free"
              and exceeds(p.insensitivity_percent, INSENSITIVITY_MAX_PERCENT)), pairs)
    ev = model.eigenvalues()
    axis = structure.axis
    modes = (name_modes(ev, axis, matrix=model.to_abcd()[0], states=model.states)
             if axis in ("longitudinal", "lateral") else ())
    diag = diagnostics.adequacy(
        free=ps.free, covariance=cov_c, ordinary_covariance=cov_o, information=info,
        residuals=blocks_r, model=model, modes=modes, fit_records=band_records,
        validation=validation, method=method)
    diag["options"] = problem.options
    return PointModelResult(structure, ps, tuple(rows), ps.free, corr, costs, j_total,
                            j_total / max(n_res, 1), model, ev, modes, flags, n_res, message,
                            method=method, diagnostics=diag)


def _output_costs(problem: _Problem, blocks: Sequence[NDArray[np.float64]],
                  records: Sequence[TransientRecord]) -> tuple[ResponseCost, ...]:
    """Cost share of each output (whitened residual energy of its channel(s)), as
    ResponseCost rows with ``input = "all"``."""
    p = len(problem.outputs)
    e = np.concatenate(blocks)
    per = (e[:, :p] ** 2 + (e[:, p:] ** 2 if e.shape[1] == 2 * p else 0.0)).sum(axis=0)
    scale = problem.cost_factor
    if isinstance(problem, _FrequencyProblem):
        band = (float(problem.w[0]), float(problem.w[-1]))
    else:
        band = (2 * np.pi / max(r.duration_s for r in records), math.pi / records[0].dt_s)
    return tuple(ResponseCost(o, "all", band, float(scale * c)) for o, c in
                 zip(problem.outputs, per))


def _parameters(structure: ModelStructure, parameters: ParameterSet | None,
                start: Mapping[str, float] | None, config: Mapping[str, Any] | None
                ) -> ParameterSet:
    return parameters if parameters is not None else parameter_set(structure, start, config)


def _check_records(records: Sequence[TransientRecord], structure: ModelStructure) -> None:
    if not records:
        raise FlightIdError("no_records", "the transient path needs at least one record")
    for r in records:
        r.input_matrix(structure.inputs)
        r.output_matrix(structure.outputs)


# --------------------------------------------------------------------------- public
def fourier_output_error(structure: ModelStructure, records: Sequence[TransientRecord],
                         parameters: ParameterSet | None = None, *,
                         start: Mapping[str, float] | None = None,
                         config: Mapping[str, Any] | None = None,
                         freq_radps: NDArray[np.float64] | None = None, x0: bool = False,
                         x_end: bool = True, bias: bool = True, n_starts: int = 1,
                         start_spread: float = 0.3,
                         validation: Sequence[TransientRecord] = ()) -> PointModelResult:
    """T3: fit ``structure`` to ``records`` by Fourier-transform output error.

    Parameters
    ----------
    structure : ModelStructure
        Eq. 7/8 or any other structure (reduced, a subset of the surfaces).
    records : sequence of TransientRecord
        Perturbation records of one test point, each holding every structure input and output.
    parameters, start, config
        The parameter status as for :func:`flightid.identify.derivid.fit_point_model`.
    freq_radps : array, optional
        Fit grid (rad/s); default :func:`flightid.identify.fourier.frequency_grid` (T8).
    x0, x_end, bias : bool
        Nuisance terms fitted per record: initial state, end state, output bias.
    n_starts, start_spread : int, float
        Starts: the given one, then deterministic perturbations of each free parameter by up
        to +-``start_spread`` of its scale; the lowest J is kept.
    validation : sequence of TransientRecord
        Records not used in the fit, for the prediction diagnostic.

    Returns
    -------
    PointModelResult
        ``method = "fourier_output_error"``, bounds as in the module docstring.
    """
    _check_records(records, structure)
    ps = _parameters(structure, parameters, start, config)
    w = frequency_grid(records, structure.inputs) if freq_radps is None else np.asarray(
        freq_radps, dtype=float)
    problem = _FrequencyProblem(structure, records, w, x0, x_end, bias)
    return _fit(problem, structure, ps, "fourier_output_error", n_starts, start_spread,
                validation, records)


def output_error(structure: ModelStructure, records: Sequence[TransientRecord],
                 parameters: ParameterSet | None = None, *,
                 start: Mapping[str, float] | None = None,
                 config: Mapping[str, Any] | None = None, x0: bool = True, bias: bool = True,
                 stabilize: str = "auto", n_starts: int = 1, start_spread: float = 0.3,
                 validation: Sequence[TransientRecord] = ()) -> PointModelResult:
    """T4: fit ``structure`` to ``records`` by time-domain output error.

    Parameters
    ----------
    structure, records, parameters, start, config, n_starts, start_spread, validation
        As for :func:`fourier_output_error`; start values best from its result.
    x0, bias : bool
        Fit the initial state and the output biases of each record (linear, solved exactly).
    stabilize : {"auto", "never", "always"}
        The filter-error predictor for unstable models (module docstring).

    Returns
    -------
    PointModelResult
        ``method = "output_error"`` or ``"output_error (filter error)"``.
    """
    _check_records(records, structure)
    if stabilize not in ("auto", "never", "always"):
        raise FlightIdError("bad_option", f"stabilize must be auto, never or always, not "
                            f"{stabilize!r}", field="stabilize")
    ps = _parameters(structure, parameters, start, config)
    if stabilize == "auto":
        ev = _Space.of(structure, ps).model(_Space.of(structure, ps).theta0).eigenvalues()
        T = max(r.duration_s for r in records)
        use = bool(np.max(ev.real) * T > UNSTABLE_GROWTH)
    else:
        use = stabilize == "always"
    problem = _TimeProblem(structure, records, x0, bias, use)
    return _fit(problem, structure, ps, "output_error (filter error)" if use else "output_error",
                n_starts, start_spread, validation, records)


def start_from(result: PointModelResult) -> ParameterSet:
    """The parameter set of ``result`` with its estimates as start values (T4 from T3)."""
    ps = result.parameter_set
    return ParameterSet(ps.names, {**ps.values, **result.values}, ps.status, ps.constraints)


def equation_error_start(structure: ModelStructure, records: Sequence[TransientRecord],
                         state_records: Sequence[TransientRecord], ps: ParameterSet
                         ) -> tuple[ParameterSet, dict[str, Any]]:
    """The start of T3: T2 (:func:`flightid.identify.equation_error.equation_error`) on
    ``state_records`` (the same maneuvers with the states' channels) when its estimates give a
    lower T3 cost on ``records`` than ``ps``'s start values (equation error is biased by noisy
    regressors, so it is checked, not trusted); else ``ps``. Returns (start, a note for the
    diagnostics)."""
    from flightid.identify.equation_error import equation_error

    try:
        ee = equation_error(structure, state_records, ps)
        problem = _FrequencyProblem(structure, records, frequency_grid(records, structure.inputs),
                                    False, True, True)
        a, b = _Space.of(structure, ps), _Space.of(structure, ee.parameter_set)
        W = problem.weight(a.model(a.theta0))
        j_prior = problem.cost(problem.whitened(a.model(a.theta0), W))
        j_ee = problem.cost(problem.whitened(b.model(b.theta0), W))
    except (FlightIdError, np.linalg.LinAlgError, ValueError) as err:
        return ps, {"used": False, "reason": str(err)}
    note = {"used": bool(j_ee < j_prior), "j_start": j_prior, "j_equation_error": j_ee,
            "values": {k: ee.values[k] for k in ee.estimated},
            "cr": dict(ee.cr)}
    return (ee.parameter_set if j_ee < j_prior else ps), note


def transient_fit(structure: ModelStructure, records: Sequence[TransientRecord],
                  parameters: ParameterSet | None = None, *,
                  start: Mapping[str, float] | None = None,
                  config: Mapping[str, Any] | None = None,
                  validation: Sequence[TransientRecord] = (),
                  time_domain: bool = True,
                  state_records: Sequence[TransientRecord] = ()
                  ) -> tuple[PointModelResult, PointModelResult | None]:
    """The transient path (docs/method.md §T8): equation error for start values, then
    Fourier-transform, then time-domain output error.

    Point models from doublets, 3-2-1-1s and other short maneuvers, where frequency responses
    are too poor: T3 (:func:`fourier_output_error`), then, with ``time_domain``, T4
    (:func:`output_error`) started from T3's estimates. With ``state_records`` T2
    (:func:`equation_error_start`) gives the start when it lowers T3's cost; the note is in both
    results' ``diagnostics["equation_error_start"]``.

    Parameters
    ----------
    structure : ModelStructure
        Eq. 7/8 or any other structure.
    records : sequence of TransientRecord
        Perturbation records of one test point (:func:`flightid.identify.fourier.
        transient_record`), inputs taken as linear between samples.
    parameters, start, config
        The parameter status as for :func:`flightid.identify.derivid.fit_point_model`.
    validation : sequence of TransientRecord
        Records not used in the fit, for the prediction diagnostic.
    time_domain : bool, default True
        Also run T4.
    state_records : sequence of TransientRecord, optional
        The fit records with the states' channels, for the T2 start.

    Returns
    -------
    tuple of (PointModelResult, PointModelResult or None)
        The T3 result and the T4 result (``None`` without ``time_domain``).

    Examples
    --------
    A 2 s sine pulse of elevator through the Table 2 short period, four derivatives from a
    start 20-40 % off:

    >>> import numpy as np
    >>> from scipy import signal
    >>> import flightid as fid
    >>> from flightid.identify.structures import TABLE2_LONGITUDINAL, TABLE2_TRIM
    >>> s = fid.longitudinal_structure(TABLE2_TRIM, inputs=("de",), outputs=("q", "az"))
    >>> truth = {k: TABLE2_LONGITUDINAL.get(k, 0.0) for k in s.parameter_names}
    >>> t = np.arange(0.0, 12.0, 0.02)
    >>> de = np.where((t >= 2.0) & (t < 4.0), np.sin(np.pi * (t - 2.0)), 0.0)
    >>> _, y, _ = signal.lsim(s.build(truth).augmented_abcd(), de[:, None], t)
    >>> rec = fid.transient_record("pulse", t, {"de": de, "q": y[:, 0], "az": y[:, 1]},
    ...                            ["de"], ["q", "az"], maneuver="doublet")
    >>> start = {**truth, "Zw": -0.5, "Mq": -0.4, "Zde": -2.0, "Mde": -0.2}
    >>> t3, t4 = fid.transient_fit(s, [rec], start=start,
    ...                            config={"free": ["Zw", "Mq", "Zde", "Mde"]})
    >>> t3.method, t4.method
    ('fourier_output_error', 'output_error')
    >>> {k: round(t4.values[k], 4) for k in ("Zw", "Mq", "Zde", "Mde")}
    {'Zw': -0.6184, 'Mq': -0.5354, 'Zde': -1.746, 'Mde': -0.1638}
    """
    note: dict[str, Any] | None = None
    if state_records:
        ps0 = _parameters(structure, parameters, start, config)
        parameters, note = equation_error_start(structure, records, state_records, ps0)
        start = config = None
    r3 = fourier_output_error(structure, records, parameters, start=start, config=config,
                              validation=validation)
    if note is not None:
        r3 = replace(r3, diagnostics={**r3.diagnostics, "equation_error_start": note})
    if not time_domain:
        return r3, None
    r4 = output_error(structure, records, start_from(r3), validation=validation)
    if note is not None:
        r4 = replace(r4, diagnostics={**r4.diagnostics, "equation_error_start": note})
    return r3, r4


def cost_at(result: PointModelResult, records: Sequence[TransientRecord],
            values: Mapping[str, float]) -> tuple[float, float]:
    """(J at ``result``'s estimates, J at parameter ``values``) on ``records``, both with the
    weighting (R or S) of the estimates' residuals and the nuisance terms of the fit: the
    check that the optimizer found the minimum (J at the truth must not be lower). Missing
    ``values`` (delays the truth does not state) take the estimates."""
    opts = dict(result.diagnostics.get("options", {}))
    structure = result.structure
    if result.method == "fourier_output_error":
        problem: _Problem = _FrequencyProblem(structure, records,
                                              np.asarray(opts["freq_radps"]), opts["x0"],
                                              opts["x_end"], opts["bias"])
    else:
        problem = _TimeProblem(structure, records, opts["x0"], opts["bias"],
                               opts["stabilize"] == "always")
    W = problem.weight(result.model)
    other = structure.build({**result.values, **{k: float(v) for k, v in values.items()
                                                 if k in structure.parameters}})
    return (problem.cost(problem.whitened(result.model, W)),
            problem.cost(problem.whitened(other, W)))


__all__ = ["cost_at", "equation_error_start", "fourier_output_error", "output_error", "start_from",
           "transient_fit"]
