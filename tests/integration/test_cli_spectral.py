"""`flightid frequency-response`: output, method, exit codes (issue 4)."""

from __future__ import annotations

import json
import sys
from pathlib import Path

import numpy as np
import pytest
from scipy import signal

from flightid.cli import main
from flightid.io.records import Record, read_records, write_csv, write_hdf5
from flightid.spectral import frequency_responses

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "unit" / "spectral"))
from synth import DT_S, simulate, sweep  # noqa: E402

NUM, DEN = [16.0], [1.0, 4.0, 16.0]


def _record(name: str, seed: int) -> Record:
    """A pitch-sweep-like record: de swept, q = 16/(s^2+4s+16) de plus noise (deg, deg/s)."""
    de = sweep(90.0, seed=seed, dwell_periods=1)
    q = simulate(signal.TransferFunction(NUM, DEN), de) + 0.05 * np.random.default_rng(100 + seed).standard_normal(de.size)
    t = np.arange(de.size) * DT_S
    return Record.create(name, t, {"de": de, "q": q}, {"de": "deg", "q": "deg/s"},
                         {"maneuver": "sweep", "axis": "pitch", "excited_input": "de"})


@pytest.fixture(scope="module")
def files(tmp_path_factory: pytest.TempPathFactory) -> list[Path]:
    d = tmp_path_factory.mktemp("fr")
    write_csv(_record("sweep_1", 1), d / "sweep_1.csv")
    write_hdf5([_record("sweep_2", 2)], d / "sweep_2.h5")
    return [d / "sweep_1.csv", d / "sweep_2.h5"]


def test_frequency_response_json_and_summary(files: list[Path], tmp_path: Path,
                                             capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "fr.json"
    rc = main(["frequency-response", *map(str, files), "--input", "de", "--output", "q",
               "--band", "0.5:15", "--json", str(out)])
    text = capsys.readouterr().out
    print(text)
    assert rc == 0
    assert "q/de [deg/s/deg]: direct (ordinary)" in text
    data = json.loads(out.read_text())
    assert data["records"] == ["sweep_1", "sweep_2"] and data["band_radps"] == [0.5, 15.0]
    (r,) = data["responses"]
    assert (r["input"], r["output"], r["method"]) == ("de", "q", "direct")
    for key in ("freq_radps", "mag_db", "phase_deg", "coherence", "random_error"):
        assert len(r[key]) == len(r["freq_radps"]) > 100
    # the same numbers as the library on the same records (CSV and HDF5 read back)
    recs = [rec for f in files for rec in read_records(f)]
    lib = frequency_responses(recs, None, ["de"], ["q"], band_radps=(0.5, 15.0))[("q", "de")]
    np.testing.assert_array_equal(r["mag_db"], lib.mag_db)
    np.testing.assert_array_equal(r["coherence"], lib.coherence)
    w = np.asarray(r["freq_radps"])
    truth_db = 20 * np.log10(np.abs(16.0 / ((1j * w) ** 2 + 4j * w + 16.0)))
    err = np.abs(np.asarray(r["mag_db"]) - truth_db)
    # a sanity check of the plumbing (accuracy is tested in tests/unit/spectral): the 2 x 90 s
    # records are short, the random error above 8 rad/s (output down 12-23 dB) reaches 0.9 dB
    low = w <= 8.0
    print(f"max |dB error| 0.5-8 rad/s: {err[low].max():.3f}; 8-15 rad/s: {err[~low].max():.3f}")
    assert err[low].max() < 0.5


def test_frequency_response_jio_method_to_stdout(files: list[Path],
                                                 capsys: pytest.CaptureFixture[str]) -> None:
    """--json - prints only the JSON; a reference makes ``auto`` choose JIO."""
    rc = main(["frequency-response", str(files[0]), "--input", "q", "--output", "q",
               "--reference", "de", "--json", "-"])
    data = json.loads(capsys.readouterr().out)
    assert rc == 0
    (r,) = data["responses"]
    assert r["method"] == "jio" and r["conditioned_on"] == ["de"]
    np.testing.assert_allclose(r["mag_db"], 0.0, atol=1e-9)  # q/q through JIO is exactly 1


def test_missing_channel_exits_2_naming_it(files: list[Path], capsys: pytest.CaptureFixture[str]) -> None:
    rc = main(["frequency-response", *map(str, files), "--input", "de", "--output", "alpha"])
    err = capsys.readouterr().err
    print(err)
    assert rc == 2
    assert "missing_channel" in err and "'alpha'" in err and "sweep_1.csv" in err


def test_bad_band_and_method_need_references(files: list[Path], capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["frequency-response", str(files[0]), "--input", "de", "--output", "q",
                 "--band", "20:1"]) == 2
    assert "bad_band" in capsys.readouterr().err
    assert main(["frequency-response", str(files[0]), "--input", "de", "--output", "q",
                 "--method", "jio"]) == 2
    assert "no_references" in capsys.readouterr().err
