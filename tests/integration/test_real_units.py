"""Real-data inputs on the quick campaign: references logged in the control law's units give the
same joint input-output responses as stick inches, and foreign column names and units read
through ``--mapping``/``--units`` (docs/formats.md, units)."""

from __future__ import annotations

import numpy as np
import pytest

from flightid.cli import main
from flightid.io.campaign import load_campaign
from flightid.io.records import Record, read_csv, write_csv
from flightid.spectral import frequency_responses

SCALES = {"in": 1.0, "g": 0.37, "deg/s": 7.5, "%": 41.0, "1": 0.02}
"""A reference in another unit is the same signal times a constant (plus an offset)."""


@pytest.fixture(scope="module")
def pitch_sweeps(quick_campaign) -> list[Record]:
    c = load_campaign(quick_campaign)
    return [c.load_record(e) for e in c.records
            if e.test_point == "TP3" and e.maneuver == "sweep" and e.excited_input == "dlon"]


@pytest.fixture(scope="module")
def jio_in_inches(pitch_sweeps):
    assert pitch_sweeps and all(r.units["dlon"] == "in" for r in pitch_sweeps)
    return frequency_responses(pitch_sweeps, None, ["de"], ["q", "az"], references=["dlon"],
                               method="jio")


@pytest.mark.parametrize("unit", [u for u in SCALES if u != "in"])
def test_jio_is_invariant_to_the_reference_unit(pitch_sweeps, jio_in_inches, unit: str) -> None:
    recs, base = pitch_sweeps, jio_in_inches
    scaled = [Record.create(r.name, r.time_s,
                            {**r.channels, "dlon": SCALES[unit] * r["dlon"] + 3.0},
                            {**r.units, "dlon": unit}, r.metadata) for r in recs]
    assert all(r.units["dlon"] == {"1": "-"}.get(unit, unit) for r in scaled)
    other = frequency_responses(scaled, None, ["de"], ["q", "az"], references=["dlon"],
                                method="jio")
    for key, fr in base.items():
        rel = np.max(np.abs(other[key].response - fr.response) / np.abs(fr.response))
        print(f"{key} with dlon in {unit}: max relative difference {rel:.2e}")
        assert rel < 1e-12
        np.testing.assert_allclose(other[key].coherence, fr.coherence, rtol=1e-12, atol=1e-14)


def test_foreign_names_and_units_read_through_mapping(tmp_path, pitch_sweeps, capsys) -> None:
    rec = pitch_sweeps[0]
    foreign = Record.create(rec.name, rec.time_s,
                            {"PITCH_RATE": np.deg2rad(rec["q"]), "STAB": rec["de"],
                             "NZ_CMD": 0.37 * rec["dlon"]},
                            {"PITCH_RATE": "rad/s", "STAB": "deg", "NZ_CMD": "g"}, rec.metadata)
    path = tmp_path / "foreign.csv"
    write_csv(foreign, path)
    text = path.read_text().replace("[rad/s]", "[rps]").replace("NZ_CMD [g]", "NZ_CMD [gs]")
    path.write_text(text)
    back = read_csv(path, mapping={"PITCH_RATE": "q", "STAB": "de", "NZ_CMD": "dlon"})
    np.testing.assert_allclose(back["q"], rec["q"], rtol=1e-12, atol=1e-12)
    assert back.units == {"q": "deg/s", "de": "deg", "dlon": "g"}
    assert main(["inspect", str(path), "--mapping", "PITCH_RATE=q", "--mapping", "STAB=de",
                 "--mapping", "NZ_CMD=dlon"]) == 0
    out = capsys.readouterr().out
    assert "dlon       [g]" in out and "q          [deg/s]" in out
    assert main(["inspect", str(path), "--mapping", "PITCH_RATE"]) == 2
    assert "--mapping takes NAME=VALUE" in capsys.readouterr().err
