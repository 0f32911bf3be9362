"""Truth anchors for the stitching tests: the synthetic airframe's exact point models at the
paper's identification points (20,000 ft: 200, 250, 300, 360, 420 KIAS heavy; 300 KIAS light)
and its trim shots every 20 KIAS (200-440 KIAS, heavy)."""

from __future__ import annotations

import pytest
from stitchtruth import ALT_FT, ANCHOR_KIAS

from flightid.aircraft import HEAVY, LIGHT
from flightid.flightsim.airframe import Airframe
from flightid.stitch.baseline import StitchPointModel
from flightid.stitch.model import StitchedModel
from flightid.stitch.tables import build_tables


@pytest.fixture(scope="session")
def truth_heavy() -> Airframe:
    return Airframe(HEAVY)


@pytest.fixture(scope="session")
def truth_light() -> Airframe:
    return Airframe(LIGHT)


@pytest.fixture(scope="session")
def heavy_points(truth_heavy: Airframe) -> list[StitchPointModel]:
    return [StitchPointModel.from_linear_airframe(truth_heavy.linearize(truth_heavy.trim(ALT_FT, k)),
                                            f"TP{i + 1}",
                                            source={"model_id": f"truth-TP{i + 1}-heavy",
                                                    "reviewer": "test", "approved_at":
                                                    "2026-12-12T00:00:00+00:00"})
            for i, k in enumerate(ANCHOR_KIAS)]


@pytest.fixture(scope="session")
def light_tp3(truth_light: Airframe) -> StitchPointModel:
    return StitchPointModel.from_linear_airframe(truth_light.linearize(truth_light.trim(ALT_FT, 300.0)),
                                           "TP3")


@pytest.fixture(scope="session")
def trim_shots(truth_heavy: Airframe) -> list[dict]:
    shots = []
    for k in range(200, 441, 20):
        t = truth_heavy.trim(ALT_FT, float(k))
        shots.append({"kias": float(k), "alt_ft": ALT_FT, "alpha_deg": t.alpha_deg,
                      "theta_deg": t.theta_deg, "de_deg": t.de_deg, "df_deg": t.df_deg,
                      "thrust_lbf": t.thrust_lbf, "loading": HEAVY})
    return shots


@pytest.fixture(scope="session")
def model(heavy_points: list[StitchPointModel], light_tp3: StitchPointModel,
          trim_shots: list[dict]) -> StitchedModel:
    """All anchors baselined to HEAVY (the light TP3 is not chosen: a heavy TP3 exists)."""
    return StitchedModel(build_tables([*heavy_points, light_tp3], HEAVY, trim_shots=trim_shots))


@pytest.fixture(scope="session")
def model_from_light_tp3(heavy_points: list[StitchPointModel], light_tp3: StitchPointModel,
                         trim_shots: list[dict]) -> StitchedModel:
    """The paper's scaling test: TP3 identified light, baselined to HEAVY with the others."""
    pts = [p for p in heavy_points if p.test_point != "TP3"] + [light_tp3]
    return StitchedModel(build_tables(pts, HEAVY, trim_shots=trim_shots))
