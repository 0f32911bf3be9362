"""The dashboard's view cache (issue 20): floats rounded to what is drawn, one build per data
version, 304 for a client that has the view, a new version after a review."""

from __future__ import annotations

import math

from flightid.api.services.viewcache import SIGNIFICANT_DIGITS, ViewCache, rounded


def test_rounded_keeps_significant_digits_and_nulls_non_finite():
    x = {"a": [math.pi, -1.23456789e-7, 12345678.9, float("nan"), float("inf")], "b": (1, "s", None, True)}
    r = rounded(x)
    assert r["a"][:3] == [3.14159, -1.23457e-07, 12345700.0] and r["a"][3:] == [None, None]
    assert r["b"] == [1, "s", None, True]
    assert all(abs(v - w) <= 10 ** (1 - SIGNIFICANT_DIGITS) * abs(w) for v, w in zip(r["a"][:3], x["a"][:3]))


def test_a_view_is_built_once_per_key_and_evicted_least_recently_used():
    cache, builds = ViewCache(size=2), []

    def build(n):
        return lambda: builds.append(n) or {"n": n}

    body, etag = cache.get(("v", 1), build(1))
    assert body == b'{"n":1}' and etag.startswith('"')
    assert cache.get(("v", 1), build(1)) == (body, etag) and builds == [1]
    cache.get(("v", 2), build(2))
    cache.get(("v", 1), build(1))  # 1 is now the most recent
    cache.get(("v", 3), build(3))  # evicts 2
    cache.get(("v", 1), build(1))
    cache.get(("v", 2), build(2))
    assert builds == [1, 2, 3, 2]


def test_a_failed_build_is_not_cached():
    cache = ViewCache()

    def boom():
        raise ValueError("no results")

    for _ in range(2):
        try:
            cache.get(("v",), boom)
        except ValueError:
            pass
    assert cache.get(("v",), lambda: [1])[0] == b"[1]"
