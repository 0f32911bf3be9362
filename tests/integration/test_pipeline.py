"""The offline campaign pipeline (issue 6): results.json schema, exports, failure isolation,
stitching from approved point models only, and the ``flightid pipeline`` command."""

from __future__ import annotations

import json
import math
from pathlib import Path

import pytest

from flightid.cli import main
from flightid.errors import FlightIdError
from flightid.identify.structures import TABLE2_LONGITUDINAL
from flightid.pipeline import SCHEMA_VERSION, run_identify, summary

ROOT = Path(__file__).resolve().parents[2]

PM_KEYS = ("id", "test_point", "loading", "axis", "trim", "parameters", "costs", "j_ave",
           "modes", "verification", "responses", "flags", "structure_log", "correlation")


def _strict(path: Path) -> dict:
    def bad(c: str) -> None:
        raise ValueError(f"non-strict JSON constant {c}")
    return json.loads(path.read_text(encoding="utf-8"), parse_constant=bad)


def test_results_schema(quick_pipeline: Path, quick_results: dict) -> None:
    r = _strict(quick_pipeline / "results.json")
    assert r["schema_version"] == SCHEMA_VERSION == quick_results["schema_version"]
    size_mb = (quick_pipeline / "results.json").stat().st_size / 1e6
    print(f"\nresults.json {size_mb:.2f} MB, timings {r['timings_s']}")
    assert size_mb < 10.0
    assert not r["cancelled"] and not r["failures"], r["failures"]
    for key in ("campaign", "validation", "checks", "lss", "frequency_responses", "point_models",
                "stitched", "timings_s"):
        assert key in r, key
    assert {tp["id"] for tp in r["campaign"]["test_points"]} == {"TP1", "TP3", "TP3L"}
    assert all({"alt_ft", "kias", "mach", "loading"} <= set(tp) for tp in r["campaign"]["test_points"])
    ids = sorted(pm["id"] for pm in r["point_models"])
    assert ids == sorted(f"{tp}/{ld}/{ax}" for tp, ld in (("TP1", "heavy"), ("TP3", "heavy"),
                                                          ("TP3L", "light"))
                         for ax in ("longitudinal", "lateral"))
    for pm in r["point_models"]:
        assert all(k in pm for k in PM_KEYS), [k for k in PM_KEYS if k not in pm]
        for name, p in pm["parameters"].items():
            assert {"value", "unit", "cr_percent", "insensitivity_percent",
                    "status"} <= set(p), name
            assert p["unit"], name  # every Eq. 7/8 parameter has one (parameter_unit)
            assert p["status"] in ("free", "fixed", "eliminated", "constrained")
        assert pm["costs"] and all(isinstance(j, float) for j in pm["costs"].values())
        assert math.isclose(pm["j_ave"], sum(pm["costs"].values()) / len(pm["costs"]),
                            rel_tol=1e-9)
        assert pm["modes"] and all({"name", "damping", "frequency_radps", "eigenvalue"} <= set(m)
                                   for m in pm["modes"])
        assert pm["verification"]["jrms"]
        for hist in pm["verification"]["time_histories"].values():
            assert len(hist["time_s"]) <= 1000
            assert set(hist["model"]) <= set(hist["measured"])
        names = {x["name"] for x in pm["responses"]}
        assert names == set(pm["costs"])
        for x in pm["responses"]:
            n = len(x["freq_radps"])
            assert n >= 10 and all(len(x[k]) == n for k in ("mag_db", "phase_deg", "coherence",
                                                              "fit_mag_db", "fit_phase_deg"))
            lo, hi = x["band_radps"]
            assert 0 < lo < hi
    assert r["point_models"][0]["axis"] in ("longitudinal", "lateral")
    for lss in r["lss"].values():
        assert len(lss["points"]) >= 2 and {"w", "de", "theta"} <= set(lss["gradients"])
        assert {c["parameter"] for c in lss["constraints"]} == {"Xu", "Zu", "Mu"}
    for axes in r["frequency_responses"].values():
        for fr in axes.values():
            assert fr["method"] in ("direct", "conditioned", "jio")
            fig = fr["figures"]
            assert len(fig["windows"]) >= 2 and "composite_direct" in fig and "composite" in fig
    rec = next(iter(r["checks"]["records"].values()))
    assert "consistency" in rec and "correlation" in rec
    c = next(iter(rec["consistency"].values()))
    assert {"K", "tau_ms", "cost", "data", "fit"} <= set(c)
    assert {"recommendation", "coherence", "autospectrum_db"} <= set(rec["correlation"])


def test_sensor_corrections_against_sensor_truth(quick_results: dict, quick_truth: dict) -> None:
    """The checks stage's combined checks per test point, against the sensor truth: every sweep
    of each pilot input goes in (both dlon sweeps for pitch and alpha, both dped sweeps for yaw
    and beta, no roll sweep for beta: there the FCS keeps beta small and turbulence biased
    K_beta to 0.90-0.94 at 300-420 KIAS); gyro lags within 10 ms of the 15 ms skews, vane lags
    within 10 ms of the 45 ms filters, vane scale factors within 2 % (measured: lags 12-17 ms,
    vane lags 42-51 ms, K_alpha 1.007-1.021 for 1.02, K_beta 0.987-0.996)."""
    sensors = quick_truth["sensors"]
    truth_k = {"alpha": sensors["alpha_scale"], "beta": sensors["beta_scale"]}
    truth_ms = {"pitch": 1e3 * sensors["skew_s"]["q"], "roll": 1e3 * sensors["skew_s"]["p"],
                "yaw": 1e3 * sensors["skew_s"]["r"], "alpha": 1e3 * sensors["tau_alpha_s"],
                "beta": 1e3 * sensors["tau_beta_s"]}
    sweeps = {k: v for k, v in quick_truth["records"].items() if v["maneuver"] == "sweep"}
    for tp, entry in quick_results["checks"]["test_points"].items():
        c = entry["consistency"]
        of = {inp: sorted(n for n, v in sweeps.items()
                          if v["condition"] == tp and v["excited_input"] == inp)
              for inp in ("dlon", "dlat", "dped")}
        assert sorted(c["alpha"]["records"]) == of["dlon"] and len(of["dlon"]) == 2, tp
        assert sorted(c["beta"]["records"]) == of["dped"] and len(of["dped"]) == 2, tp
        for check, want_ms in truth_ms.items():
            assert abs(c[check]["tau_ms"] - want_ms) <= 10.0, (tp, check, c[check]["tau_ms"])
        for vane, k in truth_k.items():
            assert abs(c[vane]["K"] / k - 1.0) <= 0.02, (tp, vane, c[vane]["K"])


def test_identification_override_refits_a_given_structure(quick_campaign: Path,
                                                          quick_results: dict,
                                                          tmp_path: Path) -> None:
    """``identification`` tables given to the run (the API's job parameter) replace the
    manifest's: TP3L longitudinal told the pipeline's own final structure (every status and
    fixed value) comes back with that structure and the pipeline's J_ave and values. From the
    former stability-axis start values this fit ended at J_ave 1516 instead of 3.0. The table
    also fixes the throttle derivatives as Table 2 of the paper does, with no thrust channel in
    the data: they are kept, reported as fixed and not excited, and change nothing else."""
    pm = next(m for m in quick_results["point_models"]
              if m["test_point"] == "TP3L" and m["axis"] == "longitudinal")
    status = {k: p["status"] for k, p in pm["parameters"].items()
              if k not in ("Xdt", "Zdt", "Mdt")}  # thrust: not identified, added to the table
    spec = {"test_point": "TP3L", "axis": "longitudinal",
            "fixed": {k: pm["parameters"][k]["value"] for k, st in status.items()
                      if st == "fixed"},
            "eliminated": [k for k, st in status.items() if st == "eliminated"]}
    table2 = {k: TABLE2_LONGITUDINAL[k] for k in ("Xdt", "Zdt", "Mdt", "tau_dt")}
    spec["fixed"] |= table2
    got = run_identify(quick_campaign, tmp_path, test_points=["TP3L"], axes=["longitudinal"],
                       identification=[spec])
    new = next(m for m in got["point_models"] if m["axis"] == "longitudinal")
    print(f"\nTP3L longitudinal, override: J_ave {new['j_ave']:.4f} (pipeline {pm['j_ave']:.4f})")
    assert {k: p["status"] for k, p in new["parameters"].items() if k not in table2} == \
        {k: p["status"] for k, p in pm["parameters"].items() if k not in table2}
    assert new["j_ave"] == pytest.approx(pm["j_ave"], rel=1e-4)
    for k, v in table2.items():
        assert new["parameters"][k]["value"] == v and new["parameters"][k]["status"] == "fixed"
        assert "not excited" in new["parameters"][k]["note"]
    for k, p in pm["parameters"].items():
        if p["status"] == "free":
            assert new["parameters"][k]["value"] == pytest.approx(p["value"], rel=1e-3,
                                                                  abs=1e-3 * (p["cr"] or 0)), k
    bad = [{"test_point": "TP9", "axis": "longitudinal", "fixed": {"Xde": "zero"}}]
    with pytest.raises(FlightIdError) as err:
        run_identify(quick_campaign, tmp_path / "bad", identification=bad)
    assert {q.field for q in err.value.problems} == {"identification[1].test_point",
                                                     "identification[1].fixed.Xde"}
    assert not (tmp_path / "bad").exists()


def test_stitched_and_exports(quick_pipeline: Path, quick_results: dict) -> None:
    st = quick_results["stitched"]
    assert st is not None, quick_results.get("stitch_error")
    assert st["tables"] and st["trends"]
    val = st["validation"]
    assert {"v330_doublet_pitch", "v330l_doublet_roll"} <= set(val)
    print("\nstitched validation JRMS", {k: round(v["jrms"], 3) for k, v in val.items()})
    for k, rel in st["exports"].items():
        assert (quick_pipeline / rel).exists(), (k, rel)
    from flightid.stitch import load_stitched
    model = load_stitched(quick_pipeline / st["exports"]["json"])
    assert tuple(model.tables.anchor_names) == tuple(st["anchors"])


def test_summary_names_every_point_model(quick_results: dict) -> None:
    text = summary(quick_results)
    print("\n" + text)
    for pm in quick_results["point_models"]:
        assert f"{pm['test_point']}/{pm['loading']}/{pm['axis']}" in text


def test_one_failing_point_model_does_not_stop_the_others(quick_campaign: Path, tmp_path: Path,
                                                           monkeypatch: pytest.MonkeyPatch) -> None:
    """A point model whose fit raises is reported in ``failures``; the other axis goes on."""
    from flightid.pipeline import identification, stages

    real = identification.fit_axis

    def flaky(run, ar, *a, **k):  # noqa: ANN001
        if ar.axis == "lateral":
            raise RuntimeError("injected failure")
        return real(run, ar, *a, **k)

    monkeypatch.setattr(stages, "fit_axis", flaky)
    out = run_identify(quick_campaign, tmp_path, test_points=["TP3"])
    assert [pm["id"] for pm in out["point_models"]] == ["TP3/heavy/longitudinal"]
    assert [(f["id"], f["stage"]) for f in out["failures"]] == [("TP3/heavy/lateral", "identify")]
    assert "injected failure" in out["failures"][0]["error"]


def test_only_approved_through_the_command_line(quick_campaign: Path, quick_results: dict,
                                                 tmp_path: Path, capsys: pytest.CaptureFixture
                                                 ) -> None:
    """``--only-approved``: the stitched model is built from exactly those point models, their
    provenance reaches the export; one progress line per stage on stderr; summary on stdout."""
    approved = []
    for i, pm in enumerate(p for p in quick_results["point_models"] if p["loading"] == "heavy"):
        approved.append({**pm, "point_model_id": 100 + i, "version": 2,
                         "source": {"model_id": 100 + i, "version": 2, "reviewer": "a.tester",
                                    "approved_at": "2026-12-16T06:00:00+00:00"}})
    path = tmp_path / "approved.json"
    path.write_text(json.dumps(approved))
    out = tmp_path / "out"
    code = main(["pipeline", str(quick_campaign), "--out", str(out), "--only-approved", str(path)])
    cap = capsys.readouterr()
    assert code == 0, cap.err
    for stage in ("validate", "load", "stitch", "write", "done"):
        assert f"% {stage}" in cap.err, stage
    assert "identify" not in cap.err
    assert "stitched: anchors TP1, TP3" in cap.out
    r = _strict(out / "results.json")
    assert [p["point_model_id"] for p in r["point_models"]] == [p["point_model_id"]
                                                                 for p in approved]
    assert r["stitched"]["point_models"] == [p["point_model_id"] for p in approved]
    assert r["stitched"]["anchors"] == ["TP1", "TP3"]
    export = (out / r["stitched"]["exports"]["json"]).read_text()
    assert "a.tester" in export and "2026-12-16T06:00:00+00:00" in export


def test_bad_manifest_is_a_clear_error(tmp_path: Path, capsys: pytest.CaptureFixture) -> None:
    bad = tmp_path / "campaign.toml"
    bad.write_text("[aircraft\nname = 1\n")
    assert main(["pipeline", str(bad), "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err
    assert "campaign.toml" in err and not (tmp_path / "o" / "results.json").exists()


def test_bad_identification_file_is_a_clear_error(quick_campaign: Path, tmp_path: Path,
                                                  capsys: pytest.CaptureFixture) -> None:
    """``flightid pipeline --identification FILE``: a table naming an unknown test point and a
    non-numeric fixed value stops the run before anything is written (exit 2, both fields)."""
    tables = tmp_path / "structure.toml"
    tables.write_text('[[identification]]\ntest_point = "TP9"\naxis = "lateral"\n'
                      'fixed = { Nda = "none" }\n')
    out = tmp_path / "o"
    assert main(["pipeline", str(quick_campaign), "--out", str(out),
                 "--identification", str(tables)]) == 2
    err = capsys.readouterr().err
    assert "identification[1].test_point" in err and "identification[1].fixed.Nda" in err, err
    assert not out.exists()
    (tmp_path / "empty.toml").write_text("title = 'none'\n")
    assert main(["pipeline", str(quick_campaign), "--out", str(out),
                 "--identification", str(tmp_path / "empty.toml")]) == 2
    assert "no [[identification]] table" in capsys.readouterr().err


def test_cancel_stops_at_the_next_stage_and_writes_nothing(quick_campaign: Path,
                                                          tmp_path: Path) -> None:
    from flightid.pipeline import run_pipeline

    stages: list[str] = []
    out = run_pipeline(quick_campaign, tmp_path, progress=lambda f, s: stages.append(s),
                       cancel=lambda: True)
    assert out.cancelled is True and stages == ["validate"]
    assert not (tmp_path / "results.json").exists()


def test_stage_functions_on_a_campaign_without_sweeps_or_lss(quick_campaign: Path,
                                                             tmp_path: Path) -> None:
    """A campaign of doublets only: the LSS and frequency-response stages find nothing to do
    and say so in their (empty) results instead of failing on a missing test point."""
    import shutil
    import tomllib

    import tomli_w

    from flightid.pipeline import run_frequency_responses, run_lss

    manifest = tomllib.loads(quick_campaign.read_text(encoding="utf-8"))
    manifest["record"] = [r for r in manifest["record"]
                          if r["maneuver"] == "doublet" and r.get("test_point") == "TP3"]
    for r in manifest["record"]:
        shutil.copy(quick_campaign.parent / r["file"], tmp_path / r["file"])
    (tmp_path / "campaign.toml").write_text(tomli_w.dumps(manifest), encoding="utf-8")
    lss = run_lss(tmp_path / "campaign.toml", tmp_path / "out")
    assert lss["lss"] == {}
    fr = run_frequency_responses(tmp_path / "campaign.toml", tmp_path / "out")
    assert fr["frequency_responses"] == {}


def test_recorder_files_go_to_the_transient_path(quick_campaign: Path, tmp_path: Path) -> None:
    """The worked example of docs/user-guide.md (bringing your own data): TP3's doublets as a
    data system writes them (its own column names, rad/s as ``rps``, g, the control law's command
    in g, airspeed from the test card's true airspeed) with a manifest mapping the names. The
    run says why the frequency-response path has nothing, identifies by output error
    (docs/method.md §T8) and records the method and its diagnostics; Mde, Zw and Mq, which one
    pitch doublet determines, come out near the truth."""
    import importlib.util

    spec = importlib.util.spec_from_file_location("foreign_csv", ROOT / "examples" / "foreign_csv.py")
    foreign = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(foreign)
    manifest = foreign.write_foreign(quick_campaign.parent, tmp_path / "flight_17")
    assert main(["validate", str(manifest)]) == 0
    got = run_identify(manifest, tmp_path / "out", test_points=["TP3"], axes=["longitudinal"])
    assert not got["failures"], got["failures"]
    assert any("TP3 longitudinal: no point model by frequency responses: no sweep or multisine "
               "of at least 20 s (records: doublet x1)" in m for m in got["messages"])
    (pm,) = got["point_models"]
    assert pm["method"] == "output_error" and "no sweep of 20 s" in pm["method_reason"]
    assert pm["records"] == ["flight_17_pitch_doublet"] and "inadequate" in pm["diagnostics"]
    assert pm["kias"] == pytest.approx(300.0, abs=0.5)
    truth = json.loads((quick_campaign.parent / "truth.json").read_text())
    lon = truth["conditions"]["TP3"]["longitudinal"]
    for k in ("Mde", "Zw", "Mq"):
        err = pm["parameters"][k]["value"] / lon[k] - 1.0
        print(f"TP3 {k} from one doublet: {100 * err:+.1f} % "
              f"(CR {pm['parameters'][k]['cr_percent']:.1f} %)")
        assert abs(err) < 0.10, k


def test_nothing_to_identify_exits_1(quick_campaign: Path, tmp_path: Path, capsys) -> None:
    import shutil
    import tomllib

    import tomli_w

    doc = tomllib.loads(quick_campaign.read_text())
    doc["record"] = [r for r in doc["record"] if r["maneuver"] == "trim"]
    for r in doc["record"]:
        shutil.copy(quick_campaign.parent / r["file"], tmp_path / r["file"])
    (tmp_path / "campaign.toml").write_text(tomli_w.dumps(doc))
    assert main(["pipeline", str(tmp_path / "campaign.toml"), "--out", str(tmp_path / "o")]) == 1
    assert "0 point models" in capsys.readouterr().out
