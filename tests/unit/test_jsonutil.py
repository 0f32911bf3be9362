"""flightid.jsonutil.jsonable: whole numeric arrays in one step give what the element-wise rules
give (Python ints, floats, bools; NaN and inf as None; complex as [re, im])."""

from __future__ import annotations

import json

import numpy as np

from flightid.jsonutil import jsonable


def _elementwise(x):
    """The rules applied element by element (the reference)."""
    if isinstance(x, np.ndarray):
        return [_elementwise(v) for v in x] if x.ndim else _elementwise(x[()])
    if isinstance(x, (bool, np.bool_)):
        return bool(x)
    if isinstance(x, (int, np.integer)):
        return int(x)
    if isinstance(x, (float, np.floating)):
        return float(x) if np.isfinite(x) else None
    if isinstance(x, (complex, np.complexfloating)):
        return [_elementwise(x.real), _elementwise(x.imag)]
    return x


def test_arrays_equal_the_element_wise_rules() -> None:
    rng = np.random.default_rng(0)
    cases = [np.array(3.0), np.array([1.0, np.nan, -np.inf]), np.arange(5), np.array([True, False]),
             rng.standard_normal((30, 4)), np.array([1 + 2j, np.nan]), np.zeros((0, 3)),
             np.float32([1.5, 2.25]), np.int8([1, -2]), np.uint64([2**63])]
    for c in cases:
        got, ref = jsonable(c), _elementwise(c)
        assert json.dumps(got, allow_nan=False) == json.dumps(ref, allow_nan=False), c
        assert type(got) is type(ref)
    assert jsonable({"a": np.array([[1.0, np.nan]]), 2: (np.float64(0.5),)}) == {
        "a": [[1.0, None]], "2": [0.5]}
