"""``simulate-campaign --points N``: N test points on an altitude-airspeed grid, both loadings,
inside the FCS schedule and below Mach 0.85; every point gets one sweep per input, the doublets,
LSS and SHSS; a bad count is refused before anything is written."""

from __future__ import annotations

from collections import Counter
from pathlib import Path

import pytest

from flightid.cli import main
from flightid.flightsim.campaign import (
    GRID_ALT_FT,
    GRID_KIAS,
    MAX_GRID_POINTS,
    SWEEP_INPUTS,
    build_cases,
    grid_points,
    plan_campaign,
)
from flightid.physics.atmosphere import isa, kias_to_vtas


@pytest.mark.parametrize("n", [1, 2, 7, 100, MAX_GRID_POINTS])
def test_grid_points_cover_the_envelope_with_both_loadings(n: int) -> None:
    pts = grid_points(n)
    assert len(pts) == n and len({p[0] for p in pts}) == n
    loadings = Counter(p[3] for p in pts)
    assert loadings["heavy"] == (n + 1) // 2 and loadings["light"] == n // 2
    for _id, alt, kias, _loading in pts:
        assert GRID_ALT_FT[0] <= alt <= GRID_ALT_FT[1] and GRID_KIAS[0] <= kias <= GRID_KIAS[1]
        assert float(kias_to_vtas(kias, alt)) / float(isa(alt).speed_of_sound_ftps) < 0.85
    if n >= 100:  # a real grid: several altitudes and airspeeds
        assert len({p[1] for p in pts}) >= 4 and len({p[2] for p in pts}) >= 8


def test_plan_has_one_sweep_per_input_and_the_quick_extras() -> None:
    plan = plan_campaign(points=4)
    per_point = Counter(p.condition.id for p in plan if p.condition.role == "identification")
    assert set(per_point) == {"G001", "G001L", "G002", "G002L"}
    assert set(per_point.values()) == {len(SWEEP_INPUTS) + 3 + 2}
    quick = plan_campaign(quick=True)
    extras = lambda pl: sorted(p.name for p in pl if p.condition.role != "identification")  # noqa: E731
    assert extras(plan) == extras(quick)


def test_grid_cases_are_designed_stable_at_every_point() -> None:
    """The design step (trims, gains, closed loops) succeeds at both altitudes and the speed limits."""
    cases, plan, truth = build_cases(points=10)
    assert len(cases) == len(plan) and truth["points"] == 10
    alts = {c["alt_ft"] for c in truth["conditions"].values() if c["role"] == "identification"}
    assert alts == set(GRID_ALT_FT)
    for c in truth["conditions"].values():
        assert max(z[0] for z in c["closed_loop_eigenvalues"]) < 0.0


def test_bad_point_counts_are_refused_before_writing(tmp_path: Path, capsys: pytest.CaptureFixture) -> None:
    for n in ("0", str(MAX_GRID_POINTS + 1)):
        assert main(["simulate-campaign", str(tmp_path / "out"), "--points", n]) == 2
        assert "points must be between 1 and" in capsys.readouterr().err
    assert not (tmp_path / "out").exists()
