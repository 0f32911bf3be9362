"""MATLAB ``.mat`` records (v5 through scipy.io, v7.3 through h5py) read to the same channels
as the CSV of the same data."""

from __future__ import annotations

from pathlib import Path

import h5py
import numpy as np
import pytest
import scipy.io
from test_io_campaign import MANIFEST  # the campaign of the manifest tests

from flightid.errors import FlightIdError
from flightid.io.campaign import load_campaign
from flightid.io.records import Record, read_csv, read_records, sniff_format, write_csv

T = np.round(np.arange(0.0, 12.0, 1 / 64), 12)
DATA = {"Q_B": np.deg2rad(3.0 * np.sin(2.0 * T)), "DE_POS": -1.5 * np.sin(2.0 * T + 0.3),
        "NZ_CMD": 0.2 * np.sign(np.sin(0.5 * T)), "AZ_CG": -32.174 + 4.0 * np.cos(2.0 * T)}
FILE_UNITS = {"t": "sec", "Q_B": "rps", "DE_POS": "deg", "NZ_CMD": "g", "AZ_CG": "fps2"}
MAPPING = {"Q_B": "q", "DE_POS": "de", "NZ_CMD": "dlon", "AZ_CG": "az", "t": "time"}
META = {"maneuver": "3211", "axis": "pitch", "test_point": "TP3"}


def _csv(tmp_path: Path) -> Record:
    rec = Record.create("dblt", T, {MAPPING[k]: v for k, v in DATA.items()},
                        {MAPPING[k]: FILE_UNITS[k] for k in DATA}, META)
    write_csv(rec, tmp_path / "dblt.csv")
    return read_csv(tmp_path / "dblt.csv")


def _write_v73(path: Path, variables: dict) -> None:
    """A MAT 7.3 file as MATLAB writes it: HDF5 behind a 512-byte header, column vectors."""
    with h5py.File(path, "w", userblock_size=512) as h5:
        for name, value in variables.items():
            if isinstance(value, dict):
                g = h5.create_group(name)
                for k, v in value.items():
                    if isinstance(v, str):
                        g.create_dataset(k, data=np.frombuffer(v.encode("utf-16-le"), "<u2")
                                         .reshape(-1, 1)).attrs["MATLAB_class"] = b"char"
                    else:
                        g.create_dataset(k, data=np.asarray(v)[None, :]).attrs["MATLAB_class"] = b"double"
            else:
                h5.create_dataset(name, data=np.asarray(value)[None, :]).attrs["MATLAB_class"] = b"double"
    with path.open("r+b") as fh:
        fh.write(b"MATLAB 7.3 MAT-file, Platform: GLNXA64, Created on: Mon Dec 21 2026 HDF5 schema 1.00 .".ljust(116))


@pytest.mark.parametrize("version", ["v5", "v7.3"])
@pytest.mark.parametrize("layout", ["top", "struct"])
def test_mat_reads_to_the_same_channels_as_its_csv(tmp_path: Path, version: str, layout: str) -> None:
    ref = _csv(tmp_path)
    channels = {"t": T, **DATA}
    variables = ({**channels} if layout == "top" else {"flight": channels}) | {
        "units": FILE_UNITS, "metadata": META}
    path = tmp_path / "dblt.mat"
    if version == "v5":
        scipy.io.savemat(path, variables)
    else:
        _write_v73(path, variables)
    assert sniff_format(path) == "mat"
    (rec,) = read_records(path, mapping=MAPPING)
    assert rec.name == "dblt" and rec.metadata == ref.metadata
    assert rec.units == ref.units and set(rec.channels) == set(ref.channels)
    assert rec.time_s.tobytes() == ref.time_s.tobytes()
    for ch in ref.channels:
        np.testing.assert_allclose(rec[ch], ref[ch], rtol=1e-15, atol=1e-15, err_msg=ch)


def test_mat_errors_name_the_file_and_channel(tmp_path: Path) -> None:
    path = tmp_path / "bad.mat"
    scipy.io.savemat(path, {"time": T, "q": np.zeros(T.size), "units": {"time": "s"}})
    with pytest.raises(FlightIdError) as err:
        read_records(path)
    assert err.value.code == "missing_unit" and err.value.problem.file == "bad.mat"
    assert err.value.problem.channel == "q"
    scipy.io.savemat(path, {"q": np.zeros(T.size)})
    with pytest.raises(FlightIdError) as err:
        read_records(path, units={"q": "deg/s"})
    assert err.value.code == "missing_time"
    scipy.io.savemat(path, {"time": T, "q": np.zeros(5), "units": {"time": "s", "q": "dps"}})
    with pytest.raises(FlightIdError) as err:
        read_records(path)
    assert err.value.code == "length_mismatch" and err.value.problem.channel == "q"


def test_a_campaign_lists_a_mat_record(tmp_path: Path) -> None:
    scipy.io.savemat(tmp_path / "r.mat", {"t": T, **DATA, "units": FILE_UNITS})
    (tmp_path / "campaign.toml").write_text(MANIFEST.split("[[record]]")[0] + """
[[record]]
file = "r.mat"
test_point = "TP3"
maneuver = "3211"
axis = "pitch"
mapping = { Q_B = "q", DE_POS = "de", NZ_CMD = "dlon", AZ_CG = "az", t = "time" }
""")
    c = load_campaign(tmp_path / "campaign.toml")
    rec = c.load_record(c.records[0])
    assert rec.units["dlon"] == "g" and rec.metadata["maneuver"] == "3211"


def test_mat73_external_link_is_refused(tmp_path: Path) -> None:
    with h5py.File(tmp_path / "secret.h5", "w") as h5:
        h5["q"] = np.ones(T.size)
    path = tmp_path / "link.mat"
    _write_v73(path, {"time": T})
    with h5py.File(path, "a") as h5:
        h5["q"] = h5py.ExternalLink(str(tmp_path / "secret.h5"), "q")
    with pytest.raises(FlightIdError) as err:
        read_records(path, units={"time": "s", "q": "deg/s"})
    assert err.value.code == "unsafe_hdf5"
