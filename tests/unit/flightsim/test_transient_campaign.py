"""``flightid simulate-campaign --maneuvers transient`` (issue 19): 3-2-1-1s of 20 s and doublets
of 12 s in both axes at every test point, in closed loop, with their truth; the pipeline's
``auto`` method takes them to the transient path."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from flightid.cli import main
from flightid.flightsim.campaign import CampaignSummary
from flightid.flightsim.transient import CAMPAIGN_DURATION_S, TRANSIENT_SET, generate_transient_campaign
from flightid.io.campaign import load_campaign


@pytest.fixture(scope="module")
def transient_campaign(tmp_path_factory: pytest.TempPathFactory) -> CampaignSummary:
    return generate_transient_campaign(tmp_path_factory.mktemp("transient") / "camp", seed=0,
                                       quick=True)


def test_records_and_truth(transient_campaign: CampaignSummary) -> None:
    s = transient_campaign
    assert s.test_points == ("TP1", "TP3", "TP3L") and s.n_records == 3 * len(TRANSIENT_SET)
    camp = load_campaign(s.manifest_path)
    kinds = {(e.test_point, e.maneuver, e.axis) for e in camp.records}
    for tp in s.test_points:
        for spec in TRANSIENT_SET:
            assert (tp, spec.maneuver, spec.axis) in kinds
    truth = json.loads(Path(s.truth_path).read_text())
    assert truth["maneuvers"] == "transient"
    for tp in s.test_points:
        cond = truth["conditions"][tp]
        assert {"Zw", "Mq", "Zde", "Mde"} <= set(cond["longitudinal"])
        assert {"Yv", "Lp", "Nr", "Lda", "Ndr"} <= set(cond["lateral"])
        assert max(z[0] for z in cond["closed_loop_eigenvalues"]) < 0  # closed loop stable
    for name, rec in truth["records"].items():
        assert rec["duration_s"] == pytest.approx(CAMPAIGN_DURATION_S[rec["maneuver"]]), name
        assert 8.0 <= rec["duration_s"] <= 20.0


@pytest.mark.slow
def test_auto_takes_the_transient_path(transient_campaign: CampaignSummary, tmp_path: Path) -> None:
    from flightid.pipeline import run_identify

    got = run_identify(transient_campaign.manifest_path, tmp_path / "out", test_points=["TP3"])
    assert not got["failures"], got["failures"]
    pms = {pm["axis"]: pm for pm in got["point_models"]}
    assert set(pms) == {"longitudinal", "lateral"}
    for pm in pms.values():
        assert pm["method"] in ("output_error", "output_error (filter error)")
        assert "no sweep of 20 s" in pm["method_reason"]
        assert "inadequate" in pm["diagnostics"]


def test_command_wiring(tmp_path: Path, capsys: pytest.CaptureFixture,
                        monkeypatch: pytest.MonkeyPatch) -> None:
    seen = {}

    def fake(out_dir, *, seed, quick, fmt):  # type: ignore[no-untyped-def]
        seen.update(out_dir=out_dir, seed=seed, quick=quick, fmt=fmt)
        return CampaignSummary(Path(out_dir), Path(out_dir) / "campaign.toml",
                               Path(out_dir) / "truth.json", ("a.csv",), ("a",), ("TP1",), 1,
                               {"design": 1.0, "simulate": 2.0, "write": 0.5})

    monkeypatch.setattr("flightid.flightsim.transient.generate_transient_campaign", fake)
    assert main(["simulate-campaign", str(tmp_path), "--maneuvers", "transient", "--seed", "3",
                 "--quick"]) == 0
    assert seen == {"out_dir": str(tmp_path), "seed": 3, "quick": True, "fmt": "csv"}
    assert "quick transient campaign" in capsys.readouterr().out
    assert main(["simulate-campaign", str(tmp_path), "--maneuvers", "transient",
                 "--points", "4"]) == 2
