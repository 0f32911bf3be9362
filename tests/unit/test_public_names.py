"""No two public functions (or classes) of the engine share a name, so a name says which one.

Walked: every module of ``flightid`` except the service packages ``flightid.api``, ``db``,
``jobs`` and ``cli`` and underscored modules. The service is left out on purpose: a thin route
and the service function behind it are named for the same resource (``routes.jobs.create_job``
calls ``services.jobs.create_job``), a layering the service keeps everywhere and that no
library user sees. Public: a top-level name without a leading underscore, defined in that
module (re-exports are the same object and count once)."""

from __future__ import annotations

import importlib
import inspect
import pkgutil
from collections import defaultdict

import flightid

SERVICE = ("flightid.api", "flightid.db", "flightid.jobs", "flightid.cli")


def _engine_modules() -> list[str]:
    names = []
    for info in pkgutil.walk_packages(flightid.__path__, "flightid."):
        parts = info.name.split(".")
        if info.name.startswith(SERVICE) or any(p.startswith("_") for p in parts[1:]):
            continue
        names.append(info.name)
    return names


def _public(kind: str) -> dict[str, list[str]]:
    where: dict[str, list[str]] = defaultdict(list)
    check = inspect.isfunction if kind == "function" else inspect.isclass
    for name in _engine_modules():
        module = importlib.import_module(name)
        for attr, obj in vars(module).items():
            if not attr.startswith("_") and check(obj) and obj.__module__ == name:
                where[attr].append(name)
    return where


def test_the_walk_sees_the_engine() -> None:
    modules = _engine_modules()
    assert {"flightid.io.campaign", "flightid.stitch.campaign", "flightid.pipeline.stages"} <= set(modules)
    assert not [m for m in modules if m.startswith(SERVICE)]


def test_no_two_public_functions_share_a_name() -> None:
    dups = {n: ms for n, ms in _public("function").items() if len(ms) > 1}
    assert dups == {}


def test_no_two_public_classes_share_a_name() -> None:
    dups = {n: ms for n, ms in _public("class").items() if len(ms) > 1}
    assert dups == {}


NOT_A_TRIM = {"ReferenceTrim": "the reference a perturbation model is written about (U0, W0, Theta0): "
                               "derived from a trim, in body axes and rad"}


def test_one_trim_type() -> None:
    """Every engine class that is a trim is a flightid.aircraft.Trim (the synthetic airframe's and
    the stitched model's add their own model state)."""
    from flightid.aircraft import Trim

    trims = {n: ms for n, ms in _public("class").items() if n.endswith("Trim") and n not in NOT_A_TRIM}
    assert set(trims) == {"Trim", "AirframeTrim", "StitchedTrim"}
    for name, (module,) in trims.items():
        assert issubclass(getattr(importlib.import_module(module), name), Trim), name
