"""MISOSA-like multi-input conditioning, window by window (docs/method.md §3, Bendat & Piersol).

For n_c inputs x and each output y at one window and frequency:

* conditioned responses ``H = G_xx^-1 G_xy`` (numpy.linalg.solve), H_i = y/x_i, other inputs removed;
* conditioned spectra (r = all inputs but i) from the inverse P of the augmented matrix
  ``G_aug = [[G_xx, G_xy], [G_xy^H, G_yy]]``: the {i, y} block of P is the inverse of
  ``[[G_ii.r, G_iy.r], [G_yi.r, G_yy.r]]``, so with d = P_ii P_yy - |P_iy|^2::

      G_ii.r = P_yy / d,  G_yy.r = P_ii / d,  G_iy.r = -P_iy / d,
      partial coherence gamma^2_iy.r = |P_iy|^2 / (P_ii P_yy);

* multiple coherence ``gamma^2_y:x = G_xy^H G_xx^-1 G_xy / G_yy``;

The code evaluates the same closed form through G_xx^-1 only (G_ii.r = 1/(G_xx^-1)_ii, G_iy.r =
H_i G_ii.r, G_yy.r = G_yy.x + |H_i|^2 G_ii.r with G_yy.x = G_yy (1 - gamma^2_y:x)), which stays
defined when an output is fully explained by the inputs (the augmented matrix is then singular);
tests/unit/spectral/test_conditioning.py checks it against the augmented inverse and the explicit
Schur complements.
* random error with the partial coherence and n_d = K_eq - (n_c - 1) (3, last bullets).

The condition number is that of the input COHERENCE matrix (G_xx scaled to unit diagonal), so it
does not depend on units: for two inputs cond = (1 + |gamma|)/(1 - |gamma|). It is flagged above
``COND_MAX`` = 10, which for two inputs is gamma^2_x1x2 = 0.67, just above the 0.5 guideline
beyond which conditioning stops being reliable (docs/method.md §3).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import cast

import numpy as np
from numpy.typing import NDArray

from flightid.spectral.spectra import SpectralMatrix, random_error

COND_MAX: float = 10.0
"""Flag frequencies where cond(input coherence matrix) exceeds this."""
DIRECT_MAX: float = 0.1
"""Band-average input-to-input coherence up to which SISO (direct) responses are used."""
GUIDELINE: float = 0.5
"""Band-average input-to-input coherence up to which conditioning is reliable (docs/method.md §3, the
paper's "low correlation" (gamma^2)_ave <= 0.5)."""


def recommend_method(max_average_coherence: float, has_references: bool) -> tuple[str, bool, str]:
    """(method, reliable, reason) for inputs whose largest band-average pair coherence is given.

    ``direct`` up to ``DIRECT_MAX``; ``conditioned`` up to ``GUIDELINE``; above it ``jio`` when
    references are available, else ``conditioned`` with ``reliable = False``.
    """
    top = float(max_average_coherence)
    if top <= DIRECT_MAX:
        return "direct", True, f"max average input coherence {top:.2f} <= {DIRECT_MAX}"
    if top <= GUIDELINE:
        return "conditioned", True, f"max average input coherence {top:.2f} <= guideline {GUIDELINE}"
    if has_references:
        return "jio", True, (f"max average input coherence {top:.2f} > guideline {GUIDELINE}, "
                             "references available")
    return "conditioned", False, (f"max average input coherence {top:.2f} > guideline {GUIDELINE}"
                                  " and no references: conditioning unreliable")


@dataclass(frozen=True)
class ConditionedSpectra:
    """Conditioned quantities of one window: arrays indexed (freq, output, input).

    ``Gii_r``, ``Gyy_r``, ``Giy_r``: conditioned spectra of input i and output y with all other
    inputs removed (per Hz, docs/method.md §2.5); ``H`` = Giy_r / Gii_r; ``partial_coherence``;
    ``random_error`` with n_d = ``n_d``; ``multiple_coherence`` (freq, output); ``cond`` (freq,) and
    ``ill_conditioned`` = cond > cond_max.
    """

    freq_radps: NDArray[np.float64]
    window_s: float
    inputs: tuple[str, ...]
    outputs: tuple[str, ...]
    H: NDArray[np.complex128]
    Gii_r: NDArray[np.float64]
    Gyy_r: NDArray[np.float64]
    Giy_r: NDArray[np.complex128]
    partial_coherence: NDArray[np.float64]
    multiple_coherence: NDArray[np.float64]
    random_error: NDArray[np.float64]
    n_d: float
    cond: NDArray[np.float64]
    ill_conditioned: NDArray[np.bool_]
    valid: NDArray[np.bool_]


def condition(
    spec: SpectralMatrix,
    inputs: Sequence[str],
    outputs: Sequence[str],
    *,
    cond_max: float = COND_MAX,
) -> ConditionedSpectra:
    """Condition every output on all ``inputs`` for one window (docs/method.md §3)."""
    ix, iy = spec.index(inputs), spec.index(outputs)
    n_c = len(ix)
    gxx = spec.G[:, ix][:, :, ix]  # (f, c, c)
    gxy = spec.G[:, ix][:, :, iy]  # (f, c, y)
    gyy = np.real(np.einsum("fyy->fy", spec.G[:, iy][:, :, iy]))  # (f, y)
    dx = np.sqrt(np.real(np.einsum("fcc->fc", gxx)))  # input rms densities
    cn = gxx / (dx[:, :, None] * dx[:, None, :])  # input coherence matrix, unit diagonal
    cond = np.linalg.cond(cn)
    H = cast(NDArray[np.complex128], np.linalg.solve(gxx, gxy)).transpose(0, 2, 1)  # (f, y, c)
    # residual of y after all inputs: G_yy.x = G_yy - G_xy^H G_xx^-1 G_xy >= 0
    gyy_x = np.maximum(gyy - np.real(np.einsum("fcy,fyc->fy", np.conj(gxy), H)), 0.0)
    mult = 1.0 - gyy_x / gyy
    Gii_r = (dx**2 / np.real(np.einsum("fcc->fc", np.linalg.inv(cn))))[:, None, :]  # 1/(G_xx^-1)_ii
    Giy_r = H * Gii_r
    Gyy_r = gyy_x[:, :, None] + np.abs(H) ** 2 * Gii_r
    with np.errstate(invalid="ignore", divide="ignore"):
        partial = np.clip(np.abs(Giy_r) ** 2 / (Gii_r * Gyy_r), 0.0, 1.0)
    partial = np.nan_to_num(partial, nan=0.0)
    n_d = max(spec.K_eq - (n_c - 1), 1.0)
    return ConditionedSpectra(
        spec.freq_radps, spec.window_s, tuple(inputs), tuple(outputs), H, Gii_r, Gyy_r, Giy_r,
        partial, np.clip(mult, 0.0, 1.0), random_error(partial, n_d), n_d, cond, cond > cond_max,
        spec.valid,
    )
