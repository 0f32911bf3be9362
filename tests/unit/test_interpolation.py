"""The one interpolation rule (flightid.interpolation): np.interp's, for tables and time shifts,
and the stitched model's compiled kernel reads its tables by the same rule."""

from __future__ import annotations

import numpy as np
import pytest

from flightid.interpolation import delayed, delayed_columns, interp_rows
from flightid.stitch.kernel import _interp_index

RNG = np.random.default_rng(5)
XP = np.sort(RNG.uniform(300.0, 900.0, 9))
FP = RNG.standard_normal((9, 4))
X = np.concatenate([RNG.uniform(200.0, 1000.0, 200), XP, [XP[0] - 1.0, XP[-1] + 1.0]])


def test_interp_rows_is_np_interp_for_every_column() -> None:
    got = interp_rows(X, XP, FP)
    want = np.column_stack([np.interp(X, XP, FP[:, j]) for j in range(FP.shape[1])])
    assert got.shape == (X.size, 4)
    np.testing.assert_allclose(got, want, rtol=0.0, atol=1e-14)
    assert np.array_equal(interp_rows([1.0, 2.0], XP[:1], FP[:1]), np.repeat(FP[:1], 2, axis=0))


def test_the_kernel_reads_a_table_by_the_same_rule() -> None:
    """forces_into reads row k and its slope to row k + 1 at the clamped value (np.interp's
    arithmetic); interp_rows forms the fraction first: equal to rounding."""
    slope = np.diff(FP, axis=0) / np.diff(XP)[:, None]
    for v in X:
        k, vc = _interp_index(XP, float(v))
        row = FP[k] + slope[k] * (vc - XP[k])
        np.testing.assert_allclose(row, interp_rows(v, XP, FP)[0], rtol=0.0, atol=1e-14)


@pytest.mark.parametrize("delay_s", [0.0, 0.013, 0.02, 0.5, -0.031])
def test_delayed_shifts_on_the_own_time_base(delay_s: float) -> None:
    t = np.arange(200) * 0.02
    x = np.sin(3.0 * t)
    assert np.array_equal(delayed(t, x, delay_s), np.interp(t - delay_s, t, x))
    U = np.column_stack([x, np.cos(t)])
    both = delayed_columns(t, U, [delay_s, 0.0])
    assert np.array_equal(both[:, 0], delayed(t, x, delay_s)) and np.array_equal(both[:, 1], U[:, 1])
    assert delayed_columns(t, np.zeros((200, 0)), []).shape == (200, 0)
