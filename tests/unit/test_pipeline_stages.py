"""flightid.pipeline.stages.STAGES: which stage objects one call walks, in order (no records
read: the plan alone decides)."""

from __future__ import annotations

import flightid.pipeline as pipeline
from flightid.pipeline.stages import ORDER, STAGES, Plan
from flightid.results import PointModel


def _walked(last: str, approved: list[PointModel] | None = None) -> list[str]:
    plan = Plan(ORDER.index(last), ["TP1"], ("longitudinal",), approved, None, None)
    return [s.name for s in STAGES if s.applies(plan)]


def test_identifying_runs_walk_the_stages_up_to_the_last() -> None:
    assert _walked("lss") == ["checks", "lss"]
    assert _walked("identify") == ["checks", "lss", "point models"]
    assert _walked("stitch") == ["checks", "lss", "point models", "stitch"]


def test_given_point_models_skip_identification() -> None:
    pm = PointModel(id="TP1/heavy/longitudinal", test_point="TP1", loading="heavy", axis="longitudinal")
    assert _walked("stitch", [pm]) == ["given point models", "stitch"]
    assert _walked("identify", [pm]) == ["given point models"]


def test_the_package_only_names_what_run_defines() -> None:
    from flightid.pipeline import run

    assert all(getattr(pipeline, n) is getattr(run, n) for n in pipeline.__all__)
