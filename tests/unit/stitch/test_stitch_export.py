"""Export round trips (CSV, JSON, HDF5) are exact; corrupt exports raise FlightIdError."""

from __future__ import annotations

import json
from pathlib import Path

import h5py
import numpy as np
import pytest

from flightid import __version__
from flightid.aircraft import LIGHT
from flightid.errors import FlightIdError
from flightid.stitch.export import export_stitched, load_stitched
from flightid.stitch.model import StitchedModel

FORMATS = {"csv": "stitched_csv", "json": "stitched.json", "hdf5": "stitched.h5"}


def _run(model: StitchedModel) -> np.ndarray:
    trim = model.trim(kias=330.0, loading=LIGHT)
    t = np.arange(0.0, 2.0 + 1e-9, 0.01)
    de = np.where((t > 0.2) & (t < 0.7), 1.0, 0.0)
    return model.simulate(t, trim, {"de": de, "dr": -0.5 * de}, perturbation=True).states


@pytest.mark.parametrize("fmt", list(FORMATS))
def test_round_trip_exact(model: StitchedModel, tmp_path: Path, fmt: str) -> None:
    path = export_stitched(model, tmp_path / FORMATS[fmt], input_hashes={"campaign.toml": "ab12"})
    back = load_stitched(path)
    for name in ("anchor_vtas_ftps", "derivatives", "trim_vtas_ftps", "trim"):
        np.testing.assert_array_equal(getattr(back.tables, name), getattr(model.tables, name))
    assert back.tables.reference == model.tables.reference
    assert back.tables.anchor_names == model.tables.anchor_names
    assert back.tau_f_s == model.tau_f_s
    np.testing.assert_array_equal(_run(back), _run(model))  # bit-identical simulation
    prov = back.tables.provenance
    assert prov["software_version"] == __version__
    assert prov["input_hashes"] == {"campaign.toml": "ab12"}
    src = prov["anchors"][0]["source"]
    assert src["reviewer"] == "test" and src["approved_at"].startswith("2026-12-12")
    # overwriting an existing export is fine (atomic replace) and leaves no temporary files
    export_stitched(model, path)
    assert sorted(p.name for p in tmp_path.iterdir()) == [path.name]


def test_csv_headers_carry_units(model: StitchedModel, tmp_path: Path) -> None:
    path = export_stitched(model, tmp_path / "x", fmt="csv")
    header = [ln for ln in (path / "derivatives.csv").read_text().splitlines()
              if not ln.startswith("#")][0]
    assert "M_w [ft*lbf/(ft/s)]" in header and "vtas [ft/s]" in header
    trim_header = [ln for ln in (path / "trim.csv").read_text().splitlines()
                   if not ln.startswith("#")][0]
    assert "alpha_deg [deg]" in trim_header and "thrust_lbf [lbf]" in trim_header


def test_corrupt_exports_raise(model: StitchedModel, tmp_path: Path) -> None:
    j = export_stitched(model, tmp_path / "a.json")
    text = j.read_text()
    j.write_text(text[: len(text) // 2])
    with pytest.raises(FlightIdError) as err:
        load_stitched(j)
    assert err.value.code == "stitch.corrupt_export"
    doc = json.loads(text)
    doc["trim_table"]["rows"][3][1] += 1e-9  # an edited number: digest mismatch
    j.write_text(json.dumps(doc))
    with pytest.raises(FlightIdError):
        load_stitched(j)

    h = export_stitched(model, tmp_path / "a.h5")
    data = h.read_bytes()
    h.write_bytes(data[: len(data) // 3])
    with pytest.raises(FlightIdError):
        load_stitched(h)
    h = export_stitched(model, tmp_path / "b.h5")
    with h5py.File(h, "r+") as f:
        del f["trim"]
    with pytest.raises(FlightIdError):
        load_stitched(h)

    c = export_stitched(model, tmp_path / "c")
    lines = (c / "trim.csv").read_text().splitlines()
    (c / "trim.csv").write_text("\n".join(lines[:-3]) + "\n")  # truncated rows
    with pytest.raises(FlightIdError):
        load_stitched(c)
    (c / "trim.csv").write_text("\n".join(lines[:-1]) + "\n" + lines[-1][:10] + "\n")
    with pytest.raises(FlightIdError):
        load_stitched(c)
    (c / "derivatives.csv").unlink()
    with pytest.raises(FlightIdError):
        load_stitched(c)
    with pytest.raises(FlightIdError):
        load_stitched(tmp_path / "missing.json")
    with pytest.raises(FlightIdError):
        export_stitched(model, tmp_path / "d", fmt="xlsx")
