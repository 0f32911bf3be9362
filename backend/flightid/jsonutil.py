"""Strict-JSON copies of engine results (results.json, stitched exports, API payloads)."""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

import numpy as np


def jsonable(x: Any) -> Any:
    """Strict-JSON copy: mappings with str keys, tuples and arrays as lists, numpy scalars as
    Python ones, NaN/inf as None (JSON has no NaN), complex as [re, im]; anything else that JSON
    cannot hold (paths, ...) as its ``str``."""
    if isinstance(x, Mapping):
        return {str(k): jsonable(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [jsonable(v) for v in x]
    if isinstance(x, np.ndarray):
        # whole arrays of plain numbers in one step (tolist gives Python ints, floats and bools,
        # as the element-wise rules would): results.json holds millions of them
        if x.dtype.kind in "biu" or (x.dtype.kind == "f" and bool(np.isfinite(x).all())):
            return x.tolist()
        return jsonable(x.tolist())
    if isinstance(x, (bool, np.bool_)):
        return bool(x)
    if isinstance(x, (int, np.integer)):
        return int(x)
    if isinstance(x, (float, np.floating)):
        return float(x) if math.isfinite(x) else None
    if isinstance(x, (complex, np.complexfloating)):
        return [jsonable(x.real), jsonable(x.imag)]
    if isinstance(x, str) or x is None:
        return x
    return str(x)
