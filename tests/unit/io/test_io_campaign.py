"""Campaign manifest: a valid one loads; an invalid one reports every problem at once."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from flightid.aircraft import HEAVY, LIGHT, Geometry
from flightid.conventions import G_FTPS2
from flightid.errors import FlightIdError
from flightid.io.campaign import (
    Aircraft,
    IdentificationSpec,
    RecordEntry,
    TestPoint,
    identification_specs,
    load_campaign,
    validate_campaign,
    write_campaign,
)
from flightid.io.records import Code, Record, write_csv, write_hdf5
from manifests import AIRCRAFT, TP3

# the shared head (tests/manifests.py) with this file's loadings: the heavy one in lb*ft^2 (the
# reader converts), a second one (light) for the records that name it
MANIFEST = AIRCRAFT + """
[[loading]]
name = "heavy"
weight_lb = 27387
xcg_in = 324.9
zcg_in = 93.2
ixx_lbft2 = 346621.0
iyy_lbft2 = 2360079.0
izz_lbft2 = 2948359.0
ixz_lbft2 = 7359.0
fuel_lb = 5987

[[loading]]
name = "light"
weight_lb = 25343
xcg_in = 322.4
zcg_in = 91.4
ixx_slugft2 = 8728.0
iyy_slugft2 = 71554.0
izz_slugft2 = 78253.0
ixz_slugft2 = 184.0
""" + TP3 + """
[[record]]
file = "tp3_long_sweep_1.csv"
test_point = "TP3"
maneuver = "sweep"
axis = "pitch"
excited_input = "dlon"

[[record]]
file = "all.h5"
name = "tp3_lat_sweep_1"
test_point = "TP3"
maneuver = "sweep"
axis = "roll"
excited_input = "dlat"

[[record]]
file = "all.h5"
name = "tp3_lss"
test_point = "TP3"
maneuver = "lss"
loading = "light"
validation = true
kias = 310

[[identification]]
test_point = "TP3"
axis = "longitudinal"
fixed = { Xde = 0.0 }
eliminated = ["Xq"]
free = ["Mq", "Mde", "Zw"]
constraints = [
  { parameter = "Mu", from = "lss" },
  { parameter = "Zu", equation = { c0 = 0.0, Mw = -0.074, Mde = -0.0013 } },
]
"""


def record(name: str, channels: list[str], duration_s: float = 30.0, rate_hz: float = 50.0,
           **meta: str) -> Record:
    t = np.arange(int(duration_s * rate_hz) + 1) / rate_hz
    units = {"dlon": "in", "dlat": "in", "de": "deg", "da": "deg", "q": "deg/s", "p": "deg/s",
             "az": "ft/s^2", "ay": "ft/s^2", "vtas": "ft/s", "alpha": "deg"}
    return Record(name, t, {ch: np.sin((k + 1) * t) for k, ch in enumerate(channels)},
                  {ch: units[ch] for ch in channels}, meta)


def make_campaign(root: Path, manifest: str = MANIFEST) -> Path:
    root.mkdir(parents=True, exist_ok=True)
    # the file says "other": the manifest's "sweep" must win
    write_csv(record("tp3_long_sweep_1", ["dlon", "de", "q", "az"], maneuver="other"),
              root / "tp3_long_sweep_1.csv")
    write_hdf5([record("tp3_lat_sweep_1", ["dlat", "da", "p", "ay"]),
                record("tp3_lss", ["vtas", "alpha", "de"], duration_s=12.0)], root / "all.h5")
    path = root / "campaign.toml"
    path.write_text(manifest)
    return path


def test_valid_campaign_loads(tmp_path: Path) -> None:
    path = make_campaign(tmp_path / "c")
    assert validate_campaign(path) == []
    c = load_campaign(path)
    assert c.root == path.parent and c.aircraft.geometry.span_ft == 30.0
    heavy = c.loadings["heavy"]
    print("heavy from lb*ft^2:", heavy, "\nHEAVY:", HEAVY)
    assert heavy.ixx_slugft2 == pytest.approx(346621.0 / G_FTPS2, rel=1e-15)
    assert heavy.iyy_slugft2 == pytest.approx(HEAVY.iyy_slugft2, rel=1e-15) and heavy.fuel_lb == 5987
    assert c.test_points["TP3"] == TestPoint("TP3", 20000.0, 300.0, "heavy")
    assert [e.name for e in c.records_for(maneuver="sweep")] == [None, "tp3_lat_sweep_1"]
    assert len(c.records_for(test_point="TP3", axis="roll")) == 1
    long = c.load_record(c.records[0])
    assert long.metadata["maneuver"] == "sweep" and long.metadata["loading"] == "heavy"
    assert long.metadata["excited_input"] == "dlon" and long.sample_rate_hz == pytest.approx(50.0)
    lss_entry = c.records[2]
    assert lss_entry.extra == {"validation": True, "kias": 310}
    lss = c.load_record(lss_entry)
    assert lss.name == "tp3_lss" and lss.metadata["loading"] == "light"
    assert lss.metadata["validation"] == "true" and lss.metadata["kias"] == "310"
    (spec,) = c.identification
    assert spec == IdentificationSpec("TP3", "longitudinal", {"Xde": 0.0}, ("Xq",),
                                      ("Mq", "Mde", "Zw"), spec.constraints)
    assert spec.constraints[1]["equation"]["Mw"] == -0.074


def test_identification_tables_from_outside_the_manifest(tmp_path: Path) -> None:
    """Tables given to a run (a job's ``params.identification``) are checked as the manifest's
    and replace its table of the same test point and axis only."""
    c = load_campaign(make_campaign(tmp_path / "c"))
    given = [{"test_point": "TP3", "axis": "longitudinal", "eliminated": ["Xq", "Zq"]},
             {"test_point": "TP3", "axis": "lateral", "fixed": {"Nda": 0.0}}]
    specs = identification_specs(given, c.test_points)
    new = c.with_identification(specs)
    assert new.identification == specs and c.identification[0].fixed == {"Xde": 0.0}
    assert [s.to_dict() for s in specs][1] == {"test_point": "TP3", "axis": "lateral",
                                               "fixed": {"Nda": 0.0}, "eliminated": [],
                                               "free": [], "constraints": [], "method": "auto"}
    with pytest.raises(FlightIdError) as exc:
        identification_specs(given + [{"test_point": "TP7", "axis": "lateral"}, given[0]],
                             c.test_points, prefix="params.")
    assert {(p.code, p.field) for p in exc.value.problems} == {
        (Code.UNKNOWN_TEST_POINT, "params.identification[3].test_point"),
        (Code.DUPLICATE_ID, "params.identification[4]")}
    assert identification_specs(given[:1] + [{"test_point": "TP7", "axis": "lateral"}], None)


BAD = """
[aircraft]
wing_area_ft2 = -300.0
span_ft = 30.0

[[loading]]
name = "heavy"
weight_lb = -1
xcg_in = 324.9
zcg_in = 93.2
ixx_slugft2 = 1.0
ixx_lbft2 = 1.0
iyy_slugft2 = 1.0
izz_slugft2 = 1.0
ixz_slugft2 = 0.0
colour = "grey"

[[test_point]]
id = "TP3"
alt_ft = 20000
kias = 300
loading = "medium"

[[test_point]]
id = "TP3"
alt_ft = 10000
kias = 250
loading = "heavy"

[[record]]
file = "missing.csv"
test_point = "TP9"
maneuver = "loop"

[[record]]
file = "x.csv"
maneuver = "sweep"
axis = "pitch"
units = { q = "parsec" }

[[identification]]
test_point = "TP3"
axis = "vertical"
free = ["Mq"]
eliminated = ["Mq"]
constraints = [{ parameter = "Mu" }]
"""


def test_invalid_campaign_reports_all_problems(tmp_path: Path) -> None:
    path = tmp_path / "campaign.toml"
    path.write_text(BAD)
    with pytest.raises(FlightIdError) as exc:
        load_campaign(path)
    for p in exc.value.problems:
        print(p)
    got = {(p.code, p.field) for p in exc.value.problems}
    expected = {
        (Code.BAD_VALUE, "aircraft.wing_area_ft2"),
        (Code.MISSING_FIELD, "aircraft.chord_ft"),
        (Code.BAD_VALUE, "loading[1].weight_lb"),
        (Code.BAD_VALUE, "loading[1].ixx_slugft2"),
        (Code.UNKNOWN_FIELD, "loading[1].colour"),
        (Code.UNKNOWN_LOADING, "test_point[1].loading"),
        (Code.DUPLICATE_ID, "test_point[2].id"),
        (Code.BAD_METADATA, "record[1].maneuver"),
        (Code.UNKNOWN_TEST_POINT, "record[1].test_point"),
        (Code.UNKNOWN_UNIT, "record[2].units.q"),
        (Code.BAD_METADATA, "identification[1].axis"),
        (Code.BAD_VALUE, "identification[1].free"),
        (Code.BAD_VALUE, "identification[1].constraints[1]"),
    }
    assert expected <= got, expected - got
    assert (Code.UNKNOWN_LOADING, "test_point[2].loading") not in got  # "heavy" exists, if flawed
    assert all(p.file == "campaign.toml" for p in exc.value.problems)
    assert "campaign.toml" in str(exc.value) and "loading[1].weight_lb" in str(exc.value)


def test_validate_reads_records(tmp_path: Path) -> None:
    bad = MANIFEST.replace('excited_input = "dlat"', 'excited_input = "dped"').replace(
        'file = "tp3_long_sweep_1.csv"', 'file = "tp3_long_sweep_1.csv"\nunits = { q = "ft" }')
    bad += '\n[[record]]\nfile = "gone.csv"\nmaneuver = "trim"\n'
    path = make_campaign(tmp_path / "c", bad)
    problems = validate_campaign(path)
    for p in problems:
        print(p)
    got = {(p.code, p.file, p.channel) for p in problems}
    assert (Code.UNIT_MISMATCH, "tp3_long_sweep_1.csv", "q") in got
    assert (Code.MISSING_CHANNEL, "all.h5", "dped") in got
    assert (Code.MISSING_FILE, "gone.csv", None) in got
    with pytest.raises(FlightIdError) as exc:
        load_campaign(path)  # the manifest is fine, but a file is missing
    assert exc.value.code == Code.MISSING_FILE and exc.value.problem.field == "record[4].file"
    assert load_campaign(path, check_files=False).records[3].file == "gone.csv"


def test_missing_channel_for_maneuver(tmp_path: Path) -> None:
    root = tmp_path / "c"
    path = make_campaign(root)
    write_csv(record("tp3_long_sweep_1", ["dlon", "de", "az"]), root / "tp3_long_sweep_1.csv")
    problems = validate_campaign(path)
    print(*problems, sep="\n")
    assert [(p.code, p.channel, p.field) for p in problems] == [
        (Code.MISSING_CHANNEL, "q", "record[1]")]


def test_bad_toml(tmp_path: Path) -> None:
    path = tmp_path / "campaign.toml"
    path.write_text("[aircraft]\nname = \n")
    problems = validate_campaign(path)
    assert [p.code for p in problems] == [Code.BAD_MANIFEST] and problems[0].row == 2
    assert validate_campaign(tmp_path / "nope.toml")[0].code == Code.MISSING_FILE


def test_write_campaign_round_trip(tmp_path: Path) -> None:
    root = tmp_path / "w"
    make_campaign(root)
    out = write_campaign(
        root / "campaign.toml", aircraft=Geometry(), loadings=[HEAVY, LIGHT],
        test_points=[TestPoint("TP3", 20000.0, 300.0, "heavy")],
        records=[RecordEntry("tp3_long_sweep_1.csv", "TP3", "sweep", "pitch", "dlon"),
                 RecordEntry("all.h5", "TP3", "lss", "none", name="tp3_lss", loading="light",
                             extra={"validation": True}, mapping={"V": "vtas"})],
        identification=[IdentificationSpec("TP3", "longitudinal", {"Xde": 0.0}, ("Xq",), ("Mq",),
                                           ({"parameter": "Mu", "from": "lss"},))])
    print(out.read_text())
    c = load_campaign(out)
    assert c.loadings == {"heavy": HEAVY, "light": LIGHT}
    assert c.aircraft == Aircraft(Geometry().name, Geometry())
    assert c.records[1].extra == {"validation": True} and c.records[1].mapping == {"V": "vtas"}
    assert c.identification[0].constraints == ({"parameter": "Mu", "from": "lss"},)
    assert validate_campaign(out) == []
    again = tmp_path / "again.toml"
    write_campaign(c, again)
    assert again.read_text() == out.read_text()
    with pytest.raises(FlightIdError) as exc:  # checked before writing: nothing written
        write_campaign(tmp_path / "bad.toml", aircraft=Geometry(), loadings=[HEAVY],
                       test_points=[TestPoint("TP1", 0.0, 300.0, "nope")],
                       records=[RecordEntry("a.csv", maneuver="sweep")])
    assert exc.value.code == Code.UNKNOWN_LOADING and not (tmp_path / "bad.toml").exists()


def test_aircraft_envelope_round_trip_and_checks(tmp_path: Path) -> None:
    from flightid.aircraft import F16_VSS_ENVELOPE

    root = tmp_path / "e"
    make_campaign(root)
    out = write_campaign(root / "campaign.toml", aircraft=Aircraft("VISTA", Geometry(), F16_VSS_ENVELOPE),
                         loadings=[HEAVY], test_points=[TestPoint("TP3", 20000.0, 300.0, "heavy")],
                         records=[RecordEntry("tp3_long_sweep_1.csv", "TP3", "sweep", "pitch", "dlon")])
    assert "[aircraft.envelope]" in out.read_text()
    assert load_campaign(out).aircraft.envelope == F16_VSS_ENVELOPE
    text = MANIFEST.replace('chord_ft = 11.32', 'chord_ft = 11.32\n[aircraft.envelope]\nkcas_min = 500\n'
                            'kcas_max = 440\nmach_max = -1\nground_ft = 2300\nspeed = 1')
    (root / "bad.toml").write_text(text)
    with pytest.raises(FlightIdError) as exc:
        load_campaign(root / "bad.toml", check_files=False)
    fields = {p.field for p in exc.value.problems}
    assert {"aircraft.envelope.speed", "aircraft.envelope.mach_max", "aircraft.envelope.ceiling_ft"} <= fields


def test_hdf5_entry_needs_a_name_and_extra_tables_are_kept(tmp_path: Path) -> None:
    text = MANIFEST.replace('name = "tp3_lat_sweep_1"\n', "") + '\n[notes]\nflown_by = "sim"\n'
    path = make_campaign(tmp_path / "c", text)
    problems = validate_campaign(path)
    print(*problems, sep="\n")
    assert [(p.code, p.file, p.field) for p in problems] == [(Code.BAD_MANIFEST, "all.h5", "name")]
    assert load_campaign(path).extra == {"notes": {"flown_by": "sim"}}


@pytest.mark.parametrize("given", ["vtas_ftps = 675.0", "qbar_psf = 288.5"])
def test_kias_derived_from_vtas_or_qbar(tmp_path: Path, given: str) -> None:
    """A test card giving true airspeed or dynamic pressure (with altitude) instead of KIAS:
    the ISA calibrated airspeed of the paper's 300 KIAS / 20 kft point (V0 675 ft/s)."""
    from flightid.physics.atmosphere import kias_to_vtas, qbar_psf

    assert float(kias_to_vtas(300.0, 20000.0)) == pytest.approx(675.0, abs=1.0)
    assert float(qbar_psf(675.0, 20000.0)) == pytest.approx(288.5, abs=0.1)
    c = load_campaign(make_campaign(tmp_path / "c", MANIFEST.replace("kias = 300", given)))
    assert c.test_points["TP3"].kias == pytest.approx(300.0, abs=0.5)


def test_kias_and_vtas_must_agree(tmp_path: Path) -> None:
    path = make_campaign(tmp_path / "c", MANIFEST.replace("kias = 300", "kias = 300\nvtas_ftps = 800.0"))
    with pytest.raises(FlightIdError) as err:
        load_campaign(path)
    assert [p.field for p in err.value.problems] == ["test_point[1].vtas_ftps"]
    path = make_campaign(tmp_path / "d", MANIFEST.replace("kias = 300\n", ""))
    with pytest.raises(FlightIdError) as err:
        load_campaign(path)
    assert err.value.code == "missing_field" and "vtas_ftps or qbar_psf" in str(err.value)


def test_identification_method() -> None:
    """``method`` per test point and axis (docs/method.md §T8): default auto, one of four."""
    (spec,) = identification_specs([{"test_point": "TP3", "axis": "lateral",
                                     "method": "output_error"}], ["TP3"])
    assert spec.method == "output_error" and spec.to_dict()["method"] == "output_error"
    with pytest.raises(FlightIdError) as exc:
        identification_specs([{"test_point": "TP3", "axis": "lateral", "method": "sidpac"}],
                             ["TP3"])
    assert exc.value.problem.field == "identification[1].method"
