"""Compiled core of time-domain output error (docs/method.md §T4): the discrete simulation of a
batch of models with the same inputs (numba).

Output error spends its time simulating: once per cost evaluation and once per free parameter
for every finite-difference sensitivity. The models of one Jacobian differ only in their
matrices, so they are simulated together here, sample by sample, with their free responses
(the output for each unit initial state, needed for the initial state fitted by linear least
squares). A plain real-state recursion is used, not a modal one: it needs no eigenvectors, so
defective or nearly defective matrices (repeated real roots) are no special case.
"""

from __future__ import annotations

import numpy as np
from numba import njit
from numpy.typing import NDArray


@njit(cache=True, fastmath=False)
def projected_residuals(A: NDArray[np.float64], B: NDArray[np.float64], C: NDArray[np.float64],
                        D: NDArray[np.float64], u: NDArray[np.float64], z0: NDArray[np.float64],
                        zw: NDArray[np.float64], W: NDArray[np.float64], n_x0: int, bias: bool
                        ) -> NDArray[np.float64]:
    """Whitened output-error residuals of a batch after the nuisance terms are fitted.

    For each model b: simulate ``x+ = A_b x + B_b u_k``, ``y_k = C_b x_k + D_b u_k`` from
    ``x_0 = z0_b``, whiten
    ``v_k = zw_k - W y_k`` (``zw = z W^T``, the whitened measurements), fit the initial state
    of the first ``n_x0`` states (regressors ``W C A^k``) and, with ``bias``, one bias per
    output (regressors ``W``) by linear least squares (normal equations of the
    column-normalized regressors with a 1e-10 ridge, as ``output_error._lstsq``), and return
    ``v - Phi beta`` (nb, N, p). The first pass over the samples builds the normal equations
    (the bias blocks in closed form: ``N W^T W`` and sums), the second subtracts the fitted
    free response ``W C A^k beta_x`` by one more recursion, so the (N, p, n_beta) regressors
    are never stored.
    """
    nb, n, m = B.shape
    p = C.shape[1]
    N = u.shape[0]
    nbb = p if bias else 0
    nbeta = n_x0 + nbb
    out = np.zeros((nb, N, p))
    x = np.empty(n)
    xn = np.empty(n)
    Phi = np.empty((n, n_x0))
    Phin = np.empty((n, n_x0))
    col = np.empty((p, n_x0))
    CW = np.empty((p, n))
    DW = np.empty((p, m))
    WtW = W.T @ W
    for b in range(nb):
        for r in range(p):
            for i in range(n):
                acc = 0.0
                for q in range(p):
                    acc += W[r, q] * C[b, q, i]
                CW[r, i] = acc
            for i in range(m):
                acc = 0.0
                for q in range(p):
                    acc += W[r, q] * D[b, q, i]
                DW[r, i] = acc
        G = np.zeros((nbeta, nbeta))
        rhs = np.zeros(nbeta)
        ssum = np.zeros((p, n_x0))
        vsum = np.zeros(p)
        for i in range(n):
            x[i] = z0[b, i]
            for j in range(n_x0):
                Phi[i, j] = 1.0 if i == j else 0.0
        for k in range(N):
            for r in range(p):
                acc = zw[k, r]
                for i in range(n):
                    acc -= CW[r, i] * x[i]
                for i in range(m):
                    acc -= DW[r, i] * u[k, i]
                out[b, k, r] = acc
                vsum[r] += acc
            if n_x0:
                for r in range(p):
                    for j in range(n_x0):
                        f = 0.0
                        for i in range(n):
                            f += CW[r, i] * Phi[i, j]
                        col[r, j] = f
                        ssum[r, j] += f
                for i in range(n_x0):
                    for j in range(i, n_x0):
                        acc = 0.0
                        for r in range(p):
                            acc += col[r, i] * col[r, j]
                        G[i, j] += acc
                    acc = 0.0
                    for r in range(p):
                        acc += col[r, i] * out[b, k, r]
                    rhs[i] += acc
            if k == N - 1:
                break
            for i in range(n):
                acc = 0.0
                for j in range(n):
                    acc += A[b, i, j] * x[j]
                for j in range(m):
                    acc += B[b, i, j] * u[k, j]
                xn[i] = acc
                for j in range(n_x0):
                    f = 0.0
                    for q in range(n):
                        f += A[b, i, q] * Phi[q, j]
                    Phin[i, j] = f
            for i in range(n):
                x[i] = xn[i]
                for j in range(n_x0):
                    Phi[i, j] = Phin[i, j]
        if nbeta == 0:
            continue
        for i in range(n_x0):
            for j in range(i):
                G[i, j] = G[j, i]
        if bias:
            for i in range(n_x0):
                for j in range(p):
                    acc = 0.0
                    for r in range(p):
                        acc += ssum[r, i] * W[r, j]
                    G[i, n_x0 + j] = acc
                    G[n_x0 + j, i] = acc
            for i in range(p):
                for j in range(p):
                    G[n_x0 + i, n_x0 + j] = N * WtW[i, j]
                acc = 0.0
                for r in range(p):
                    acc += W[r, i] * vsum[r]
                rhs[n_x0 + i] = acc
        d = np.empty(nbeta)
        for j in range(nbeta):
            d[j] = np.sqrt(G[j, j]) if G[j, j] > 0 else 1.0
        Gn = np.empty((nbeta, nbeta))
        rn = np.empty(nbeta)
        for i in range(nbeta):
            for j in range(nbeta):
                Gn[i, j] = G[i, j] / (d[i] * d[j])
            Gn[i, i] += 1e-10
            rn[i] = rhs[i] / d[i]
        beta = np.linalg.solve(Gn, rn)
        for i in range(nbeta):
            beta[i] /= d[i]
        wb = np.zeros(p)
        for r in range(p):
            for j in range(nbb):
                wb[r] += W[r, j] * beta[n_x0 + j]
        for i in range(n):
            x[i] = beta[i] if i < n_x0 else 0.0
        for k in range(N):
            for r in range(p):
                acc = wb[r]
                for i in range(n):
                    acc += CW[r, i] * x[i]
                out[b, k, r] -= acc
            for i in range(n):
                acc = 0.0
                for j in range(n):
                    acc += A[b, i, j] * x[j]
                xn[i] = acc
            for i in range(n):
                x[i] = xn[i]
    return out
