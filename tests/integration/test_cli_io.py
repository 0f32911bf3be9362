"""`flightid inspect` and `flightid validate`: output, exit codes, `python -m flightid`."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from flightid.cli import main
from flightid.io.records import Record, write_csv, write_hdf5
from manifests import manifest, record_table

ROOT = Path(__file__).resolve().parents[2]

MANIFEST = manifest(record_table("tp3_long_sweep_1.csv", test_point="TP3", maneuver="sweep", axis="pitch",
                                excited_input="dlon"))


def sweep() -> Record:
    t = np.arange(0, 30.0 + 1e-9, 1 / 64)
    return Record("tp3_long_sweep_1", t,
                  {"dlon": np.sin(t), "de": np.cos(t), "q": 2 * np.sin(t), "az": -np.sin(t)},
                  {"dlon": "in", "de": "deg", "q": "deg/s", "az": "ft/s^2"},
                  {"maneuver": "sweep", "axis": "pitch", "excited_input": "dlon"})


@pytest.fixture
def campaign(tmp_path: Path) -> Path:
    write_csv(sweep(), tmp_path / "tp3_long_sweep_1.csv")
    (tmp_path / "campaign.toml").write_text(MANIFEST)
    return tmp_path / "campaign.toml"


def test_validate_ok(campaign: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["validate", str(campaign)]) == 0
    out = capsys.readouterr().out
    print(out)
    assert out.count("\n") == 1 and "valid: 1 records, 1 test points, 1 loadings" in out


def test_validate_reads_each_record_once(campaign: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    from flightid.io.campaign import Campaign

    reads: list[str] = []
    original = Campaign.load_record

    def counted(self, entry, **kw):
        reads.append(entry.file)
        return original(self, entry, **kw)

    monkeypatch.setattr(Campaign, "load_record", counted)
    assert main(["validate", str(campaign)]) == 0
    assert len(reads) == len(set(reads)) == 1


def test_validate_problems(campaign: Path, capsys: pytest.CaptureFixture[str]) -> None:
    campaign.write_text(MANIFEST.replace('loading = "heavy"', 'loading = "nope"')
                        + '\n[[record]]\nfile = "gone.csv"\nmaneuver = "trim"\n')
    assert main(["validate", str(campaign)]) == 2
    err = capsys.readouterr().err
    print(err)
    assert "[unknown_loading]" in err and "test_point[1].loading" in err
    assert "[missing_file]" in err and "gone.csv" in err and "2 problem(s)" in err
    assert "Traceback" not in err


def test_inspect_csv_and_hdf5(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    rec = sweep()
    write_csv(rec, tmp_path / "a.csv")
    write_hdf5([rec, Record("second", rec.time_s[:200], {"q": rec["q"][:200]}, {"q": "deg/s"})],
               tmp_path / "b.h5")
    assert main(["inspect", str(tmp_path / "a.csv"), str(tmp_path / "b.h5")]) == 0
    out = capsys.readouterr().out
    assert "tp3_long_sweep_1  (csv," in out and "tp3_long_sweep_1  (hdf5," in out
    assert "second  (hdf5," in out and "1921 samples, 30 s at 64 Hz" in out
    assert "q          [deg/s]" in out and "# maneuver: sweep" in out
    assert main(["inspect", "--json", str(tmp_path / "b.h5")]) == 0
    data = json.loads(capsys.readouterr().out)
    assert [d["name"] for d in data] == ["tp3_long_sweep_1", "second"]
    assert data[0]["format"] == "hdf5" and data[0]["n_samples"] == 1921
    assert data[0]["sample_rate_hz"] == pytest.approx(64.0) and data[1]["duration_s"] == pytest.approx(199 / 64)
    assert data[0]["channels"][2] == {"name": "q", "unit": "deg/s", "min": pytest.approx(-2, abs=1e-3),
                                      "max": pytest.approx(2, abs=1e-3)}
    assert data[0]["metadata"]["excited_input"] == "dlon"
    print(out)  # after the captures above: shown when the test fails


def test_inspect_bad_file(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    (tmp_path / "bad.csv").write_text("time [s],q [deg/s]\n0,1\n0.1,x\n")
    assert main(["inspect", str(tmp_path / "bad.csv")]) == 2
    err = capsys.readouterr().err
    assert err.strip() == ("flightid inspect: [not_a_number] file bad.csv, row 3, column 'q', "
                           "channel 'q': cannot read 'x' as a number")


def test_python_m_flightid(campaign: Path) -> None:
    csv = campaign.parent / "tp3_long_sweep_1.csv"
    run = subprocess.run([sys.executable, "-m", "flightid", "inspect", "--json", str(csv)],
                         capture_output=True, text=True, cwd=ROOT, timeout=120)
    assert run.returncode == 0, run.stderr
    assert json.loads(run.stdout)[0]["format"] == "csv"
    run = subprocess.run([sys.executable, "-m", "flightid", "validate", str(campaign.parent / "x.toml")],
                         capture_output=True, text=True, cwd=ROOT, timeout=120)
    assert run.returncode == 2 and "[missing_file]" in run.stderr and "Traceback" not in run.stderr
    for cmd in ("inspect", "validate"):
        run = subprocess.run([sys.executable, "-m", "flightid", cmd, "--help"], capture_output=True,
                             text=True, cwd=ROOT, timeout=120)
        assert run.returncode == 0 and f"usage: flightid {cmd}" in run.stdout
