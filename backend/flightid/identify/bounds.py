"""Cramér-Rao bounds of output-error fits, ordinary and corrected for colored residuals
(docs/method.md §T5; Morelli & Klein, J. Guid. Control Dyn. 20(1), 1997; Klein & Morelli,
*Aircraft System Identification*, AIAA 2006, ch. 11).

Both functions take the residuals already whitened by the output-error weighting (``r = L^-1 v``
with ``R = L L^T`` in the time domain; the real and imaginary parts of ``L^-1 e`` in the
frequency domain) and their sensitivities ``S = dr/dtheta``, one block per record (records are
independent). With ``A = sum S^T S``:

* ordinary: ``Cov = A^-1 * s0`` where ``s0`` is the variance of one whitened residual (1 in the
  time domain, 1/2 for the real and imaginary parts of a complex residual);
* colored: ``Cov = A^-1 [sum_i sum_j S_i^T Rvv(i - j) S_j] A^-1`` with ``Rvv(k)`` the biased
  autocovariance (matrix, all channels) of the whitened residuals of one record at lag k, over
  all lags. With white residuals ``Rvv(k) = s0 I delta_k`` and the two agree.

The double sum is ``sum_ab S_a^T T_ab S_b`` with ``T_ab`` the Toeplitz matrix of the
cross-covariance of channels a and b, evaluated by FFT in O(N log N) per channel pair.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from numpy.typing import NDArray


def information(blocks: Sequence[tuple[NDArray[np.float64], NDArray[np.float64]]]) -> NDArray[np.float64]:
    """``A = sum S^T S`` over ``blocks`` of (residuals (N, q), sensitivities (N, q, n))."""
    n = blocks[0][1].shape[-1]
    A = np.zeros((n, n))
    for _, S in blocks:
        Sf = S.reshape(-1, n)
        A += Sf.T @ Sf
    return A


def ordinary_covariance(blocks: Sequence[tuple[NDArray[np.float64], NDArray[np.float64]]], s0: float = 1.0
                        ) -> NDArray[np.float64]:
    """``s0 A^-1`` (pseudo-inverse: a parameter the data do not determine gets a huge bound,
    not an error)."""
    return s0 * np.linalg.pinv(information(blocks), rcond=1e-14)


def colored_covariance(blocks: Sequence[tuple[NDArray[np.float64], NDArray[np.float64]]]
                       ) -> NDArray[np.float64]:
    """The colored-residual covariance of the module docstring."""
    A_inv = np.linalg.pinv(information(blocks), rcond=1e-14)
    n = A_inv.shape[0]
    middle = np.zeros((n, n))
    for r, S in blocks:
        N, q = r.shape
        nfft = int(2 ** np.ceil(np.log2(2 * N)))
        R = np.fft.rfft(r, nfft, axis=0)                  # (f, q)
        Sf = np.fft.rfft(S, nfft, axis=0)                 # (f, q, n)
        # sum_ij S_ia^T Rab(i-j) S_jb = (1/N) sum_ij sum_k S_ia r_(k)a r_(k+i-j)b S_jb: with the
        # biased estimate this is (1/N) |sum_i S_i r_(k+i)|^2 in the mean over frequencies
        # (the Wiener-Khinchin form of the Toeplitz product).
        P = np.einsum("fa,fan->fn", np.conj(R), Sf)       # (f, n): spectrum of sum_a r_a * S_a
        w = np.full(P.shape[0], 2.0)
        w[0] = 1.0
        if nfft % 2 == 0:
            w[-1] = 1.0
        middle += np.real(np.einsum("f,fn,fm->nm", w, np.conj(P), P)) / (N * nfft)
    return A_inv @ middle @ A_inv


def standard_deviations(cov: NDArray[np.float64]) -> NDArray[np.float64]:
    return np.sqrt(np.clip(np.diag(cov), 0.0, None))
