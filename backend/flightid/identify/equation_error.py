"""Equation error in the frequency domain (docs/method.md §T2; Klein & Morelli ch. 5 and 7).

For the state equations ``M xdot = F x + G u`` of a structure, with the states measured (or
reconstructed: ``u, w, v`` from the air data, ``q, p, r`` from the gyros, ``theta, phi``), the
finite Fourier transforms of whole records (:func:`flightid.identify.fourier.fourier_transform`)
give, row by row and at every grid frequency,

    M Xd(w) = F X(w) + G U(w) e^(-jw tau) + c(w) b,

with ``Xd = jw X + x(T) e^(-jwT) - x(0)`` the exact transform of ``xdot`` over the record (no
numerical differentiation, no end leakage) and ``c(w) = (1 - e^(-jwT)) / (jw)`` the transform
of a constant: ``b`` absorbs constant offsets of the measured states and inputs (an offset of a
state cancels in ``Xd`` exactly). The entries of M, F and G are affine in the parameters
(:class:`~flightid.identify.structures.ModelStructure`), so the fit is one linear least-squares
problem in the free parameters that enter the state equations and the offsets, real and
imaginary parts stacked; each state equation is weighted by the inverse of its residual
standard deviation (one reweighting after an ordinary pass). Delays and output-side
parameters (Pade sensor delays) keep their start values.

Bounds: ordinary ``s^2 (A^T A)^-1`` and corrected for colored residuals as in T5
(:func:`flightid.identify.bounds.colored_covariance`, residuals in frequency order).

Equation error is biased when the regressors (the measured states) are noisy; its main use is
start values for T3/T4 (:func:`flightid.identify.output_error.transient_fit`) and a quick
cross-check.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from flightid.conventions import DEG
from flightid.errors import FlightIdError
from flightid.identify import bounds
from flightid.identify.fourier import TransientRecord, fourier_transform, frequency_grid
from flightid.identify.structures import ModelStructure, ParameterSet, parameter_set

STATE_CHANNELS: dict[str, tuple[str, float]] = {
    "u": ("u", 1.0), "w": ("w", 1.0), "v": ("v", 1.0),
    "q": ("q", DEG), "p": ("p", DEG), "r": ("r", DEG),
    "theta": ("theta", DEG), "phi": ("phi", DEG),
}
"""The record channel of each state of Eqs. 7/8 and its factor to the structures' units
(body velocities ft/s; rates and attitudes logged in deg/s and deg, the states in rad/s and
rad)."""


@dataclass(frozen=True)
class EquationErrorResult:
    """Estimates of T2: ``values`` of every structure parameter (free ones estimated,
    others as given), ``cr`` the colored-residual corrected and ``cr_ordinary`` the ordinary
    Cramér-Rao bound (parameter units) of each estimated one, the states' equations used
    (``rows``), the grid and ``parameter_set`` with the estimates as start values."""

    values: Mapping[str, float]
    cr: Mapping[str, float]
    cr_ordinary: Mapping[str, float]
    estimated: tuple[str, ...]
    rows: tuple[str, ...]
    freq_radps: NDArray[np.float64]
    parameter_set: ParameterSet
    method: str = "equation_error"
    offsets: Mapping[str, tuple[float, ...]] = field(default_factory=dict)

    def cr_percent(self, name: str) -> float:
        v = self.values[name]
        return 100.0 * self.cr[name] / abs(v) if v else float("inf")


def _state_matrix(record: TransientRecord, states: Sequence[str]) -> NDArray[np.float64]:
    cols = []
    for s in states:
        ch, k = STATE_CHANNELS.get(s, (s, 1.0))
        if ch not in record.outputs:
            raise FlightIdError("missing_channel", f"record {record.name!r} has no channel "
                                f"{ch!r} for state {s!r} (equation error needs the states "
                                "measured)", channel=ch, file=record.name)
        cols.append(np.asarray(record.outputs[ch], dtype=float) * k)
    return np.column_stack(cols)


def equation_error(structure: ModelStructure, records: Sequence[TransientRecord],
                   parameters: ParameterSet | None = None, *,
                   start: Mapping[str, float] | None = None,
                   config: Mapping[str, object] | None = None,
                   freq_radps: NDArray[np.float64] | None = None,
                   offsets: bool = True) -> EquationErrorResult:
    """T2: the free parameters of the state equations of ``structure`` from ``records``.

    Parameters
    ----------
    structure : ModelStructure
        Eq. 7/8 or any other structure whose M, F, G entries are parameters.
    records : sequence of TransientRecord
        Perturbation records of one test point; ``inputs`` hold the structure's inputs and
        ``outputs`` the state channels of :data:`STATE_CHANNELS` (record units).
    parameters, start, config
        The parameter status as for :func:`flightid.identify.output_error.output_error`;
        free parameters that do not enter M, F or G (sensor delays) keep their start values.
    freq_radps : array, optional
        Fit grid (rad/s); default :func:`flightid.identify.fourier.frequency_grid` (T8).
    offsets : bool
        Fit a constant offset per state equation (``b`` in the module docstring).

    Returns
    -------
    EquationErrorResult
    """
    if not records:
        raise FlightIdError("no_records", "equation error needs at least one record")
    ps = parameters if parameters is not None else parameter_set(structure, start, config)
    w = frequency_grid(records, structure.inputs) if freq_radps is None else np.asarray(
        freq_radps, dtype=float)
    shapes, offs, base, E = structure._layout
    n, m = len(structure.states), len(structure.inputs)
    names = list(structure.parameter_names)
    sl = {k: slice(offs[i], offs[i + 1]) for i, k in enumerate(("M", "F", "G"))}

    def mats(v: NDArray[np.float64]) -> tuple[NDArray[np.float64], ...]:
        return (v[sl["M"]].reshape(n, n), v[sl["F"]].reshape(n, n), v[sl["G"]].reshape(n, m))

    dyn = np.zeros(len(names), dtype=bool)
    for j in range(len(names)):
        dyn[j] = np.any(E[offs[0]:offs[3], j] != 0)
    est = [k for k in ps.free if dyn[names.index(k)] and not k.startswith("tau_")]
    if not est:
        raise FlightIdError("nothing_to_estimate", "no free parameter enters the state "
                            "equations", field=structure.name)
    # full = c + P theta over the free parameters; the non-estimated free ones at their starts
    nf = len(ps.free)
    start_free = np.array([ps.values[k] for k in ps.free], dtype=float)
    c = np.array(list(ps.expand(np.zeros(nf)).values()))
    P = np.column_stack([np.array(list(ps.expand(np.eye(nf)[j]).values())) - c
                         for j in range(nf)]) if nf else np.zeros((c.size, 0))
    ei = [ps.free.index(k) for k in est]
    keep = np.array([i not in ei for i in range(nf)])
    c_eff = c + P[:, keep] @ start_free[keep]
    P_eff = P[:, ei]
    v0 = base + E @ c_eff
    M0, F0, G0 = mats(v0)
    dv = E @ P_eff                                              # (size, n_est)
    rows = [i for i in range(n) if np.any([np.any(mats(dv[:, j])[0][i] != 0)
                                           or np.any(mats(dv[:, j])[1][i] != 0)
                                           or np.any(mats(dv[:, j])[2][i] != 0)
                                           for j in range(len(est))])]
    delay = v0[offs[5]:offs[6]]
    blocks_A, blocks_b = [], []
    for r in records:
        X = fourier_transform(_state_matrix(r, structure.states), r.dt_s, w)     # (K, n)
        U = fourier_transform(r.input_matrix(structure.inputs), r.dt_s, w)       # (K, m)
        U = U * np.exp(-1j * w[:, None] * delay[None, :])
        x = _state_matrix(r, structure.states)
        T = r.time_s.size * r.dt_s
        eT = np.exp(-1j * w * T)
        Xd = 1j * w[:, None] * X + x[-1][None, :] * eT[:, None] - x[0][None, :]
        const = (1 - eT) / (1j * w)
        # residual eps = M Xd - F X - G U - c b = a0 + sum_j theta_j a_j - c b (rows kept)
        a0 = (Xd @ M0.T - X @ F0.T - U @ G0.T)[:, rows]                         # (K, R)
        cols = []
        for j in range(len(est)):
            Mj, Fj, Gj = mats(dv[:, j])
            cols.append((Xd @ Mj.T - X @ Fj.T - U @ Gj.T)[:, rows])
        if offsets:
            for i in range(len(rows)):
                e = np.zeros((w.size, len(rows)), dtype=complex)
                e[:, i] = -const
                cols.append(e)
        A = np.stack(cols, axis=2)                                                # (K, R, q)
        blocks_A.append(A)
        blocks_b.append(-a0)
    weights = np.ones(len(rows))
    for _ in range(2):  # ordinary, then each equation weighted by its residual level
        Ar = np.concatenate([_real(A * weights[None, :, None]) for A in blocks_A])
        br = np.concatenate([_real((b * weights[None, :])[..., None])[..., 0] for b in blocks_b])
        sol, *_ = np.linalg.lstsq(Ar.reshape(-1, Ar.shape[-1]), br.ravel(), rcond=None)
        res = [b - A @ sol for A, b in zip(blocks_A, blocks_b)]
        level = np.sqrt(np.mean(np.concatenate([np.abs(e) ** 2 for e in res]), axis=0))
        weights = 1.0 / np.where(level > 0, level, 1.0)
    # residual blocks (K, 2R) and sensitivities d(res)/d(params) = -A (whitened), per record
    blocks = []
    for A, b in zip(blocks_A, blocks_b):
        e = (b - A @ sol) * weights[None, :]
        Aw = A * weights[None, :, None]
        blocks.append((np.concatenate([e.real, e.imag], axis=1),
                       -np.concatenate([Aw.real, Aw.imag], axis=1)))
    n_res = sum(bl[0].size for bl in blocks)
    q = sol.size
    s2 = sum(float(np.sum(bl[0] ** 2)) for bl in blocks) / max(n_res - q, 1)
    cov_o = bounds.ordinary_covariance(blocks, s2)
    cov_c = bounds.colored_covariance(blocks)
    theta = sol[:len(est)]
    full = c_eff + P_eff @ theta
    values = dict(zip(names, (float(v) for v in full)))
    sd_o, sd_c = bounds.standard_deviations(cov_o), bounds.standard_deviations(cov_c)
    new_ps = ParameterSet(ps.names, {**ps.values, **{k: values[k] for k in est}}, ps.status,
                          ps.constraints)
    offs_out = {structure.states[i]: (float(sol[len(est) + k]),)
                for k, i in enumerate(rows)} if offsets else {}
    return EquationErrorResult(values, {k: float(sd_c[i]) for i, k in enumerate(est)},
                               {k: float(sd_o[i]) for i, k in enumerate(est)}, tuple(est),
                               tuple(structure.states[i] for i in rows), w, new_ps,
                               offsets=offs_out)


def _real(A: NDArray[np.complex128]) -> NDArray[np.float64]:
    """Real and imaginary parts stacked along the equation axis (axis 1)."""
    return np.concatenate([A.real, A.imag], axis=1)


__all__ = ["STATE_CHANNELS", "EquationErrorResult", "equation_error"]
