"""Joint Input/Output (JIO): bare-airframe responses from closed-loop data (docs/method.md §5; paper Eq. 5).

With r the references outside the loop (pilot inceptors or injected excitations), u the measured
surfaces and y the aircraft outputs, the closed-loop composite responses from the references
(conditioned on all references when there are several) T_yr (n_y x n_r) and T_ur (n_u x n_r)
give, frequency by frequency::

    T_yu(jw) = T_yr(jw) T_ur(jw)^-1        (n_r = n_u)
    T_yu(jw) = T_yr(jw) T_ur(jw)^+         (n_r > n_u, Moore-Penrose pseudo-inverse)

SISO: T_yu = T_yr / T_ur = G_ry / G_ru, unbiased by noise fed back through the controller because
only the parts of y and u correlated with r enter.

Coherence attached to T_yu (``coherence_method``, docs/method.md §5.2):

* ``"error-propagation"`` (default): with A = T_yr, B = T_ur, B^+ its inverse, first-order
  propagation of independent errors::

      var(T_kj) = sum_i |B+_ij|^2 [ e_A,ki^2 |A_ki|^2 + sum_l |T_kl|^2 e_B,li^2 |B_li|^2 ]

  applied to e^2 = (1 - gamma^2)/gamma^2 (= 2 n_d eps^2, so n_d cancels) gives
  gamma^2_eq = 1 / (1 + var/|T|^2); SISO: gamma^2_yr gamma^2_ur / (gamma^2_yr + gamma^2_ur -
  gamma^2_yr gamma^2_ur). The same propagation of the composite eps gives ``random_error``.
* ``"product"``: gamma^2_yr * gamma^2_ur (SISO); MIMO: product of the partial coherences of the
  dominant reference i* = argmax_i |A_ki| |B+_ij| of each element.
* ``"multiple"``: multiple coherence of y with all references gamma^2_y:r (ignores the surfaces).

Frequencies where T_ur (rows scaled to unit norm, so units do not matter) has condition number
above ``COND_MAX`` = 100, or where the references are mutually too coherent for the conditioning
on them (cond of their coherence matrix > 10 in some valid window), are flagged. Surfaces ganged in a fixed ratio must be combined into one
pseudo-control first (n_u <= n_r).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from flightid.errors import FlightIdError
from flightid.spectral.composite import WEIGHT_EXPONENT, composite_arrays
from flightid.spectral.response import FrequencyResponse
from flightid.spectral.spectra import SpectralMatrix

COND_MAX: float = 100.0
"""Flag frequencies where cond(T_ur, rows normalized) exceeds this."""
COHERENCE_METHODS = ("error-propagation", "product", "multiple")


def jio_responses(
    spectra: Sequence[SpectralMatrix],
    references: Sequence[str],
    surfaces: Sequence[str],
    outputs: Sequence[str],
    *,
    coherence_method: str = "error-propagation",
    cond_max: float = COND_MAX,
    units: dict[str, str] | None = None,
    p: float = WEIGHT_EXPONENT,
) -> dict[tuple[str, str], FrequencyResponse]:
    """Bare-airframe responses (output, surface) -> FrequencyResponse by JIO (docs/method.md §5.1-5.2).

    The Joint Input/Output method for data flown with the flight control system engaged:
    T_yu = T_yr T_ur^-1 from the responses of outputs and surfaces to the references (signals
    outside the loop), each a composite of the windows of ``spectra`` (docs/method.md §4).

    Parameters
    ----------
    spectra : sequence of SpectralMatrix
        The window spectral matrices (:func:`flightid.spectral.spectra.spectral_matrices`) of one
        flowpath, or of several flowpaths' records together, holding references, surfaces and
        outputs.
    references : sequence of str
        Signals outside the loop (pilot inceptors, injections); at least as many as surfaces.
    surfaces : sequence of str
        The inputs of the bare airframe (de, df, da, ...).
    outputs : sequence of str
        The aircraft responses (q, alpha, az, ...).
    coherence_method : {"error-propagation", "product", "multiple"}
        How the coherence of T is formed (docs/method.md §5.2).
    cond_max : float
        Condition number of T_ur above which a frequency is ``flagged``.
    units : dict of str to str, optional
        Channel units, copied into the responses.
    p : float
        Exponent of the composite's window weighting.

    Returns
    -------
    dict of (str, str) to FrequencyResponse
        ``{(output, surface): response}`` with ``method = "jio"``.

    Examples
    --------
    A stable plant y' = -y + u + d flown under feedback u = r - 2 y with a disturbance d: the
    surface u is correlated with d, JIO through the reference r still finds 1/(s + 1).

    >>> import numpy as np
    >>> import flightid as fid
    >>> from flightid.spectral.spectra import spectral_matrices
    >>> dt, n = 0.02, 10000
    >>> rng = np.random.default_rng(0)
    >>> r, d = rng.standard_normal(n), 0.3 * rng.standard_normal(n)
    >>> y, u = np.zeros(n), np.zeros(n)
    >>> for k in range(n - 1):
    ...     u[k] = r[k] - 2.0 * y[k]
    ...     y[k + 1] = y[k] + dt * (-y[k] + u[k] + d[k])
    >>> u[-1] = r[-1] - 2.0 * y[-1]
    >>> spectra = spectral_matrices([{"r": r, "u": u, "y": y}], dt, [20.0, 40.0],
    ...                             channels=["r", "u", "y"], band_radps=(0.3, 10.0))
    >>> T = fid.jio_responses(spectra, ["r"], ["u"], ["y"])[("y", "u")]
    >>> one = T.at([1.0])  # truth: -3.0 dB, -45 deg
    >>> T.method, abs(float(one.mag_db[0]) + 3.0) < 1.0, abs(float(one.phase_deg[0]) + 45.0) < 3.0
    ('jio', True, True)
    """
    if coherence_method not in COHERENCE_METHODS:
        raise FlightIdError("bad_coherence_method",
                            f"coherence_method must be one of {COHERENCE_METHODS}, got {coherence_method!r}")
    n_r, n_u, n_y = len(references), len(surfaces), len(outputs)
    if n_u > n_r:
        raise FlightIdError(
            "jio_underdetermined",
            f"JIO needs at least as many references as surfaces ({n_r} references, {n_u} surfaces):"
            " combine ganged surfaces into one pseudo-control",
        )
    if not n_r or not n_y:
        raise FlightIdError("jio_empty", "JIO needs references, surfaces and outputs")
    units = units or {}
    c = composite_arrays(spectra, references, list(outputs) + list(surfaces), p=p)
    A, B = c["H"][:, :n_y], c["H"][:, n_y:]  # (f, y, r), (f, u, r)
    gA, gB = c["coherence"][:, :n_y], c["coherence"][:, n_y:]
    eA, eB = c["random_error"][:, :n_y], c["random_error"][:, n_y:]
    Bp = np.linalg.pinv(B)  # (f, r, u)
    T = A @ Bp  # (f, y, u)
    absT2 = np.abs(T) ** 2

    def propagate(sA: np.ndarray, sB: np.ndarray) -> np.ndarray:
        """var(T)/|T|^2 for relative error variances sA of A and sB of B."""
        term = sA * np.abs(A) ** 2 + absT2 @ (sB * np.abs(B) ** 2)  # (f, y, r)
        return (term @ np.abs(Bp) ** 2) / np.maximum(absT2, 1e-300)

    eps_T = np.sqrt(propagate(eA**2, eB**2))
    if coherence_method == "error-propagation":
        fA = (1.0 - gA) / np.maximum(gA, 1e-12)
        fB = (1.0 - gB) / np.maximum(gB, 1e-12)
        g2 = 1.0 / (1.0 + propagate(fA, fB))
    elif coherence_method == "product":
        # dominant reference of each element (f, y, u): argmax_i |A_ki| |B+_ij|
        dom = np.argmax(np.abs(A)[:, :, :, None] * np.abs(Bp)[:, None, :, :], axis=2)
        gA_d = np.take_along_axis(gA, dom, axis=2)  # (f, y, u)
        gB_d = np.take_along_axis(gB.transpose(0, 2, 1), dom, axis=1)  # gB[f, u, dom[f,y,u]]
        g2 = gA_d * gB_d
    else:
        g2 = np.repeat(c["multiple_coherence"][:, :n_y, None], n_u, axis=2)
    Bn = B / np.linalg.norm(B, axis=2, keepdims=True)
    # T_ur ill-conditioned, or the references themselves too coherent to be separated (docs/method.md
    # §5.1: the conditioning on the references flags cond > conditioning.COND_MAX)
    flagged = (np.linalg.cond(Bn) > cond_max) | c["flagged"]
    windows = tuple(s.window_s for s in spectra)
    out = {}
    for k, y in enumerate(outputs):
        for j, u in enumerate(surfaces):
            out[(y, u)] = FrequencyResponse(
                c["freq_radps"], T[:, k, j], np.clip(g2[:, k, j], 0.0, 1.0), eps_T[:, k, j], u, y,
                "jio", windows, units.get(u, ""), units.get(y, ""), coherence_method,
                tuple(references), flagged,
            )
    return out
