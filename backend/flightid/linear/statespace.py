"""The general linear model of DERIVID (``docs/method.md`` §8.1)::

    M xdot = F x + G u(t - tau)
    y      = P(s) [H0 x + H1 xdot]
    T(s)   = P(s) (H0 + s H1) (s M - F)^-1 G diag(e^{-s tau_j})

``tau`` holds one pure delay per input (s), evaluated exactly as e^{-j w tau} in the frequency
domain. ``P(s)`` is diagonal: a first-order Pade sensor delay (Eq. 4 of the paper,
``(-s + 2/tau)/(s + 2/tau)``) on the outputs that have a nonzero ``output_pade_s`` (e.g. the alpha
and beta vanes), 1 on the others. Units are whatever the matrices carry (see
:mod:`flightid.identify.structures` for the Eq. 7/8 conventions).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import cast

import numpy as np
import scipy.linalg
from numpy.typing import ArrayLike, NDArray

from flightid.errors import FlightIdError
from flightid.interpolation import delayed_columns


def _matrix(name: str, a: ArrayLike, shape: tuple[int, int]) -> NDArray[np.float64]:
    m = np.asarray(a, dtype=float)
    if m.size != shape[0] * shape[1]:
        raise FlightIdError("model_shape", f"matrix {name} must be {shape[0]}x{shape[1]}, "
                            f"got shape {m.shape}", field=name)
    if not np.all(np.isfinite(m)):
        raise FlightIdError("model_not_finite", f"matrix {name} has non-finite entries", field=name)
    return m.reshape(shape)


@dataclass(frozen=True, eq=False)
class StateSpaceModel:
    """``M xdot = F x + G u(t - tau)``, ``y = H0 x + H1 xdot`` with Pade sensor delays.

    ``input_delay_s`` (one per input, s) and ``output_pade_s`` (one per output, s; 0 = none)
    default to zero. Matrices: M, F (n x n), G (n x m), H0, H1 (p x n).
    """

    M: NDArray[np.float64]
    F: NDArray[np.float64]
    G: NDArray[np.float64]
    H0: NDArray[np.float64]
    H1: NDArray[np.float64]
    states: tuple[str, ...]
    inputs: tuple[str, ...]
    outputs: tuple[str, ...]
    input_delay_s: NDArray[np.float64] = field(default_factory=lambda: np.zeros(0))
    output_pade_s: NDArray[np.float64] = field(default_factory=lambda: np.zeros(0))

    def __post_init__(self) -> None:
        n, m, p = len(self.states), len(self.inputs), len(self.outputs)
        set_ = object.__setattr__
        set_(self, "states", tuple(self.states))
        set_(self, "inputs", tuple(self.inputs))
        set_(self, "outputs", tuple(self.outputs))
        for name, shape in (("M", (n, n)), ("F", (n, n)), ("G", (n, m)), ("H0", (p, n)),
                            ("H1", (p, n))):
            set_(self, name, _matrix(name, getattr(self, name), shape))
        for name, size in (("input_delay_s", m), ("output_pade_s", p)):
            v = np.asarray(getattr(self, name), dtype=float).ravel()
            v = np.zeros(size) if v.size == 0 else v
            if v.size != size or np.any(v < 0) or not np.all(np.isfinite(v)):
                raise FlightIdError("model_delay", f"{name} must hold {size} finite values >= 0",
                                    field=name)
            set_(self, name, v)
        if abs(np.linalg.det(self.M)) < 1e-12 * max(1.0, np.abs(self.M).max()) ** n:
            raise FlightIdError("model_singular_M", "matrix M is singular", field="M")

    # ----------------------------------------------------------------- frequency domain
    def frequency_response(self, freq_radps: ArrayLike, output: str | None = None,
                           input: str | None = None) -> NDArray[np.complex128]:
        """Exact T(j w) at ``freq_radps`` (rad/s), vectorized.

        Shape (n_w, p, m); (n_w, m) if ``output`` is given; (n_w, p) if ``input`` is given;
        (n_w,) if both are.
        """
        w = np.atleast_1d(np.asarray(freq_radps, dtype=float))
        io = self.output_index(output) if output is not None else slice(None)
        ii = self.input_index(input) if input is not None else slice(None)
        s = 1j * w[:, None, None]
        X = np.linalg.solve(s * self.M - self.F, self.G + 0j)  # (n_w, n, m)
        T = (self.H0 + s * self.H1) @ X * np.exp(-s * self.input_delay_s)
        s_tau = s * self.output_pade_s[:, None]
        T = T * (2.0 - s_tau) / (2.0 + s_tau)  # (-s + 2/tau)/(s + 2/tau), 1 when tau = 0
        return T[:, io, ii]

    # ----------------------------------------------------------------- matrices
    def to_abcd(self) -> tuple[NDArray[np.float64], ...]:
        """(A, B, C, D) with A = M^-1 F, B = M^-1 G, C = H0 + H1 A, D = H1 B (delays left out)."""
        # numpy's stubs widen solve() of float64 to floating[Any]
        A = cast(NDArray[np.float64], np.linalg.solve(self.M, self.F))
        B = cast(NDArray[np.float64], np.linalg.solve(self.M, self.G))
        return A, B, self.H0 + self.H1 @ A, self.H1 @ B

    def augmented_abcd(self) -> tuple[NDArray[np.float64], ...]:
        """(A, B, C, D) with one extra state per Pade-delayed output (input delays left out).

        For delayed output k with ``a = 2/tau_k``: ``z' = -a z + a y_raw``, ``y = 2 z - y_raw``,
        which is ``(a - s)/(a + s) y_raw``.
        """
        A, B, C, D = self.to_abcd()
        k = np.flatnonzero(self.output_pade_s > 0)
        if k.size == 0:
            return A, B, C, D
        a = 2.0 / self.output_pade_s[k]
        n, nk = A.shape[0], k.size
        Aa = np.block([[A, np.zeros((n, nk))], [a[:, None] * C[k], -np.diag(a)]])
        Ba = np.vstack([B, a[:, None] * D[k]])
        Ca = np.hstack([C, np.zeros((C.shape[0], nk))])
        Da = D.copy()
        Ca[k] = np.hstack([-C[k], 2.0 * np.eye(nk)])
        Da[k] = -D[k]
        return Aa, Ba, Ca, Da

    def eigenvalues(self) -> NDArray[np.complex128]:
        """Eigenvalues of M^-1 F (rad/s), sorted by magnitude; Pade sensor states excluded."""
        ev = scipy.linalg.eigvals(self.F, self.M)
        return ev[np.lexsort((ev.imag, np.abs(ev)))]

    def output_index(self, name: str) -> int:
        try:
            return self.outputs.index(name)
        except ValueError:
            raise FlightIdError("unknown_output", f"model has no output {name!r}; outputs are "
                                f"{list(self.outputs)}", channel=name) from None

    def input_index(self, name: str) -> int:
        try:
            return self.inputs.index(name)
        except ValueError:
            raise FlightIdError("unknown_input", f"model has no input {name!r}; inputs are "
                                f"{list(self.inputs)}", channel=name) from None

    # ----------------------------------------------------------------- time domain
    def simulate(self, time_s: ArrayLike, u: ArrayLike | Mapping[str, ArrayLike],
                 x0: ArrayLike | None = None) -> NDArray[np.float64]:
        """Outputs (n_t, p) for inputs ``u`` (n_t, m) or a dict by input name, on a uniform grid.

        Exact zero-order-hold discretization (``expm`` of the augmented matrix); input delays
        as sample shifts with linear interpolation between samples (the first sample is held
        before the record starts); Pade sensor delays as extra states. ``x0`` (n) defaults to
        zero (trim).
        """
        t = np.asarray(time_s, dtype=float)
        U = self._input_matrix(t.size, u)
        if t.size < 2:
            raise FlightIdError("time_too_short", "simulation needs at least two time samples")
        dt = float(t[1] - t[0])
        if dt <= 0 or np.max(np.abs(np.diff(t) - dt)) > 1e-6 * dt:
            raise FlightIdError("time_not_uniform", "simulation needs a uniform, increasing "
                                "time base", field="time_s")
        Ud = delayed_columns(t, U, self.input_delay_s)
        A, B, C, D = self.augmented_abcd()
        n, m = A.shape[0], B.shape[1]
        E = scipy.linalg.expm(np.block([[A, B], [np.zeros((m, n + m))]]) * dt)
        Ad, Bd = E[:n, :n], E[:n, n:]
        x = np.zeros((t.size, n))
        if x0 is not None:
            x[0, : len(self.states)] = np.asarray(x0, dtype=float)
        for k in range(t.size - 1):
            x[k + 1] = Ad @ x[k] + Bd @ Ud[k]
        return x @ C.T + Ud @ D.T

    def _input_matrix(self, n_t: int, u: ArrayLike | Mapping[str, ArrayLike]) -> NDArray[np.float64]:
        if isinstance(u, Mapping):
            missing = [name for name in self.inputs if name not in u]
            if missing:
                raise FlightIdError("missing_input", f"no time history for inputs {missing}",
                                    channel=missing[0])
            U = np.column_stack([np.asarray(u[name], dtype=float) for name in self.inputs]) \
                if self.inputs else np.zeros((n_t, 0))
        else:
            U = np.asarray(u, dtype=float).reshape(n_t, -1)
        if U.shape != (n_t, len(self.inputs)):
            raise FlightIdError("input_shape", f"inputs must be ({n_t}, {len(self.inputs)}), "
                                f"got {U.shape}")
        return U


def select(model: StateSpaceModel, outputs: Sequence[str]) -> StateSpaceModel:
    """The same model with only ``outputs`` (in that order)."""
    k = [model.output_index(o) for o in outputs]
    return StateSpaceModel(model.M, model.F, model.G, model.H0[k], model.H1[k], model.states,
                           model.inputs, tuple(outputs), model.input_delay_s,
                           model.output_pade_s[k])
