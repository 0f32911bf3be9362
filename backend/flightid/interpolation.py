"""Linear interpolation with end values held: the one rule of the engine's table look-ups and
time shifts (``np.interp``'s rule).

The stitched model's derivative and trim tables are read with :func:`interp_rows`, in Python
and in its compiled kernel (:func:`flightid.stitch.kernel._interp_index` is the same rule written
for numba's nopython mode, which cannot call this module; a unit test keeps the two equal).
Input delays, sensor skews and lags shift a signal on its own time base with :func:`delayed`.
Plain 1-D look-ups call ``np.interp`` directly: it is this rule.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray


def interp_rows(x: ArrayLike, xp: NDArray[np.float64], fp: NDArray[np.float64]) -> NDArray[np.float64]:
    """Every column of a table at ``x``: linear between rows, end rows held.

    Parameters
    ----------
    x : float or array of float, shape (m,)
        Where to read the table (e.g. true airspeed, ft/s).
    xp : array of float, shape (n,)
        The table's breakpoints, increasing.
    fp : array of float, shape (n, k)
        The table: one row per breakpoint.

    Returns
    -------
    array of float, shape (m, k)
        One row per value of ``x``; each column as ``np.interp(x, xp, fp[:, j])`` (one
        breakpoint: its row everywhere).

    Examples
    --------
    >>> import numpy as np
    >>> from flightid.interpolation import interp_rows
    >>> table = np.array([[0.0, 10.0], [1.0, 30.0]])
    >>> interp_rows([-1.0, 0.25, 5.0], np.array([0.0, 2.0]), table).tolist()
    [[0.0, 10.0], [0.125, 12.5], [1.0, 30.0]]
    """
    x = np.atleast_1d(np.asarray(x, dtype=float))
    if xp.size == 1:
        return np.repeat(fp[:1], x.size, axis=0)
    xc = np.clip(x, xp[0], xp[-1])
    k = np.clip(np.searchsorted(xp, xc, side="right") - 1, 0, xp.size - 2)
    frac = (xc - xp[k]) / (xp[k + 1] - xp[k])
    return fp[k] + (fp[k + 1] - fp[k]) * frac[:, None]


def delayed(time_s: NDArray[np.float64], x: ArrayLike, delay_s: float) -> NDArray[np.float64]:
    """``x(t - delay_s)`` on the signal's own time base: linear between samples, the first
    sample held before the record starts and the last after it ends (a negative delay
    advances the signal: a sensor lag removed).

    Parameters
    ----------
    time_s : array of float, shape (n,)
        Increasing time base (s).
    x : array of float, shape (n,)
        The signal.
    delay_s : float
        Delay (s).

    Returns
    -------
    array of float, shape (n,)
        The delayed signal.

    Examples
    --------
    >>> import numpy as np
    >>> from flightid.interpolation import delayed
    >>> t = np.arange(5) * 0.1
    >>> delayed(t, [0.0, 1.0, 2.0, 3.0, 4.0], 0.15).round(12).tolist()
    [0.0, 0.0, 0.5, 1.5, 2.5]
    """
    return np.interp(time_s - delay_s, time_s, np.asarray(x, dtype=float))


def delayed_columns(time_s: NDArray[np.float64], U: NDArray[np.float64],
                    delays_s: ArrayLike) -> NDArray[np.float64]:
    """Each column ``j`` of ``U`` (n, m) delayed by ``delays_s[j]`` (:func:`delayed`); ``U``
    itself when it has no columns."""
    if not U.shape[1]:
        return U
    taus = np.asarray(delays_s, dtype=float)
    return np.column_stack([delayed(time_s, U[:, j], float(tau)) for j, tau in enumerate(taus)])
