"""Bring your own data, worked example: a flight-test file as a data system writes it.

    python examples/foreign_csv.py CAMPAIGN_DIR OUT_DIR

takes the pitch and roll doublets of test point TP3 from a synthetic campaign
(``flightid simulate-campaign CAMPAIGN_DIR --quick``) and writes them the way real flight-test
files come: the recorder's own column names, units in parentheses as the recorder spells them
(rad/s as ``rps``, accelerations in ``g``, angle of attack in ``rad``), no metadata lines, and
the control law's pitch command in g instead of stick inches. Beside them it writes the
``campaign.toml`` an engineer would write for such files: the aircraft, the loading and the test
point from the test card, and per file its maneuver, axis and the ``mapping`` from the recorder's
names to flightid's channels. ``docs/user-guide.md`` (bringing your own data) walks through the
rest: inspect, validate, pipeline, review.
"""

from __future__ import annotations

import argparse
import sys
import tomllib
from pathlib import Path

import numpy as np
import tomli_w

from flightid.io.campaign import load_campaign

RECORDER_NAMES: dict[str, tuple[str, str, float]] = {
    # flightid channel: (recorder column, unit as the recorder writes it, scale from engine unit)
    "time": ("Time", "sec", 1.0),
    "q": ("QB", "rps", np.pi / 180.0), "p": ("PB", "rps", np.pi / 180.0),
    "r": ("RB", "rps", np.pi / 180.0),
    "az": ("AZ_CG", "g", 1.0 / 32.174), "ay": ("AY_CG", "g", 1.0 / 32.174),
    "ax": ("AX_CG", "g", 1.0 / 32.174),
    "alpha": ("AOA", "rad", np.pi / 180.0), "beta": ("AOS", "rad", np.pi / 180.0),
    "theta": ("THETA", "deg", 1.0), "phi": ("PHI", "deg", 1.0),
    "vtas": ("VTRUE", "kts", 1.0 / 1.6878098571011957), "h": ("ALT", "ft", 1.0),
    "de": ("DE_SYM", "deg", 1.0), "df": ("DF_SYM", "deg", 1.0), "da": ("DA_DIFF", "deg", 1.0),
    "dh": ("DH_DIFF", "deg", 1.0), "dr": ("DRUD", "deg", 1.0),
    "dlon": ("NZ_CMD", "g", 0.35), "dlat": ("ROLL_CMD", "dps", 12.0),
    "dped": ("PED_CMD", "pct", 25.0),
}
"""The recorder's names and units; the command channels are scaled as a control law's commands
would be (a reference serves only through its shape)."""

FILES = {"tp3_doublet_pitch": ("flight_17_pitch_doublet.csv", "pitch"),
         "tp3_doublet_roll": ("flight_17_roll_doublet.csv", "roll")}


def write_foreign(campaign_dir: Path, out_dir: Path) -> Path:
    """Write the recorder-style files and their manifest into ``out_dir``; returns the manifest."""
    campaign = load_campaign(campaign_dir / "campaign.toml")
    doc = tomllib.loads((campaign_dir / "campaign.toml").read_text())
    out_dir.mkdir(parents=True, exist_ok=True)
    records = []
    for entry in campaign.records:
        stem = Path(entry.file).stem
        if stem not in FILES:
            continue
        name, axis = FILES[stem]
        rec = campaign.load_record(entry)
        cols = [("time", rec.time_s)] + [(ch, rec[ch]) for ch in rec.channels
                                         if ch in RECORDER_NAMES]
        header = ",".join(f"{RECORDER_NAMES[ch][0]} ({RECORDER_NAMES[ch][1]})" for ch, _ in cols)
        table = np.column_stack([v * RECORDER_NAMES[ch][2] for ch, v in cols])
        np.savetxt(out_dir / name, table, delimiter=",", header=header, comments="", fmt="%.10g")
        records.append({"file": name, "test_point": "TP3", "maneuver": "doublet", "axis": axis,
                        "mapping": {RECORDER_NAMES[ch][0]: ch for ch, _ in cols}})
    manifest = {"aircraft": doc["aircraft"],
                "loading": [ld for ld in doc["loading"] if ld["name"] == "heavy"],
                "test_point": [{"id": "TP3", "alt_ft": 20000.0, "vtas_ftps": 675.3,
                                "loading": "heavy"}],
                "record": records}
    path = out_dir / "campaign.toml"
    path.write_text(tomli_w.dumps(manifest))
    return path


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("campaign_dir", type=Path)
    ap.add_argument("out_dir", type=Path)
    args = ap.parse_args(argv)
    print(write_foreign(args.campaign_dir, args.out_dir))
    return 0


if __name__ == "__main__":
    sys.exit(main())
