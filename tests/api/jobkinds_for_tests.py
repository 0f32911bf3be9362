"""Job kinds for the tests only, loaded through FLIGHTID_EXTRA_EXECUTORS=jobkinds_for_tests:EXECUTORS
(in the test process and in the worker processes of a ``flightid serve`` subprocess)."""

from __future__ import annotations

import time
from typing import Any

from flightid.jobs.executors import Executor, JobContext, persist_pipeline


def sleep(ctx: JobContext) -> dict[str, Any]:
    """Sleep ``seconds`` in ``steps`` steps, reporting progress and honouring cancel."""
    seconds, steps = float(ctx.params.get("seconds", 1.0)), int(ctx.params.get("steps", 10))
    for i in range(steps):
        ctx.check_cancel()
        time.sleep(seconds / steps)
        ctx.progress((i + 1) / steps, f"step {i + 1}/{steps}")
        ctx.log(f"step {i + 1}")
    return {"slept_s": seconds}


def count(ctx: JobContext) -> dict[str, Any]:
    return {"n": ctx.params.get("n", 0)}


def point_models(ctx: JobContext) -> dict[str, Any]:
    """Sleep like :func:`sleep`, then return one made-up point model per ``axes`` entry, stored
    by the pipeline's own persist step (provisional rows to review, in seconds, not minutes)."""
    result = sleep(ctx)
    axes = ctx.params.get("axes", ["longitudinal", "lateral"])
    return result | {"point_models": [{"test_point": "TP3", "loading": "heavy", "axis": a, "parameters": {},
                                       "j_ave": 1.0 + i} for i, a in enumerate(axes)]}


# nonce: a value that only makes two otherwise equal jobs distinct (no reuse of the first)
EXECUTORS = {"sleep": Executor(sleep, needs_campaign=False, params=frozenset({"seconds", "steps", "nonce"})),
             "count": Executor(count, needs_campaign=False, params=frozenset({"n"})),
             "point_models": Executor(point_models, persist_pipeline,
                                      params=frozenset({"seconds", "steps", "axes", "nonce"}))}
